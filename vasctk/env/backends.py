"""Which implementation each ``backend`` config builds, picked by the config's type.

The configs (``config/schema.py``, ``config/backends.py``) know no implementation; this is
the one place that maps each to its backend. Each simulator is imported only when its config
is built, so composing or building a MuJoCo env loads no PyBullet, and a simulated env loads
neither the robot's serial and camera stack nor the recordings' reader.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..config.backends import BackendOptions, SerialBackendConfig
from ..config.schema import MujocoBackendConfig, PyBulletBackendConfig, ReplayBackendConfig

if TYPE_CHECKING:
    from ..phantoms.tree import VesselTree
    from ..physics.backend import Backend


def make_backend(
    cfg: BackendOptions, phantom: VesselTree | None, action_kind: str | None = None
) -> Backend:
    """The backend ``cfg`` configures, moving the wire in ``phantom`` (None for a backend
    that brings its own plate: ``cfg.calibrated_phantom()``); ``action_kind`` is what a
    recording's actions are checked against."""
    match cfg:
        case PyBulletBackendConfig():
            from ..physics.pybullet_backend import PyBulletBackend

            return PyBulletBackend(phantom, cfg.wire)
        case MujocoBackendConfig():
            from ..physics.mujoco_backend import MujocoBackend

            return MujocoBackend(phantom, cfg.wire)
        case ReplayBackendConfig():
            from ..recordings.replay import ReplayBackend

            return ReplayBackend(phantom, cfg.path, cfg.order, cfg.on_mismatch, action_kind)
        case SerialBackendConfig():
            from ..robot.backend import SerialBackend

            return SerialBackend(cfg)  # its phantom comes from the setup's calibration
    raise TypeError(f"{type(cfg).__name__} configures no backend: give backend=<a group option>")


def episodes_held(cfg: BackendOptions) -> int | None:
    """How many episodes the backend can serve before repeating them (a recording's intact
    ones; a damaged episode is not served); None: as many as asked."""
    if not isinstance(cfg, ReplayBackendConfig) or not cfg.path:
        return None
    from ..recordings import Recording

    return len(Recording(cfg.path).intact())
