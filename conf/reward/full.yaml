# sparse + dense + safe (DSAC-AE paper Sec. 2.1), each term at the paper's constants
defaults:
  - /schema/reward/reward@_here_

name: full
