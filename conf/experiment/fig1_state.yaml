# @package _global_
# SAC-Discrete on path-following features (obs=state) on fig1, 3 seeds, then a report:
# `vasctk train experiment=fig1_state`. Measured (session 6, graded wire, docs/results/
# learning.md and fig1_state/report.md): best checkpoints 100, 100 and 90 % on 20 held-out
# episodes (seeds 0, 1, 2), >= 85 % at each of the last three evaluations of every seed;
# always-forward 0 %, the expert 100 %. About an hour a run with 3 side by side on 2 cores.
# On the session-11 walls (session 13, docs/results/fig1_state_walls11/): 100, 100 and 90 %
# held out; seed 2's last three evaluations 70, 80, 80 % (seeds 0, 1: 90-100 %).
# The recipe of experiment=fork_state (see its header for what differs from Table I) with:
# the paper's 512-unit heads; episodes of 400 steps (the expert needs 131, median); rewards
# scaled by 0.1 and an initial temperature of 0.1 (at 0.01 and 0.05 the entropy bonus
# outweighed the dense reward over fig1's route: 0-5 % at 7.5k steps, against 50 % at
# 0.1); the signed state features (obs.signed_features); 20 scripted-expert episodes
# recorded into the run first (prefill=expert:20), a quarter of every batch, with behaviour
# cloning on them (weight 1): without them 2 of 3 seeds never left the first forks; and the
# last 4 feature vectors as the observation (obs.frames=4): without that memory the argmax
# policy looped in and out at a fork it had failed at (7-16 wrong-branch entries per
# episode, 55-80 % at 20k steps). Sync mode (collect, then update): one update per step.
defaults:
  - override /phantom: fig1
  - override /algo: sac_discrete
  - override /obs: state
  - override /action: discrete
  - override /reward: shaped

prefill: expert:20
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
  target_entropy_ratio: 0.5
  normalize_obs: true
  demo_fraction: 0.25
  bc_weight: 1.0
train:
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
      seed: 0,1,2
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
