# (translation, rotation) in [-1, 1], scaled to 3 mm and 0.3 rad per action (thesis)
defaults:
  - /schema/action/action@_here_

kind: continuous
