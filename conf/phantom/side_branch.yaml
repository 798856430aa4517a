defaults:
  - /schema/phantom/phantom@_here_

# a 50° side branch off a vessel that goes on past it, on a 60 × 80 mm plate; the target is
# in the branch. Needs a tip that reaches across the trunk: backend/wire=angled
name: side_branch
