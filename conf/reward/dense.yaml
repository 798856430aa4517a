# dense + safe (ablation, paper Fig. 7b)
defaults:
  - reward_schema

name: dense
sparse: false
dense: true
safe: true
