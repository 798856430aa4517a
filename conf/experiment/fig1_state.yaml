# @package _global_
# SAC-Discrete on path-following features (obs=state) on fig1, 5 seeds, then a report:
# `vasctk train experiment=fig1_state` (results: docs/results/index.md; why each choice
# below: docs/results/learning.md).
# The recipe of experiment=fork_state (see its header for what differs from Table I) with:
# - the paper's 512-unit heads; episodes of 400 steps (the expert needs about 130);
# - rewards scaled by 0.1 and an initial temperature of 0.1: at 0.01 and 0.05 the entropy
#   bonus outweighs the dense reward over fig1's route and the policy does not leave the
#   first forks; a target entropy of 0.5 ln 10;
# - the signed state features (obs.signed_features);
# - 20 scripted-expert episodes recorded into the run first (train.prefill=expert:20), a
#   quarter of every batch, with behaviour cloning on them (weight 1): without them most
#   seeds never leave the first forks;
# - the last 4 feature vectors as the observation (obs.frames=4): without that memory the
#   argmax policy loops in and out at a fork it has failed at;
# - sync mode (collect, then update): one update per step.
defaults:
  - override /phantom: fig1
  - override /algo: sac_discrete
  - override /obs: state
  - override /action: discrete
  - override /reward: shaped

obs:
  signed_features: true
  frames: 4
env:
  max_steps: 400
  end_on_unsafe: true
algo:
  batch_size: 64
  buffer_size: 50000
  target_ema: 0.005
  random_steps: 1000
  learning_starts: 1000
  n_step: 3
  reward_scale: 0.1
  init_alpha: 0.1
  lr_alpha: 3.0e-4
  target_entropy_ratio: 0.25  # H-bar = 0.25 ln 10 = 0.58 nats (fork_state: 0.5)
  normalize_obs: true
  demo_fraction: 0.25
  bc_weight: 1.0
train:
  prefill: expert:20
  mode: sync
  total_steps: 25000
  eval_every: 2500
  eval_episodes: 20
  checkpoint_every: 2500
  log_every: 500
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/fig1_state/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      seed: 0,1,2,3,4
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
