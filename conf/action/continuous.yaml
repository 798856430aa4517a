# (translation, rotation) in [-1, 1], scaled to 3 mm and 0.3 rad per action (thesis)
defaults:
  - action_schema

kind: continuous
