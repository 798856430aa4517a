# @package _global_
# budget=cpu on fig1: a jammed tip (force over the safety threshold) ends the episode, as a
# robot's current limit would. The expert never jams on fig1 (100 % with it, docs/physics.md)
# and the learners stop wasting steps pushing into a wall; on fig8 the expert jams 0-10
# times an episode in the tortuous trunk, so fig8 keeps going (no file for it).
env:
  end_on_unsafe: true
