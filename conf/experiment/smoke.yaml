# @package _global_
# A quick look at the simulated world: a few random-policy episodes on the Fig. 1 phantom.
rollout:
  policy: random
  episodes: 3
env:
  max_steps: 100
