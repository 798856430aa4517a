"""A robot emulator: the vasctk protocol on a pseudo-terminal, physics from PyBullet, and a
camera stream of rendered colour frames over HTTP (MJPEG).

It behaves as the firmware of a real 2-DOF robot should: motion commands run in real time,
the watchdog stops the motors when the host falls silent, the motor current follows the
force on the wire, and a repeated sequence number is answered from the reply cache without
moving twice. Fault injection (garbled bytes, dropped or delayed replies, disconnect,
over-current) exercises the driver's error handling. Events (stops, watchdog trips, faults)
are appended as JSON lines to ``events.jsonl`` next to the endpoint file.

Its parts, each tested on its own: the serial line ([`link`][vasctk.robot.emulator.link]), the
firmware's protocol ([`firmware`][vasctk.robot.emulator.firmware]), the physics loop with watchdog
and current sensor ([`motors`][vasctk.robot.emulator.motors]), the fault injector
([`faults`][vasctk.robot.emulator.faults]) and the camera server
([`camera_server`][vasctk.robot.emulator.camera_server]).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from ...config.backends import EmulatorConfig, MujocoWireParams, WireParams
from ...phantoms.tree import VesselTree
from ..render import CameraModel, FrameRenderer
from .camera_server import CameraServer
from .events import EventLog
from .faults import FaultInjector
from .firmware import FIRMWARE, Firmware
from .link import PtyLink
from .motors import Motors

__all__ = ["FIRMWARE", "RobotEmulator", "spawn"]
log = logging.getLogger(__name__)


class RobotEmulator:
    """The parts put together: host lines from the link go to the firmware, its replies
    through the fault injector back; the physics and camera threads run beside."""

    def __init__(
        self,
        tree: VesselTree,
        cfg: EmulatorConfig,
        wire: WireParams | MujocoWireParams | None = None,
    ):
        wire = wire or WireParams()
        if cfg.tick_s <= 0:  # tick at the simulator's own time step
            cfg = dataclasses.replace(cfg, tick_s=0.5 / wire.substeps)
        self.cfg, self.tree = cfg, tree
        rng = np.random.default_rng(cfg.seed)
        self.event = EventLog()
        self.faults = FaultInjector(cfg.faults, rng, self.event)
        self.motors = Motors(tree, cfg, wire, self.faults, rng, self.event)
        self.firmware = Firmware(cfg, self.motors, self.faults, self.event)
        self.link = PtyLink()
        self.port = self.link.port
        self.camera = CameraModel()
        renderer = FrameRenderer(tree, self.camera, seed=cfg.seed)
        self.camera_server = CameraServer(
            lambda: renderer.render(self.motors.wire_points()), cfg.fps, cfg.http_port
        )
        self.camera_url = self.camera_server.url
        self._stop = threading.Event()

    def endpoint(self) -> dict:
        """Where to reach it and what a calibration needs to know about the plate."""
        outset = self.camera.to_roi_px(self.tree, self.tree.nodes[self.tree.outset])
        targets = [self.camera.to_roi_px(self.tree, self.tree.nodes[t]) for t in self.tree.targets]
        return {
            "port": self.port,
            "camera": self.camera_url,
            "roi": self.camera.roi(self.tree),
            "outset_px": [round(float(v), 1) for v in outset],
            "targets_px": [[round(float(v), 1) for v in t] for t in targets],
            "plate_width_mm": float(self.tree.plate_size[0]),
            "plate": self.tree.name,
            "pid": os.getpid(),
        }

    def serve(self) -> None:
        """Run until stopped (SIGINT/SIGTERM) or an injected disconnect."""
        if self.cfg.endpoint:
            path = Path(self.cfg.endpoint)
            path.parent.mkdir(parents=True, exist_ok=True)
            self.event.path = path.parent / "events.jsonl"
            tmp = path.with_suffix(".tmp")
            tmp.write_text(json.dumps(self.endpoint(), indent=2))
            tmp.replace(path)  # readers never see a half-written file
        threading.Thread(target=self.motors.run, args=(self._stop,), daemon=True).start()
        self.camera_server.start()
        log.info("robot emulator on %s, camera %s", self.port, self.camera_url)
        try:
            for line in self.link.lines(lambda: not self._stop.is_set()):
                reply = self.firmware.handle(line)
                if self.faults.disconnects(self.firmware.commands):
                    with self.motors.lock:
                        self.motors.halt()
                    return
                self._send(reply)
        finally:
            self.close()

    def _send(self, reply: bytes) -> None:
        data, delay_s = self.faults.outgoing(reply)
        if data is None:
            return
        if delay_s:
            threading.Timer(delay_s, lambda: self.link.write(data)).start()
        else:
            self.link.write(data)

    def close(self) -> None:
        if self._stop.is_set():
            return
        self._stop.set()
        self.camera_server.close()
        self.link.close()


def spawn(folder: Path, *overrides: str, timeout_s: float = 60.0) -> tuple[subprocess.Popen, dict]:
    """``vasctk robot emulate phantom=straight`` as a process of its own, as a real robot is;
    returns it and its endpoint (port, camera URL, calibration hints) once it serves.
    Its events go to ``folder/events.jsonl``, its output to ``folder/emulator.log``."""
    folder = Path(folder)
    endpoint, log_path = folder / "endpoint.json", folder / "emulator.log"
    with log_path.open("w") as out:  # a file, not a pipe nobody drains
        proc = subprocess.Popen(
            [sys.executable, "-m", "vasctk.cli", "robot", "emulate", "phantom=straight",
             f"emulator.endpoint={endpoint}", f"hydra.run.dir={folder / 'run'}", *overrides],
            stdout=out, stderr=subprocess.STDOUT,
        )  # fmt: skip
    deadline = time.monotonic() + timeout_s
    while not endpoint.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError(f"emulator did not start: {log_path.read_text()[-2000:]}")
        time.sleep(0.1)
    return proc, json.loads(endpoint.read_text())
