# The thesis's protocol (Sec. 3.1, 3.8): train / val / test anatomy sets (test anatomies are
# never trained or validated on), several targets per anatomy, 5 runs each, limit 1000 steps;
# checkpoint chosen on val, reported on test.
defaults:
  - /schema/eval/eval@_here_

name: split
episodes: 5
max_steps: 1000
splits: [train, val, test]
targets_per_anatomy: 5
select_checkpoint: true
