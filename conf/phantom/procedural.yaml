# A generated anatomy; pick it with phantom.name=proc<seed> (train: 0-3, val: 100-101, test: 200-204).
defaults:
  - /schema/phantom/phantom@_here_

name: proc0
n_bifurcations: 4
tortuosity: 0.5
