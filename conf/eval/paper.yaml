defaults:
  - eval_schema

name: paper
episodes: 20
