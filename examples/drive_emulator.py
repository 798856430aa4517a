"""Drive a robot over a serial port, here the emulator on a pseudo-terminal: the path a
real robot takes (docs/robot.md), with nothing simulated on the vasctk side.

    python examples/drive_emulator.py --out outputs/examples/robot

Starts `vasctk robot emulate` as its own process (a pty for the serial link, an MJPEG
camera stream), calibrates the camera from one frame (`vasctk robot calibrate`), then runs
evaluation episodes with `backend=serial`: commands go out over the link, telemetry and
camera frames come back, and the same rewards and metrics are computed from them.
"""

from __future__ import annotations

import argparse
import logging
import signal
import subprocess
import sys
from pathlib import Path

from vasctk import api
from vasctk.robot.emulator import spawn

log = logging.getLogger("example")


def main(out: Path, steps: int) -> float:
    (out / "emulator").mkdir(parents=True, exist_ok=True)
    emulator, endpoint = spawn(out / "emulator")  # the robot: phantom=straight behind it
    try:
        log.info("robot on %s, camera %s", endpoint["port"], endpoint["camera"])
        calibration = out / "calibration"
        subprocess.run(
            [sys.executable, "-m", "vasctk.cli", "robot", "calibrate",
             f"calibrate.endpoint={out / 'emulator' / 'endpoint.json'}", f"out={calibration}"],
            check=True, capture_output=True,
        )  # fmt: skip
        serial = ["backend=serial", f"backend.port={endpoint['port']}",
                  f"backend.camera={endpoint['camera']}", f"backend.calibration={calibration}",
                  "env.action_interval=0.2", "obs.image_size=64", f"env.max_steps={steps}",
                  "eval.episodes=1"]  # fmt: skip
        episodes = api.evaluate_policy("forward", serial, out / "eval")
        progress = float(episodes.progress.iloc[0])
        log.info("forward for %d steps on the robot: progress %.2f", steps, progress)
        return progress
    finally:
        emulator.send_signal(signal.SIGTERM)  # the emulator stops its motors and exits
        emulator.wait(timeout=20)


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/examples/robot"),
        help="the folder it writes into (default: %(default)s)",
    )
    parser.add_argument(
        "--steps", type=int, default=20, help="environment steps to run (default: %(default)s)"
    )
    args = parser.parse_args()
    main(args.out, args.steps)
