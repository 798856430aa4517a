# {forward, backward} x {static, CCW slow, CCW fast, CW slow, CW fast}
defaults:
  - action_schema

kind: discrete
