defaults:
  - /schema/phantom/phantom@_here_

# a short, nearly straight vessel with the target ahead (smoke tests, sanity checks)
name: straight
