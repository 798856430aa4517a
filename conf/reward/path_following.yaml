# the thesis's reward (Algorithm 3) for one device
defaults:
  - reward_schema

name: path_following
sparse: false
dense: false
safe: false
path_following: true
