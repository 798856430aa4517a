# @package _global_
# CPU quickstart (`make run`): DSAC-AE with focal loss learns the one-fork phantom from
# images in 4.7 minutes on an idle 2-core CPU (6-8 with other runs beside it); its best
# checkpoint reaches the target in the side daughter in 100, 100 and 80 % of 20 held-out
# episodes (seeds 0, 1, 2; make run uses seed 0), against 40 % for always-forward and 7 %
# for random.
# On the walls of 2026-12-16 (2026-12-16, docs/results/quickstart_walls11/): 80, 100 and 80 %
# held out (always-forward 45 %, random 5 %, the expert 90 % on the same episodes).
# On the graded shaft, the default wire since 2026-12-18 (docs/results/quickstart_proximal6/):
# 85, 100 and 100 % held out (always-forward 50 %, random 5 %, the expert 90 %).
# With the robot held at the walls (backend.wire.wall_limit_mm=0.2, 2026-12-18)
# (docs/results/quickstart_walls_held/): 90, 95 and 95 % (always-forward 50 %, random 20 %,
# the expert 90 %).
# NOT the paper's settings (Table I on the 15 cm Fig. 1 plate); what differs (README
# "Learning that works", docs/results/learning.md):
# - phantom=fork: one fork on a 60 mm plate, the target in the daughter that is not
#   straight ahead (always-forward reaches it in 30-55 % of episodes, random in 5-7 %);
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
  encoder_channels: [2, 16, 32, 32]
  decoder_channels: [32, 32, 16, 2]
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
