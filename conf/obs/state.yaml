# Path-following features for one device (thesis Table 3.4)
defaults:
  - obs_schema

kind: state
