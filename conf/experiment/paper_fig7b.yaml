# @package _global_
# DSAC-AE under reward full vs dense vs sparse, the safe term in all (Li et al. Fig. 7b),
# 3 seeds, 50k steps. One command: `vasctk train experiment=paper_fig7b`
# (add budget=cpu for a scaled-down CPU run). Ends with a report in the sweep directory.
defaults:
  - override /phantom: fig1
  - override /obs: image
  - override /action: discrete

env:
  max_steps: 400  # not in the paper; the expert needs 153 steps (median, max 245) on fig1
train:
  total_steps: 50000
  eval_every: 5000
  eval_episodes: 20
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/paper_fig7b/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      algo: dsac_ae
      reward: full,dense,sparse
      seed: 0,1,2
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
