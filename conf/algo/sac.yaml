# Continuous SAC as in the thesis (Table 3.5): use with action=continuous, obs=state or image.
defaults:
  - continuous_sac_schema

name: sac
