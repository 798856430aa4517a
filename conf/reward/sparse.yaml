# sparse + safe (ablation, paper Fig. 7b)
defaults:
  - /schema/reward/reward@_here_

name: sparse
terms: [sparse, safe]
