# @package _global_
# A quick look at the simulated world (`vasctk rollout experiment=smoke`): short episodes on
# the Fig. 1 phantom.
env:
  max_steps: 100
