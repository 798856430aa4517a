# @package _global_
# CPU quickstart — NOT the paper's settings. DSAC-AE with focal loss on the Fig. 1 phantom,
# the method unchanged but scaled so it trains and evaluates in a few minutes on a laptop:
# 64 px images instead of 140, batch 64 instead of 512, a 3k-step budget instead of 50k,
# half an update per env step, a faster target EMA (5e-3 instead of 3e-5) and 500 random
# steps instead of 2k.
# `make run` uses it. Expect learning to have started, not a solved task.
defaults:
  - override /phantom: fig1
  - override /algo: dsac_ae
  - override /obs: image
  - override /action: discrete

obs:
  image_size: 64
algo:
  batch_size: 64
  updates_per_step: 0.5
  buffer_size: 10000
  target_ema: 0.005
  random_steps: 500
  learning_starts: 500
env:
  max_steps: 150
train:
  total_steps: 3000
  eval_every: 1000
  eval_episodes: 5
  checkpoint_every: 0
  log_every: 250
