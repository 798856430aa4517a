# @package _global_
# CPU quickstart (`make run`): DSAC-AE with focal loss learns the one-fork phantom from
# images in minutes on a 2-core CPU; its best checkpoint is then evaluated on 20 held-out
# episodes beside always-forward and random (results: docs/results/index.md).
# NOT the paper's settings (Table I on the 15 cm Fig. 1 plate); what differs (README
# "Learning that works", docs/results/learning.md):
# - phantom=fork: one fork on a 60 mm plate, the target in the daughter that is not
#   straight ahead (always-forward reaches it in about half the episodes, random rarely);
# - 48 px images (the small plate makes one pixel 1.25 mm), a 5 px marker along the tip's
#   heading and the previous wire frame as a third channel: with the paper's 2 channels the
#   heading, and which way a roll turns it, is not visible at this size;
# - a 3-layer encoder (16, 32, 32 channels), 256-unit heads, batch 64, one update per env
#   step, target EMA 5e-3 (Table I: 3e-5), 500 random steps (2k);
# - reward=shaped (a wrong-branch excursion is not refunded), a jammed tip ends the episode
#   (env.end_on_unsafe), 3-step TD targets, rewards scaled by 0.01, initial temperature
#   0.05, its learning rate 3e-4 and a target entropy of 0.5 ln 10.
defaults:
  - override /phantom: fork
  - override /algo: dsac_ae
  - override /obs: image
  - override /action: discrete
  - override /reward: shaped

obs:
  image_size: 48
  tip_marker_px: 5
  frames: 2
algo:
  batch_size: 64
  buffer_size: 10000
  hidden_units: 256
  conv_channels: [16, 32, 32]
  deconv_channels: [32, 32, 16]
  updates_per_step: 1.0
  target_ema: 0.005
  random_steps: 500
  learning_starts: 500
  n_step: 3
  reward_scale: 0.01
  init_alpha: 0.05
  lr_alpha: 3.0e-4
  target_entropy_ratio: 0.5
env:
  max_steps: 100  # the expert needs 27 steps (median) on the fork
  end_on_unsafe: true
train:
  total_steps: 5000
  eval_every: 1000
  eval_episodes: 20
  checkpoint_every: 1000
  log_every: 250
