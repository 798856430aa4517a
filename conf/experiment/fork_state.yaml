# @package _global_
# SAC-Discrete on path-following features (obs=state) on the one-fork phantom: learns to roll
# the tip into the daughter that is not straight ahead in about 3k env steps (2 CPU minutes).
# The learning test in CI runs it; `vasctk train experiment=fork_state`.
# NOT the paper's settings, which are Table I on images. What differs, each measured on this
# task (README "Learning that works"):
# - reward=shaped: a wrong-branch excursion costs its -20 (the paper refunds it on return);
# - env.end_on_unsafe: a jammed tip (force over the safe threshold) ends the episode, as a
#   robot's current limit does, instead of -200 on every step it stays jammed;
# - 3-step TD targets, rewards scaled by 0.01, initial temperature 0.05 with learning rate
#   3e-4 and a target entropy of 0.5 ln 10 (Table I gives 1.0 and 0.98 ln 10);
# - the running observation normaliser; batch 64, target EMA 5e-3, 128-unit heads;
# - the signed state features (obs.signed_features): with the thesis's 12 unsigned ones one
#   seed of three never learned the fork (0 %; 100 and 95 % for the others), with them all
#   three did (100, 80, 95 % at 3k steps).
defaults:
  - override /phantom: fork
  - override /algo: sac_discrete
  - override /obs: state
  - override /action: discrete
  - override /reward: shaped

obs:
  signed_features: true
env:
  max_steps: 100  # the expert needs 27 (median)
  end_on_unsafe: true
algo:
  batch_size: 64
  buffer_size: 5000
  hidden_units: 128
  target_ema: 0.005
  random_steps: 300
  learning_starts: 300
  n_step: 3
  reward_scale: 0.01
  init_alpha: 0.05
  lr_alpha: 3.0e-4
  target_entropy_ratio: 0.5
  normalize_obs: true
train:
  total_steps: 3000
  eval_every: 1000
  eval_episodes: 20
  checkpoint_every: 1000
  log_every: 250
