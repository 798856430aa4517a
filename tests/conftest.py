import numpy as np
import pytest

from vasctk.config.compose import compose
from vasctk.physics.backend import Telemetry


@pytest.fixture(scope="session")
def cfg():
    return compose([])


def telemetry_at(xy, force: float = 0.0) -> Telemetry:
    """Telemetry of a wire whose tip is at ``xy`` (mm), for tracker and reward tests."""
    xy = np.asarray(xy, dtype=float)
    return Telemetry(
        tip=xy,
        tip_direction=np.array([0.0, 1.0]),
        wire_points=np.stack([xy - [0, 5], xy]),
        force=force,
        insertion=0.0,
        rotation=0.0,
        time=0.0,
    )
