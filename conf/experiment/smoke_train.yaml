# @package _global_
# The smallest real training run: for tests and for checking an install. NOT the paper's
# settings: the easy straight phantom, 48 px images, a 3-layer encoder, 128-unit heads.
defaults:
  - override /phantom: straight
  - override /obs: image

obs:
  image_size: 48
algo:
  batch_size: 64
  buffer_size: 2000
  hidden_units: 128
  target_ema: 0.005
  random_steps: 200
  learning_starts: 200
  conv_channels: [16, 32, 32]
  deconv_channels: [32, 32, 16]
env:
  max_steps: 60
train:
  total_steps: 600
  eval_every: 300
  eval_episodes: 3
  checkpoint_every: 300
  log_every: 100
  progress: false
