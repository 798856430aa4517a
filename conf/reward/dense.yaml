# dense + safe (ablation, paper Fig. 7b)
defaults:
  - reward_schema

name: dense
terms: [dense, safe]
