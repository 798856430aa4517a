"""The simulated wire a backend config describes, built from its parameters' type, for the
parts that run a simulator of their own (the robot's emulator)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..config.backends import MujocoWireParams, WireParams

if TYPE_CHECKING:
    from ..phantoms.tree import VesselTree
    from .mujoco_backend import MujocoBackend
    from .pybullet_backend import PyBulletBackend


def make_simulator(
    tree: VesselTree, wire: WireParams | MujocoWireParams
) -> PyBulletBackend | MujocoBackend:
    """PyBullet for [`WireParams`][vasctk.config.backends.WireParams], MuJoCo for
    [`MujocoWireParams`][vasctk.config.backends.MujocoWireParams]; each simulator is imported only
    when asked for."""
    if isinstance(wire, MujocoWireParams):
        from .mujoco_backend import MujocoBackend

        return MujocoBackend(tree, wire)
    if isinstance(wire, WireParams):
        from .pybullet_backend import PyBulletBackend

        return PyBulletBackend(tree, wire)
    raise TypeError(f"no simulator takes wire parameters of type {type(wire).__name__}")
