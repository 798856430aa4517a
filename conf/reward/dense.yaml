# dense + safe (ablation, paper Fig. 7b)
defaults:
  - /schema/reward/reward@_here_

name: dense
terms: [dense, safe]
