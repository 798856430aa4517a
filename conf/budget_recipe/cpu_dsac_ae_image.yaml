# @package _global_
# How budget=cpu trains DSAC-AE (and SAC-Discrete) from images: experiment=fig1_image's
# recipe (docs/results/fig1_image_proximal6/).
# Picked by config.yaml's `budget_recipe: ${budget}_${algo}_${obs}`. NOT the paper's:
# - 20 expert episodes recorded into the run first, kept in their own buffer as a quarter
#   of each batch, with behaviour cloning (weight 1) on them that also trains the encoder;
# - a 3-layer encoder (16, 32, 32 channels), 256-unit heads, buffer 50k (Table I: 10k);
# - rewards scaled by 0.1; initial temperature 0.1 with
#   learning rate 3e-4 and a target entropy of 0.5 ln 10.
# On fig1 a jam also ends the episode (conf/budget_phantom/cpu_fig1.yaml).
train:
  prefill: expert:20
algo:
  buffer_size: 50000
  hidden_units: 256
  conv_channels: [16, 32, 32]
  deconv_channels: [32, 32, 16]
  reward_scale: 0.1
  init_alpha: 0.1
  lr_alpha: 3.0e-4
  target_entropy_ratio: 0.5
  demo_fraction: 0.25
  bc_weight: 1.0
  bc_trains_encoder: true
