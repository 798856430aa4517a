phantom:
  name: fork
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
    proximal_link_length: 6.0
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
    wall_limit_mm: null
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
  kind: state
  image_size: 140
  frames: 1
  tip_marker_px: 0
  future_mm: 5.0
  signed_features: true
action:
  kind: discrete
  translation_speed: 4.0
  rotation_slow: 20.0
  rotation_fast: 60.0
  max_translation: 3.0
  max_rotation: 0.3
reward:
  name: shaped
  terms:
  - sparse
  - dense
  - safe
  sparse:
    bonus: 400.0
  dense:
    wrong_branch: 20.0
    refund: 0.0
    out_of_model: 50.0
  safe:
    penalty: 200.0
  path_following:
    goal: 50.0
    goal_radius_cm: 0.5
    progress_gain: 10.0
    progress_clip_cm: 4.0
    deviation_gain: 0.7
    bend_gain: 0.005
    step_penalty: 0.5
    scale: 0.1
  extra_terms: []
algo:
  n_step: 3
  reward_scale: 0.01
  critic_loss: mse
  normalize_obs: true
  demo_fraction: 0.0
  bc_weight: 0.0
  precision: auto
  name: sac_discrete
  aux_loss: none
  focal_tau: 2.0
  aux_weight: 1.0
  feature_dim: 50
  batch_size: 64
  buffer_size: 5000
  lr_critic: 0.0001
  lr_actor: 3.0e-05
  lr_encoder: 0.001
  lr_decoder: 0.001
  lr_alpha: 0.0003
  hidden_units: 128
  hidden_layers: 2
  encoder_channels:
  - 2
  - 16
  - 32
  - 64
  - 64
  decoder_channels:
  - 64
  - 64
  - 32
  - 16
  - 2
  gamma: 0.99
  init_alpha: 0.05
  target_ema: 0.005
  target_entropy_ratio: 0.5
  random_steps: 300
  learning_starts: 300
  updates_per_step: 1.0
  pretrain_ae_steps: 0
  bc_trains_encoder: false
eval:
  name: paper
  episodes: 20
  stochastic: false
  seed: 10000
  max_steps: 0
  splits:
  - train
  - val
  - test
  anatomies: thesis
  targets_per_anatomy: 5
  select_checkpoint: false
  checkpoint: best
  video_episodes: 3
  video_format: webm
env:
  action_interval: 0.5
  max_steps: 100
  start_min_px: 10.0
  start_max_px: 15.0
  target_radius_px: 5.0
  force_threshold: null
  end_on_unsafe: true
train:
  total_steps: 3000
  mode: async
  num_collectors: 1
  sync_every: 50
  actor_runtime: auto
  learner_threads: 0
  host_memory: reuse
  eval_every: 1000
  eval_episodes: 20
  checkpoint_every: 1000
  log_every: 250
  buffer_storage: memmap
  resume_buffer: true
  keep_buffer: true
  tensorboard: false
  progress: true
  ray_address: ''
  prefill: ''
budget_note: ''
logger: []
logger_project: vasctk
seed: 1
device: auto
