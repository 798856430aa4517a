# @package _global_
# SAC-Discrete on path-following features (obs=state) on fig1, 3 seeds, then a report:
# `vasctk train experiment=fig1_state`. Measured: seed 0 reaches the fig1 target in 95-100 %
# of its last three evaluations, seeds 1 and 2 never pass the first forks (0 %); see
# docs/results/learning.md. The recipe of experiment=fork_state (see its header for what
# differs from Table I) with: the paper's 512-unit heads, episodes of 400 steps (the expert
# needs 153, median), rewards scaled by 0.1 and an initial temperature of 0.1 (at 0.01 and 0.05 the
# entropy bonus outweighed the dense reward over fig1's 150-step route: 0-5 % at 7.5k
# steps, against 50 % at 0.1), and the signed state features (obs.signed_features).
defaults:
  - override /phantom: fig1
  - override /algo: sac_discrete
  - override /obs: state
  - override /action: discrete
  - override /reward: shaped

obs:
  signed_features: true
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
  target_entropy_ratio: 0.5
  normalize_obs: true
train:
  total_steps: 30000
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
      seed: 0,1,2
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
