# {forward, backward} x {static, CCW slow, CCW fast, CW slow, CW fast}
defaults:
  - /schema/action/action@_here_

kind: discrete
