phantom:
  name: set:mixed_train
  target: 0
  set_order: random
  set_targets: 4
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
  name: mujoco
  wire:
    link_length: 4.0
    proximal_link_length: 6.0
    tip_link_length: 2.0
    wire_radius: 0.45
    tip_shape: angled
    tip_angle_deg: 55.0
    tip_links: 3
    shaft_ei: 50000.0
    distal_ei: 10000.0
    tip_ei: 10000.0
    distal_length: 30.0
    joint_damping: 200.0
    link_mass: 0.5
    tip_link_mass: 1.0
    friction: 0.1
    robot_gain: 1000.0
    substeps: 30
    integrator: discrete
    contact_timeconst: 0.01
    contact_dampratio: 1.0
    contact_dmin: 0.95
    contact_dmax: 0.9999
    contact_width: 0.01
    margin: 0.1
    solver_iterations: 50
    walls: box
    wall_thickness: 2.5
    channel_clearance: 0.6
    n_links: 0
    torsion: rigid
    torsional_rigidity: 10000.0
    torsion_friction: 0.3
    torsion_kinetic_ratio: 0.6
    divergence_mm: 15.0
    max_refinements: 2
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
  reward_scale: 0.1
  critic_loss: mse
  normalize_obs: false
  demo_fraction: 0.25
  bc_weight: 1.0
  precision: auto
  name: dsac_ae
  aux_loss: focal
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
  name: split
  episodes: 4
  stochastic: false
  seed: 20000
  max_steps: 500
  splits:
  - train
  - val
  - test
  anatomies: mixed
  targets_per_anatomy: 4
  select_checkpoint: true
  checkpoint: best
  video_episodes: 3
  video_format: webm
env:
  action_interval: 0.5
  max_steps: 400
  start_min_px: 10.0
  start_max_px: 15.0
  target_radius_px: 5.0
  force_threshold: null
  end_on_unsafe: true
train:
  total_steps: 10000
  mode: sync
  num_collectors: 1
  sync_every: 50
  actor_runtime: auto
  learner_threads: 1
  host_memory: reuse
  eval_every: 5000
  eval_episodes: 20
  checkpoint_every: 5000
  log_every: 1000
  buffer_storage: memmap
  resume_buffer: true
  tensorboard: false
  progress: true
  ray_address: ''
  prefill: expert:40
budget_note: ''
logger: []
logger_project: vasctk
seed: 0
device: auto
