defaults:
  - /schema/backend/pybullet@_here_
  - wire: standard  # or angled: conf/backend/wire/

name: pybullet
