# @package _global_
# Continuous SAC (the thesis's algorithm and reward, Sec. 2.2 and Algorithm 3) on
# path-following features (obs=state) on fig1, 3 seeds, then a report:
# `vasctk train experiment=fig1_continuous`. Measured (2026-12-16, docs/results/
# fig1_continuous_safe/): best checkpoints 100, 100 and 100 % on 20 held-out episodes
# (seeds 0, 1, 2), every seed >= 80 % at each of its last three evaluations (95-100 % at
# the last); at 25k steps 95, 85, 100 %. Without the unsafe-end penalty (2026-12-15, 25k,
# docs/results/fig1_continuous/): 80, 100, 100 %, last evaluations 50, 100, 80 %: a policy
# that pushed into a wrong branch until the force limit ended the episode lost nothing but
# the reward it would have earned, and the critic did not learn to avoid it. Always-forward
# and random 0 %, the expert 100 %. 43 min a run with 3 side by side on 2 cores (25k steps
# as a sweep, then resumed to 40k).
# On the graded shaft, the default wire since 2026-12-18, one fresh 40k run per seed:
# 100, 95 and 95 % (docs/results/fig1_continuous_proximal6/; the expert 100 %).
# On the walls of 2026-12-16, one fresh 40k run per seed (2026-12-16, docs/results/
# fig1_continuous_walls11/): 100, 95 and 95 % held out, >= 90 % at each of the last three
# evaluations of every seed; 75 min a run with 3 side by side beside other work.
# NOT the thesis's settings (Table 3.5); what differs, each from experiment=fig1_state's
# recipe (see its header for the measurements behind them):
# - action.max_rotation = 0.53 rad an action (thesis 0.3): at 0.5 s an action the discrete
#   robot's fast turn is 30°, and with 0.3 rad the scripted expert turned too slowly at
#   fig1's forks: 90 % success, median 218 steps, against 100 % and 131 steps at 0.53
#   (the same moves as the discrete expert; 20 episodes, seeds 10000-10019);
# - 20 scripted-expert episodes recorded into the run first (train.prefill=expert:20), a quarter
#   of every batch, with behaviour cloning on them (‖tanh μ(s) − a_demo‖², weight 1);
# - the last 4 signed feature vectors as the observation (obs.frames=4), normalised;
# - a jammed tip ends the episode; episodes of 400 steps (the expert needs 131, median);
# - 3-step TD targets; 1k random steps (thesis 5k), updates from 1k transitions;
# - the paper's safe term beside the thesis's reward, scaled to it (reward.terms, −5 when the
#   force passes the threshold, the step on which end_on_unsafe ends the episode: as large
#   as the goal bonus, 50 × 0.1); 40k steps (seed 1 was at 85 % held out at 25k).
defaults:
  - override /phantom: fig1
  - override /algo: sac
  - override /obs: state
  - override /action: continuous
  - override /reward: path_following

obs:
  signed_features: true
  frames: 4
action:
  max_rotation: 0.53
reward:
  terms: [safe, path_following]
  safe:
    penalty: 5.0
env:
  max_steps: 400
  end_on_unsafe: true
algo:
  random_steps: 1000
  learning_starts: 1000
  n_step: 3
  normalize_obs: true
  demo_fraction: 0.25
  bc_weight: 1.0
train:
  prefill: expert:20
  mode: sync
  total_steps: 40000
  eval_every: 2500
  eval_episodes: 20
  checkpoint_every: 2500
  log_every: 500
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/multirun/fig1_continuous/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      seed: 0,1,2
  callbacks:
    report:
      _target_: vasctk.report.callback.ReportWhenSweepEnds
