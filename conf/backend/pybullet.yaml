defaults:
  - pybullet_schema
  - wire: standard  # or angled: conf/backend/wire/

name: pybullet
