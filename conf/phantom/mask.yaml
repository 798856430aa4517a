# Your own phantom: a PNG of white vessels on black.
# vasctk phantom show phantom=mask phantom.mask_path=my.png phantom.outset_px=[300,599] phantom.targets_px=[[550,230]]
defaults:
  - /schema/phantom/phantom@_here_

name: mask
plate_width_mm: 150.0
