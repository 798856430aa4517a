"""Which implementation each ``backend`` config builds, picked by the config's type.

The configs (``config/schema.py``, ``config/backends.py``) know no implementation; this is
the one place that maps each to its backend (a simulator: ``physics.simulators``, by the
wire's parameters, which the robot's emulator builds too). Each is imported only when its
config is built, so composing or building a MuJoCo env loads no PyBullet, and a simulated env loads
neither the robot's serial and camera stack nor the recordings' reader.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..config.backends import BackendOptions, SerialBackendConfig
from ..config.schema import MujocoBackendConfig, PyBulletBackendConfig, ReplayBackendConfig
from ..physics.simulators import make_simulator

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
        case PyBulletBackendConfig() | MujocoBackendConfig():
            return make_simulator(_given(phantom, cfg), cfg.wire)
        case ReplayBackendConfig():
            from ..recordings.replay import ReplayBackend

            return ReplayBackend(
                _given(phantom, cfg), cfg.path, cfg.order, cfg.on_mismatch, action_kind
            )
        case SerialBackendConfig():
            from ..robot.backend import SerialBackend

            return SerialBackend(cfg)  # its phantom comes from the setup's calibration
    raise TypeError(f"{type(cfg).__name__} configures no backend: give backend=<a group option>")


def _given(phantom: VesselTree | None, cfg: BackendOptions) -> VesselTree:
    if phantom is None:
        raise TypeError(f"{type(cfg).__name__} moves a wire in a phantom: give one")
    return phantom


def episodes_held(cfg: BackendOptions) -> int | None:
    """How many episodes the backend can serve before repeating them (a recording's intact
    ones; a damaged episode is not served); None: as many as asked."""
    if not isinstance(cfg, ReplayBackendConfig) or not cfg.path:
        return None
    from ..recordings import Recording

    return len(Recording(Path(cfg.path)).intact())
