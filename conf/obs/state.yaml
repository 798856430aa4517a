# Path-following features for one device (thesis Table 3.4)
defaults:
  - /schema/obs/obs@_here_

kind: state
