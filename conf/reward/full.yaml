# sparse + dense + safe (DSAC-AE paper Sec. 2.1), each term at the paper's constants
defaults:
  - reward_schema

name: full
