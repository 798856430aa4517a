# @package _global_
# A CPU budget for the paper presets — NOT the paper's settings. Each run: 10k env steps
# (paper: 50k) at one update per env step, 64 px images (paper: 140) with an 8 px marker
# along the tip's heading and the previous wire frame as a third channel (at 64 px the
# paper's one-pixel wire does not show the heading; see README "Learning that works"),
# batch 64 (512), target EMA 5e-3 (3e-5), 1k random steps (2k), 3-step TD targets; 3 seeds
# as in the paper; evaluations of 20 episodes every 2.5k steps. How each learner is trained
# at this budget (demonstrations, behaviour cloning, temperature, reward scale) is in
# conf/budget_recipe/cpu_<algo>_<obs>.yaml. Episode limits come from the preset (400 steps
# on fig1, 600 on fig8: at least twice what the expert needs). Split evaluations use
# 2 targets x 2 runs per anatomy and a 300-step limit (thesis: 5 x 5, 1000). The rewards
# stay the preset's: the studies compare the paper's rewards.
budget_note: >-
  Budget: CPU (budget=cpu). 10k env steps instead of 50k at one update per step, 64 px
  images instead of 140 with an 8 px tip-heading marker and the previous wire frame, batch
  64 instead of 512, target EMA 5e-3 instead of 3e-5, 1k random steps instead of 2k,
  3-step TD targets; image learners also get 20 expert demonstrations with behaviour
  cloning (conf/budget_recipe/); 3 seeds; split evaluations with 2 targets x 2 runs per
  anatomy and a 300-step limit. Not the papers' settings.
obs:
  image_size: 64
  tip_marker_px: 8
  frames: 2
algo:
  batch_size: 64
  updates_per_step: 1.0
  target_ema: 0.005
  random_steps: 1000
  learning_starts: 1000
  n_step: 3
eval:  # for eval=split (thesis_split): 2 targets × 2 runs per anatomy, limit 300 steps
  episodes: 2
  targets_per_anatomy: 2
  max_steps: 300
train:
  total_steps: 10000
  eval_every: 2500
  eval_episodes: 20
  checkpoint_every: 2500
  log_every: 500
