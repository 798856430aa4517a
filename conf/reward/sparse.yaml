# sparse + safe (ablation, paper Fig. 7b)
defaults:
  - reward_schema

name: sparse
terms: [sparse, safe]
