# @package _global_
# Zero-shot navigation with continuous SAC: experiment=zero_shot's split, backend and
# evaluation (train across the 32 anatomies of mixed_train, select on mixed_val, report on
# the 24 unseen anatomies of mixed_test beside the expert, always-forward and random on the
# same episodes; 5 seeds of 20k steps, then a report) with experiment=fig1_continuous's learner: the
# thesis's algorithm and reward with the paper's safe term (−5 on the force limit, as
# large as the goal bonus at reward scale 0.1), 0.53 rad of rotation an action, 3-step TD
# targets, 40 expert episodes across the anatomies as demonstrations (a quarter of every
# batch, behaviour cloning). One command: `vasctk train experiment=zero_shot_continuous`.
defaults:
  - override /phantom: anatomy
  - override /backend: mujoco
  - override /algo: sac
  - override /obs: state
  - override /action: continuous
  - override /reward: path_following
  - override /eval: split

phantom:
  name: set:mixed_train
  set_order: random
  set_targets: 4
obs:
  signed_features: true
  frames: 4
action:
  max_rotation: 0.53
reward:
  terms: [safe, path_following]
  safe:
    penalty: 5.0
env:
  max_steps: 400
  end_on_unsafe: true
algo:
  buffer_size: 100000
  random_steps: 1000
  learning_starts: 1000
  n_step: 3
  normalize_obs: true
  demo_fraction: 0.25
  bc_weight: 1.0
train:
  prefill: expert:40
  mode: sync
  total_steps: 20000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 10000
  log_every: 1000
eval:
  anatomies: mixed
  episodes: 4
  targets_per_anatomy: 4
  max_steps: 500
  seed: 20000
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/zero_shot_continuous/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      seed: 0,1,2,3,4
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
      evaluate: [eval=split]
      baselines: [expert, forward, random]
