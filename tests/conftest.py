import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from vasctk.config.compose import compose
from vasctk.physics.backend import Telemetry


def slowdown() -> float:
    """How many times slower than idle this machine runs now: its load per core, at least 1.
    CI may run on a busy machine (load 8-12 on 2 cores made fixed 120-300 s deadlines fail),
    so every deadline in the tests is a budget measured idle times this factor."""
    try:
        load = os.getloadavg()[0]
    except OSError:
        return 1.0
    return max(1.0, load / (os.cpu_count() or 1))


def slow(seconds: float) -> float:
    """A deadline of ``seconds`` on an idle machine, scaled to the load right now."""
    return seconds * slowdown()


def pytest_configure(config) -> None:
    """Under `make test`'s workers (pytest-xdist) each worker, and every process it starts,
    computes on one thread, so two workers on 2 cores do not run torch's default of a
    thread per core each (with it, the SAC-Discrete learning test took 91 s beside another
    worker, 30 s alone)."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        os.environ["OMP_NUM_THREADS"] = "1"
        import torch

        torch.set_num_threads(1)


def pytest_collection_modifyitems(config, items) -> None:
    """pytest-timeout's limit (pyproject: 300 s idle) scaled by the load at collection."""
    limit = config.getini("timeout")
    factor = slowdown()
    if not limit or factor <= 1.0:
        return
    for item in items:
        if item.get_closest_marker("timeout") is None:
            item.add_marker(pytest.mark.timeout(float(limit) * factor))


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


def ctrl_c_delivered() -> None:
    """A child of a shell's background job inherits SIGINT ignored; a user's terminal
    delivers it, so the child gets the default disposition (Python maps it to Ctrl-C)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def vasctk(*args, timeout=300, cwd=None):
    """Run the `vasctk` CLI in a subprocess, as a user would (in ``cwd``, if given)."""
    return subprocess.run(
        [sys.executable, "-m", "vasctk.cli", *args],
        capture_output=True, text=True, timeout=slow(timeout), cwd=cwd,
    )  # fmt: skip


@pytest.fixture(scope="session")
def dsac_run(tmp_path_factory):
    """DSAC-AE (focal) in the default async mode on the straight phantom: 600 env steps."""
    run_dir = tmp_path_factory.mktemp("dsac") / "run"
    res = vasctk(
        "train",
        "experiment=smoke_train",
        "train.mode=async",
        "train.tensorboard=true",
        f"hydra.run.dir={run_dir}",
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return run_dir
