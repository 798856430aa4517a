# @package _global_
# Continuous SAC (the thesis's algorithm and reward, Sec. 2.2 and Algorithm 3) on
# path-following features (obs=state) on fig1, 3 seeds of 40k steps, then a report:
# `vasctk train experiment=fig1_continuous` (results: docs/results/index.md and
# docs/results/learning.md).
# NOT the thesis's settings (Table 3.5); what differs, each from experiment=fig1_state's
# recipe (see its header for why):
# - action.max_rotation = 0.53 rad an action (thesis 0.3): at 0.5 s an action the discrete
#   robot's fast turn is 30°, and with 0.3 rad the scripted expert turns too slowly at
#   fig1's forks (fewer successes, longer episodes); at 0.53 it makes the discrete
#   expert's moves;
# - 20 scripted-expert episodes recorded into the run first (train.prefill=expert:20), a
#   quarter of every batch, with behaviour cloning on them (‖tanh μ(s) − a_demo‖², weight 1);
# - the last 4 signed feature vectors as the observation (obs.frames=4), normalised;
# - a jammed tip ends the episode; episodes of 400 steps (the expert needs about 130);
# - 3-step TD targets; 1k random steps (thesis 5k), updates from 1k transitions;
# - the paper's safe term beside the thesis's reward, scaled to it (reward.terms, −5 when the
#   force passes the threshold, the step on which end_on_unsafe ends the episode: as large
#   as the goal bonus, 50 × 0.1): without it a policy that pushes into a wrong branch until
#   the force limit loses nothing but the reward it would have earned.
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
