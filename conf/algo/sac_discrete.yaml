# SAC-Discrete: DSAC-AE without decoder and reconstruction loss (the paper's baseline).
defaults:
  - /schema/algo/discrete_sac@_here_

name: sac_discrete
aux_loss: none
