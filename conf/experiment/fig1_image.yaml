# @package _global_
# DSAC-AE (focal) from images on fig1, with the scripted expert's demonstrations:
# `vasctk train experiment=fig1_image` (3 seeds, then a report; results:
# docs/results/index.md and docs/results/learning.md).
# NOT the paper's settings (Table I, 140 px, 50k steps); what differs:
# - 64 px images (2.3 mm a pixel on the 15 cm plate), an 8 px marker along the tip's heading
#   and the previous wire frame as a third channel: with the paper's 2 channels the heading
#   is not visible at this size (README "Learning that works"); with the marker, headings
#   20° apart differ by at least 14 pixels at 64 px, as at 96 px (heading_visibility, fig1);
# - a 3-layer encoder (16, 32, 32 channels), 256-unit heads, batch 64, one update per env
#   step, target EMA 5e-3 (Table I: 3e-5), 1k random steps (2k), buffer 50k (10k);
# - 20 expert episodes recorded into the run first (train.prefill=expert:20), kept in their
#   own buffer as a quarter of each batch, with behaviour cloning (weight 1) on them that
#   also trains the encoder (algo.bc_trains_encoder; SAC-AE's rule otherwise keeps every
#   policy loss out of it): without it the image learner does not leave the start;
# - reward=shaped, a jammed tip ends the episode, 3-step TD targets, rewards scaled by 0.1,
#   initial temperature 0.1 with learning rate 3e-4 and a target entropy of 0.5 ln 10, as in
#   experiment=fig1_state; episodes of 400 steps (the expert needs about 130).
defaults:
  - /budget_recipe/cpu_dsac_ae_image  # demonstrations, BC, temperature, reward scale
  - override /phantom: fig1
  - override /algo: dsac_ae
  - override /obs: image
  - override /action: discrete
  - override /reward: shaped
  - _self_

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
  mode: sync
  total_steps: 20000
  eval_every: 2500
  eval_episodes: 20
  checkpoint_every: 2500
  log_every: 500
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/fig1_image/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      seed: 0,1,2
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
