# DSAC-AE (Li et al., Sec. 2.2): SAC-Discrete + auto-encoder; Table I hyperparameters.
# algo.aux_loss=focal (Eq. 8) or ce (binary cross-entropy, the paper's Fig. 7a comparison).
defaults:
  - /schema/algo/discrete_sac@_here_

name: dsac_ae
aux_loss: focal
