# @package _global_
# SAC-Discrete on path-following features (obs=state) on the aortic-arch-like plate, into
# its second side branch (phantom.target=1: the trunk goes on past the opening, and past the
# first branch before it), with the default wire, 5 seeds, then a report:
# `vasctk train experiment=arch_state` (results: docs/results/index.md). On PyBullet's
# default wire the scripted expert fails at this ostium in about half the episodes (the
# first over-force ends them: env.end_on_unsafe); `backend=mujoco` reaches it every time.
# The recipe of experiment=fig1_state (see its header for what differs from Table I and
# why): 20 scripted-expert episodes recorded first with behaviour cloning on them, the last
# 4 feature vectors as the observation, 400-step episodes, sync mode; 20k env steps.
defaults:
  - override /phantom: arch
  - override /algo: sac_discrete
  - override /obs: state
  - override /action: discrete
  - override /reward: shaped

phantom:
  target: 1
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
  target_entropy_ratio: 0.25
  normalize_obs: true
  demo_fraction: 0.25
  bc_weight: 1.0
train:
  prefill: expert:20
  mode: sync
  total_steps: 20000
  eval_every: 2500
  eval_episodes: 20
  checkpoint_every: 2500
  log_every: 500
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/arch_state/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      seed: 0,1,2,3,4
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
