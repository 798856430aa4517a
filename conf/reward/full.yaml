# sparse + dense + safe (DSAC-AE paper Sec. 2.1)
defaults:
  - reward_schema

name: full
sparse: true
dense: true
safe: true
