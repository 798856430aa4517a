# The guidewire in MuJoCo: a planar chain of elastic hinges whose bending stiffness the
# `discrete` integrator treats implicitly, with an angled tip the robot's roll points left,
# right or ahead. Its parameters: vasctk/config/backends.py (MujocoWireParams).
defaults:
  - /schema/backend/mujoco@_here_

name: mujoco
