"""Real-robot path benchmarks against the emulator: command round trip over the pty, the
camera pipeline per frame, and the time from a motion's end to its observation."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from ..config.compose import compose
from ..env.make import make_env
from ..robot import vision
from ..robot.camera import Camera
from ..robot.driver import SerialRobot
from ..robot.emulator import spawn
from ..robot.render import CameraModel, FrameRenderer


def _percentiles(xs: list[float]) -> tuple[float, float]:
    return float(np.percentile(xs, 50)), float(np.percentile(xs, 99))


def pipeline_ms(frames: int = 50) -> dict[str, float]:
    """Mask and tip of rendered frames (fig1, wire inserted 60 mm), 480 × 480 px ROI."""
    env = make_env(compose(["phantom=fig1", "obs=state"]))
    env.reset(seed=0)
    for _ in range(25):
        env.step(0)
    renderer = FrameRenderer(env.phantom, CameraModel(), seed=0)
    seg = vision.SegmentationConfig()
    ref, lumen, outset = renderer.calibration(seg)
    mask_t, tip_t = [], []
    for _ in range(frames):
        frame = renderer.roi_frame(env.telemetry.wire_points)
        t0 = time.perf_counter()
        mask = vision.wire_mask(frame, ref, seg, lumen)
        t1 = time.perf_counter()
        vision.find_tip(mask, outset)
        tip_t.append((time.perf_counter() - t1) * 1e3)
        mask_t.append((t1 - t0) * 1e3)
    env.close()
    return {"camera pipeline: mask ms (p50)": float(np.median(mask_t)),
            "camera pipeline: tip ms (p50)": float(np.median(tip_t))}  # fmt: skip


def link(commands: int = 300) -> dict[str, float]:
    """STATUS round trips and frame latency against `vasctk robot emulate` on a pty."""
    with tempfile.TemporaryDirectory() as d:
        proc, ep = spawn(Path(d))
        try:
            robot = SerialRobot(ep["port"])
            robot.hello()
            rtt = []
            for _ in range(commands):
                t0 = time.perf_counter()
                robot.status()
                rtt.append((time.perf_counter() - t0) * 1e3)
            camera = Camera(ep["camera"])
            waits = []
            for _ in range(20):
                t = time.monotonic()
                camera.frame_after(t)
                waits.append((time.monotonic() - t) * 1e3)
            camera.close()
            robot.close()
        finally:
            proc.terminate()
            proc.wait(timeout=20)
    p50, p99 = _percentiles(rtt)
    return {"serial STATUS round trip ms (p50)": p50, "serial STATUS round trip ms (p99)": p99,
            "first frame after a request ms (p50)": float(np.median(waits))}  # fmt: skip


def run() -> dict[str, float]:
    return {**pipeline_ms(), **link()}
