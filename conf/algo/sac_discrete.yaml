# SAC-Discrete: DSAC-AE without decoder and reconstruction loss (the paper's baseline).
defaults:
  - discrete_sac_schema

name: sac_discrete
aux_loss: none
