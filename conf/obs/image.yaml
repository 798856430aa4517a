# 2 x 140 x 140 binary vessel and guidewire images (DSAC-AE paper, Fig. 2)
defaults:
  - /schema/obs/obs@_here_

kind: image
image_size: 140
