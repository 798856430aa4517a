# DSAC-AE, Table I of the paper (the learner itself lands with the learning issue)
defaults:
  - algo_schema

name: dsac_ae
aux_loss: focal
