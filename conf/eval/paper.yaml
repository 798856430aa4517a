defaults:
  - /schema/eval/eval@_here_

name: paper
episodes: 20
