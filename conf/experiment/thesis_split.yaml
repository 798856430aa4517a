# @package _global_
# The thesis's study: continuous SAC on path-following features (obs=state), trained across
# the 4 train anatomies (a random anatomy and target each episode), episode length 500
# (validation and test: 1000), ~1600 training episodes; afterwards every checkpoint is
# scored on the 2 val anatomies and the best one reported on the 5 unseen test anatomies
# (eval=split). One command: `vasctk train experiment=thesis_split` (budget=cpu scales it).
defaults:
  - override /phantom: procedural
  - override /algo: sac
  - override /obs: state
  - override /action: continuous
  - override /reward: path_following
  - override /eval: split

phantom:
  name: set:train
  set_order: random
env:
  max_steps: 500
train:
  total_steps: 400000
  eval_every: 20000
  eval_episodes: 10
  checkpoint_every: 20000
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/thesis_split/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      seed: 0,1,2
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
      evaluate: [eval=split]
      baselines: [expert, forward, random]
