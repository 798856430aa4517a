defaults:
  - phantom_schema

# a short, nearly straight vessel with the target ahead (smoke tests, sanity checks)
name: straight
