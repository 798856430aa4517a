defaults:
  - /schema/phantom/phantom@_here_

# one asymmetric fork on a 60 mm plate; the target is in the daughter that is not straight
# ahead (the default job and the learning test)
name: fork
