defaults:
  - phantom_schema

name: fig8
