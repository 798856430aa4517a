defaults:
  - phantom_schema

name: fig1
