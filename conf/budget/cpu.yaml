# @package _global_
# A CPU budget for the paper presets — NOT the paper's settings. Scales every preset to
# 6k env steps (paper: 50k) and 2 seeds (paper: 3), 64 px images (paper: 140), batch 64
# (paper: 512), a quarter update per env step, target EMA 5e-3 (Table I: 3e-5) and 1k random
# steps (paper: 2k); split evaluations use 2 targets × 2 runs per anatomy and a 300-step
# limit (thesis: 5 × 5, 1000). Reports made under it say so.
budget_note: >-
  Budget: CPU (budget=cpu). 6k env steps instead of 50k, 2 seeds instead of 3, 64 px images
  instead of 140, batch 64 instead of 512, 0.25 updates per env step, target EMA 5e-3
  instead of 3e-5, 1k random steps instead of 2k; split evaluations with 2 targets x 2 runs
  per anatomy and a 300-step limit. Not the papers' settings.
obs:
  image_size: 64
algo:
  batch_size: 64
  updates_per_step: 0.25
  target_ema: 0.005
  random_steps: 1000
  learning_starts: 1000
env:
  max_steps: 150
eval:  # for eval=split (thesis_split): 2 targets × 2 runs per anatomy, limit 300 steps
  episodes: 2
  targets_per_anatomy: 2
  max_steps: 300
train:
  total_steps: 6000
  eval_every: 2000
  eval_episodes: 5
  checkpoint_every: 2000
  log_every: 250
hydra:
  sweeper:
    params:
      seed: 0,1
