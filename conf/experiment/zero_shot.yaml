# @package _global_
# Zero-shot navigation: SAC-Discrete on path-following features (fig1_state's recipe)
# trained across the 32 generated anatomies of mixed_train (a random anatomy and certified
# target each episode) on backend=mujoco; every checkpoint is scored on the 8 anatomies of
# mixed_val and the best one reported on the 24 unseen anatomies of mixed_test, beside the
# scripted expert, always-forward and random on the same episodes; 5 seeds, then a report.
# One command: `vasctk train experiment=zero_shot`. Differs from fig1_state in: the phantom
# (a new anatomy each episode), the backend (MuJoCo: its expert reaches 174 of the sets' 180
# pairs, PyBullet's default wire few of their side branches), a larger buffer and budget,
# 40 expert episodes across the anatomies as demonstrations, and eval=split.
defaults:
  - override /phantom: anatomy
  - override /backend: mujoco
  - override /algo: sac_discrete
  - override /obs: state
  - override /action: discrete
  - override /reward: shaped
  - override /eval: split

phantom:
  name: set:mixed_train
  set_order: random
  set_targets: 4
obs:
  signed_features: true
  frames: 4
env:
  max_steps: 400
  end_on_unsafe: true
algo:
  batch_size: 64
  buffer_size: 100000
  target_ema: 0.005
  random_steps: 1000
  learning_starts: 1000
  n_step: 3
  reward_scale: 0.1
  init_alpha: 0.1
  lr_alpha: 3.0e-4
  target_entropy_ratio: 0.25
  normalize_obs: true
  demo_fraction: 0.25
  bc_weight: 1.0
train:
  prefill: expert:40
  mode: sync
  total_steps: 50000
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
    dir: outputs/multirun/zero_shot/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      seed: 0,1,2,3,4
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
      evaluate: [eval=split]
      baselines: [expert, forward, random]
