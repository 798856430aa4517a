# @package _global_
# Zero-shot navigation from images: DSAC-AE (focal) with fig1_image's recipe (64 px, an
# 8 px tip marker, the previous wire frame, 20 expert demonstrations with behaviour cloning
# into the encoder) on zero_shot's split: trained across mixed_train on backend=mujoco,
# checkpoints scored on mixed_val, the best reported on the unseen mixed_test, beside the
# scripted baselines on the same episodes. `vasctk train experiment=zero_shot_image`.
# At 64 px a pixel is 2.3 mm, so the sets' thinnest vessels (2.5 mm across) are a pixel
# wide: a harder observation than the path features of experiment=zero_shot.
defaults:
  - /budget_recipe/cpu_dsac_ae_image
  - override /phantom: anatomy
  - override /backend: mujoco
  - override /algo: dsac_ae
  - override /obs: image
  - override /action: discrete
  - override /reward: shaped
  - override /eval: split
  - _self_

phantom:
  name: set:mixed_train
  set_order: random
  set_targets: 4
obs:
  image_size: 64
  tip_marker_px: 8
  frames: 2
env:
  max_steps: 400
  end_on_unsafe: true
algo:
  batch_size: 64
  updates_per_step: 1.0
  target_ema: 0.005
  random_steps: 1000
  learning_starts: 1000
  n_step: 3
train:
  prefill: expert:40
  mode: sync
  total_steps: 20000
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 5000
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
    dir: outputs/multirun/zero_shot_image/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      seed: 0,1,2,3,4
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
      evaluate: [eval=split]
      baselines: [expert, forward, random]
