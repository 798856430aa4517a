phantom:
  name: fig1
  target: 0
  set_order: random
  set_targets: 5
  depth: 3.0
  mask_path: ''
  outset_px: []
  targets_px: []
  plate_width_mm: 150.0
  n_bifurcations: 4
  tortuosity: 0.5
  radius_min: 1.5
  radius_max: 2.5
backend:
  name: pybullet
  wire:
    link_length: 4.0
    tip_link_length: 1.5
    wire_radius: 0.45
    n_links: 0
    tip_angle_deg: 45.0
    tip_links: 2
    link_mass: 0.5
    bend_max_torque: 100000.0
    bend_position_gain: 0.5
    bend_velocity_gain: 1.0
    tip_max_torque: 10000.0
    distal_length: 30.0
    distal_position_gain: 0.015
    friction: 0.1
    robot_max_force: 500000.0
    substeps: 12
    solver_iterations: 10
    contact_erp: null
    gravity: 0.0
    linear_damping: 0.5
    angular_damping: 0.5
    channel_clearance: 0.3
    divergence_mm: 15.0
    max_refinements: 2
    torsion: rigid
    torsional_rigidity: 10000.0
    torsion_friction: 0.3
    torsion_kinetic_ratio: 0.6
    tip_model: rolled
    tip_shape: arc
    tip_straight_gain: 0.5
    walls: slab
    wall_thickness: 2.5
obs:
  kind: image
  image_size: 64
  frames: 2
  tip_marker_px: 8
  future_mm: 5.0
  signed_features: false
action:
  kind: discrete
  translation_speed: 4.0
  rotation_slow: 20.0
  rotation_fast: 60.0
  max_translation: 3.0
  max_rotation: 0.3
reward:
  name: full
  sparse: true
  dense: true
  safe: true
  path_following: false
  sparse_bonus: 400.0
  target_radius_px: 5.0
  wrong_branch: 20.0
  wrong_branch_refund: 20.0
  out_of_model: 50.0
  safe_penalty: 200.0
  force_threshold: 0.0007
  pf_goal: 50.0
  pf_progress_gain: 10.0
  pf_deviation_gain: 0.7
  pf_bend_gain: 0.005
  pf_step_penalty: 0.5
  pf_scale: 0.1
  extra_terms: []
algo:
  n_step: 3
  reward_scale: 0.1
  critic_loss: mse
  normalize_obs: false
  demo_fraction: 0.25
  bc_weight: 1.0
  precision: fp32
  name: dsac_ae
  aux_loss: ce
  focal_tau: 2.0
  aux_weight: 1.0
  feature_dim: 50
  batch_size: 64
  buffer_size: 50000
  lr_critic: 0.0001
  lr_actor: 3.0e-05
  lr_encoder: 0.001
  lr_decoder: 0.001
  lr_alpha: 0.0003
  hidden_units: 256
  hidden_layers: 2
  encoder_channels:
  - 2
  - 16
  - 32
  - 32
  decoder_channels:
  - 32
  - 32
  - 16
  - 2
  gamma: 0.99
  init_alpha: 0.1
  target_ema: 0.005
  target_entropy_ratio: 0.5
  random_steps: 1000
  learning_starts: 1000
  updates_per_step: 1.0
  pretrain_ae_steps: 0
  bc_trains_encoder: true
eval:
  name: paper
  episodes: 2
  stochastic: false
  seed: 10000
  max_steps: 300
  splits:
  - train
  - val
  - test
  targets_per_anatomy: 2
  select_checkpoint: false
  checkpoint: best
  video_episodes: 3
  video_format: webm
env:
  action_interval: 0.5
  max_steps: 400
  start_min_px: 10.0
  start_max_px: 15.0
  end_on_unsafe: true
rollout:
  policy: random
  episodes: 3
emulator:
  watchdog_s: 0.5
  tick_s: 0.0
  substeps: 1
  fps: 20.0
  http_port: 0
  max_translation_mm_s: 20.0
  max_rotation_deg_s: 360.0
  travel_mm: 0.0
  idle_current_ma: 60.0
  ma_per_newton: 500000.0
  current_noise_ma: 5.0
  current_filter_s: 0.25
  seed: 0
  endpoint: ''
  faults:
    garble: 0.0
    drop: 0.0
    delay_p: 0.0
    delay_s: 0.0
    disconnect_after: 0
    overcurrent_after: 0
    overcurrent_ma: 2500.0
    mute_after_moves: 0
    drop_replies_to: ''
calibrate:
  roi: []
  outset_px: []
  targets_px: []
  plate_width_mm: 150.0
  endpoint: ''
train:
  total_steps: 10000
  mode: async
  num_collectors: 1
  sync_every: 50
  learner_threads: 0
  eval_every: 2500
  eval_episodes: 20
  checkpoint_every: 2500
  log_every: 500
  buffer_storage: memmap
  tensorboard: false
  progress: false
  ray_address: ''
resume: ''
run: ''
policy: ''
video: false
episodes: 10
prefill: expert:20
budget_note: 'Budget: CPU (budget=cpu). 10k env steps instead of 50k at one update
  per step, 64 px images instead of 140 with an 8 px tip-heading marker and the previous
  wire frame, batch 64 instead of 512, target EMA 5e-3 instead of 3e-5, 1k random
  steps instead of 2k, 3-step TD targets; image learners also get 20 expert demonstrations
  with behaviour cloning (conf/budget_recipe/); 3 seeds; split evaluations with 2
  targets x 2 runs per anatomy and a 300-step limit. Not the papers'' settings.'
logger: []
logger_project: vasctk
seed: 0
device: auto
out: ''
