# the thesis's reward (Algorithm 3) for one device, alone
defaults:
  - /schema/reward/reward@_here_

name: path_following
terms: [path_following]
