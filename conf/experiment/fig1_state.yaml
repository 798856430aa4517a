# @package _global_
# SAC-Discrete on path-following features (obs=state) on fig1, 3 seeds, then a report:
# `vasctk train experiment=fig1_state`. Measured (2026-12-15, graded wire, docs/results/
# learning.md and fig1_state/report.md): best checkpoints 100, 100 and 90 % on 20 held-out
# episodes (seeds 0, 1, 2), >= 85 % at each of the last three evaluations of every seed;
# always-forward 0 %, the expert 100 %. About an hour a run then (3 side by side with other work on 2 cores).
# On the walls of 2026-12-16 (2026-12-16, docs/results/fig1_state_walls11/): 100, 100 and 90 %
# held out; seed 2's last three evaluations 70, 80, 80 % (seeds 0, 1: 90-100 %), with the
# target entropy at 0.5 ln 10. 2026-12-16 (docs/results/fig1_state_entropy025/): at
# 0.25 ln 10 the best checkpoints score 100, 100 and 95 % held out, every seed >= 95 % at
# each of its last three evaluations, 22-23 min a run (3 side by side, no other training
# beside them). Alpha settles at 0.4-0.5 either way; at 0.5 ln 10 the entropy bonus (~0.5 a
# step) outweighed the scaled reward of a successful episode (~0.4 a step), and seed 2's
# argmax policy stalled at the first fork with a near-uniform pi (2.07 nats, Q gaps 0.26).
# The recipe of experiment=fork_state (see its header for what differs from Table I) with:
# the paper's 512-unit heads; episodes of 400 steps (the expert needs 131, median); rewards
# scaled by 0.1 and an initial temperature of 0.1 (at 0.01 and 0.05 the entropy bonus
# outweighed the dense reward over fig1's route: 0-5 % at 7.5k steps, against 50 % at
# 0.1); the signed state features (obs.signed_features); 20 scripted-expert episodes
# recorded into the run first (train.prefill=expert:20), a quarter of every batch, with behaviour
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
      seed: 0,1,2
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
