"""``vasctk robot check``: is the robot there, does it move as told, what does it read?"""

from __future__ import annotations

import logging
import time

import numpy as np

from ..config.backends import SerialBackendConfig
from .camera import Camera
from .driver import RobotFault, SerialRobot

log = logging.getLogger(__name__)

# bounded motion test: (mm/s, deg/s, axis, expected travel in 0.5 s), each way and back
MOTIONS = ((2.0, 0.0, "translation", 1.0), (0.0, 30.0, "rotation", 15.0))


def check_robot(cfg: SerialBackendConfig) -> None:
    """Firmware and protocol, telemetry, the motion test against the encoders, the motor
    current during it, and (with ``cfg.camera``) one camera frame. Raises on any failure:
    ``RobotLinkError``, ``RobotFault`` or ``CameraError``, each naming what failed."""
    if not isinstance(cfg, SerialBackendConfig) or not cfg.port:
        raise ValueError("vasctk robot check needs backend=serial backend.port=<port>")
    robot = SerialRobot.from_config(cfg)
    try:
        info = robot.hello()
        log.info("robot on %s: firmware %s, %s", cfg.port, info["firmware"],
                 ", ".join(f"{k}={v}" for k, v in info.items() if k != "firmware"))  # fmt: skip
        st = robot.status()
        log.info("telemetry: %s", st)
        currents = [st.current_ma]
        for v, w, axis, expect in MOTIONS:
            for sign in (1.0, -1.0):
                before = robot.status()
                robot.move(sign * v, sign * w, 0.5)
                t_end = time.monotonic() + 0.6
                while time.monotonic() < t_end:
                    currents.append(robot.status().current_ma)
                    time.sleep(0.05)
                after = robot.status()
                moved = (after.position_mm - before.position_mm if axis == "translation"
                         else after.angle_deg - before.angle_deg)  # fmt: skip
                if abs(moved - sign * expect) > 0.5 * expect:
                    raise RobotFault(
                        "CHK",
                        f"{axis} moved {moved:.2f} instead of {sign * expect:.2f}: "
                        "check the drive, encoder and limits",
                    )
                log.info("%s %+.0f: moved %+.2f (expected %+.2f)", axis, sign, moved,
                         sign * expect)  # fmt: skip
        log.info("motor current during the test: min %.0f, median %.0f, max %.0f mA",
                 min(currents), float(np.median(currents)), max(currents))  # fmt: skip
        if cfg.camera:
            frame = Camera.snapshot(cfg.camera)
            log.info("camera %s: %dx%d frames", cfg.camera, frame.shape[1], frame.shape[0])
        log.info("robot check passed")
    finally:
        robot.close()
