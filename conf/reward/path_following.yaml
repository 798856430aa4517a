# the thesis's reward (Algorithm 3) for one device, alone
defaults:
  - reward_schema

name: path_following
terms: [path_following]
