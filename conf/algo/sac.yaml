# Continuous SAC as in the thesis (Table 3.5): use with action=continuous, obs=state or image.
defaults:
  - /schema/algo/continuous_sac@_here_

name: sac
