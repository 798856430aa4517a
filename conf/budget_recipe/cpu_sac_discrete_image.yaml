# @package _global_
# SAC-Discrete from images at budget=cpu: the same recipe as DSAC-AE, so the studies compare
# the reconstruction loss and nothing else.
defaults:
  - cpu_dsac_ae_image
  - _self_
