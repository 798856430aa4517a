defaults:
  - pybullet_schema

name: pybullet
