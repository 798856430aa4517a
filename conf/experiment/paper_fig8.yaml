# @package _global_
# DSAC-AE vs SAC-Discrete on the tortuous Fig. 8-like phantom (Li et al. Fig. 8), reward
# full, 3 seeds, 50k steps. One command: `vasctk train experiment=paper_fig8`
# (add budget=cpu for a scaled-down CPU run). Ends with a report in the sweep directory.
defaults:
  - override /phantom: fig8
  - override /reward: full
  - override /obs: image
  - override /action: discrete

env:
  max_steps: 600  # not in the paper; the expert needs 273 steps (median, max 293) on fig8
train:
  total_steps: 50000
  eval_every: 5000
  eval_episodes: 20
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/paper_fig8/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      algo: dsac_ae,sac_discrete
      seed: 0,1,2
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
