"""``backend=serial``: a real 2-DOF robot over a serial port, seen by a fixed camera.

Each action is one bounded ``MOVE`` (the robot stops by itself at the end of the action
interval, so a slow host never leaves the wire moving). While it runs, the motor current is
polled; above ``current_limit_ma`` the backend sends ``STOP`` at once, and the telemetry says
so (``safety_stop``): the env gives the safe penalty and ends the episode. The observation is
the camera frame after the move, through the calibrated pipeline.

Any exception in a step stops the motors before it propagates; so do closing the env, Ctrl-C
and the end of the process (the driver's ``atexit`` hook).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from ..config.backends import SerialBackendConfig
from ..phantoms.tracking import PathTracker
from ..phantoms.tree import VesselTree, resample_polyline
from ..physics.backend import Backend, RobotCommand, StartState, Telemetry
from . import protocol as P
from .calibration import Calibration
from .camera import Camera
from .driver import RobotFault, RobotLinkError, SerialRobot
from .vision import WireDetection, crop, find_tip, wire_mask

log = logging.getLogger(__name__)
WIRE_POINTS = 32  # the camera centerline, resampled: a fixed shape for recordings


class SerialBackend(Backend):
    def __init__(self, cfg: SerialBackendConfig, calibration: Calibration | None = None) -> None:
        if not cfg.port or not cfg.camera or not cfg.calibration:
            raise ValueError(
                "backend=serial needs backend.port=<serial port>, backend.camera=<device, "
                "file or URL> and backend.calibration=<folder from `vasctk robot calibrate`>"
            )
        self.cfg = cfg
        self.cal = calibration or Calibration.load(cfg.calibration)
        self.phantom: VesselTree = self.cal.phantom()
        self._reference, self._lumen = self.cal.reference(), self.cal.lumen()
        self._tracker = PathTracker(self.phantom)  # the reset measures the tip along the path
        self.camera = Camera(cfg.camera)
        try:
            self.robot = SerialRobot.from_config(cfg)
            self.info = self.robot.hello()
        except Exception:
            self.camera.close()
            raise
        log.info(
            "robot %s on %s (protocol %s)", self.info["firmware"], cfg.port, self.info["proto"]
        )
        self._last_tip = self.phantom.nodes[self.phantom.outset].copy()
        self._last_dir = np.asarray(self.phantom.outset_direction, np.float64)
        self._t0 = time.monotonic()
        self._stops_in_a_row = 0  # over-current stops since the last step that made none
        self._reset_stops = 0  # of those, the ones made while resetting the wire
        self.over_current_stops = 0  # every one this run, in steps and in resets
        self._warned_travel_limit = False
        self._last_flags: set[str] = set()

    # ------------------------------------------------------------------ observation
    def detect(self, after: float) -> WireDetection:
        frame = crop(self.camera.frame_after(after), self.cal.roi)
        mask = wire_mask(frame, self._reference, self.cal.segmentation, self._lumen)
        return find_tip(mask, np.asarray(self.cal.outset_px), self.cal.segmentation.min_wire_px)

    def _telemetry(self, det: WireDetection, current_ma: float, stopped: bool) -> Telemetry:
        st = self.robot.status()
        extras = {"current_ma": float(current_ma), "over_current": float(stopped)}
        if det.tip is not None:
            self._last_tip = self.cal.to_mm(det.tip)
            if det.direction is not None:
                d = np.array([det.direction[0], -det.direction[1]])  # image rows point down
                self._last_dir = d / np.linalg.norm(d)
        else:
            extras["tip_lost"] = 1.0
        points = None
        if len(det.centerline) >= 2:
            points = resample_polyline(self.cal.to_mm(det.centerline), count=WIRE_POINTS)
        return Telemetry(
            tip=self._last_tip.copy(),
            tip_direction=self._last_dir.copy(),
            wire_points=points,
            force=max(0.0, float(current_ma) - self.cfg.idle_current_ma) * self.cfg.newton_per_ma,
            insertion=st.position_mm,
            rotation=float(np.radians(st.angle_deg)),
            time=time.monotonic() - self._t0,
            wire_mask=det.mask,
            safety_stop=stopped,
            extras=extras,
        )

    def _tip_s(self, det: WireDetection) -> float | None:
        """Arclength of the tip's projection on the correct path (mm), None if not seen."""
        if det.tip is None:
            return None
        _, k = self._tracker.project(self.cal.to_mm(det.tip))
        return float(self._tracker.s[k])

    # ------------------------------------------------------------------ Backend
    def reset(self, start: StartState, seed: int | None = None) -> Telemetry:
        """The paper's reset: retract (or advance) until the tip is ``start.insertion`` mm
        (10-15 px) along the path from the outset, then turn the wire by a random angle."""
        cfg = self.cfg
        with self._stop_on_error():
            st = self.robot.status()
            if set(st.flags) & set(P.FAULT_FLAGS):
                log.info("clearing latched robot faults %s before the episode", st.flags)
                self.robot.clear_faults()
            deadline = time.monotonic() + cfg.reset_timeout_s
            det = self.detect(time.monotonic())
            while True:
                s = self._tip_s(det)
                error = start.insertion if s is None else s - start.insertion
                if s is not None and abs(error) <= cfg.reset_tolerance_mm:
                    break
                if time.monotonic() > deadline:
                    seen = "not seen" if s is None else f"at {s:.1f} mm"
                    if self._reset_stops:  # the wire could not move: not a camera fault
                        raise RobotFault("OC", self._over_current_message("the reset timed out"))
                    raise RobotFault(  # not a link fault: the robot is stopped on the way out
                        "RESET",
                        f"tip not within {cfg.reset_tolerance_mm} mm of "
                        f"{start.insertion:.1f} mm from the outset after "
                        f"{cfg.reset_timeout_s:.0f} s (tip {seen}); check the camera and "
                        "calibration",
                    )
                # wire out of view: advance until it shows; else move by the error
                v = cfg.reset_speed_mm_s * (1.0 if s is None else -np.sign(error))
                dt = min(abs(error) / cfg.reset_speed_mm_s, 1.0) if s is not None else 0.5
                _, stopped = self._move_and_wait(v, 0.0, max(dt, 0.05))
                self._count_safety_stop(stopped, resetting=True)
                if "LIM" in self._last_flags:
                    seen = "not seen" if s is None else f"at {s:.1f} mm along the path"
                    raise RobotFault(
                        "LIM",
                        f"travel limit reached while resetting the wire to {start.insertion:.1f} "
                        f"mm (tip {seen}): the robot cannot move it further that way; check "
                        "the wire's travel and the calibration's outset",
                    )
                det = self.detect(time.monotonic())
            turn = float(np.degrees((start.rotation + np.pi) % (2 * np.pi) - np.pi))
            if abs(turn) > 1.0:
                w = np.sign(turn) * cfg.max_rotation_deg_s
                _, stopped = self._move_and_wait(0.0, w, abs(turn) / cfg.max_rotation_deg_s)
                self._count_safety_stop(stopped, resetting=True)
            det = self.detect(time.monotonic())
            return self._telemetry(det, self.robot.status().current_ma, False)

    def _move_and_wait(self, v: float, w: float, duration: float) -> tuple[float, bool]:
        """One bounded move; polls the current and stops at once above the limit.
        Returns the peak current and whether a safety stop was made."""
        t_end = time.monotonic() + duration
        move_end = time.monotonic() + self.robot.move(v, w, duration)
        peak = 0.0
        while True:
            # a MOVE lasts at most the watchdog period: send the rest before it runs out
            now = time.monotonic()
            if t_end - now > 0 and move_end - now < 1.5 * self.cfg.poll_s:
                move_end = now + self.robot.move(v, w, t_end - now)
            st = self.robot.status()
            self._last_flags = set(st.flags)
            peak = max(peak, st.current_ma)
            if st.current_ma > self.cfg.current_limit_ma or "OC" in st.flags:
                self.robot.stop()
                log.warning(
                    "motor current %.0f mA above the %.0f mA limit: robot stopped",
                    st.current_ma, self.cfg.current_limit_ma,
                )  # fmt: skip
                return peak, True
            left = t_end - time.monotonic()
            if left <= 0:
                return peak, False
            time.sleep(min(self.cfg.poll_s, left))

    def step(self, command: RobotCommand, duration: float) -> Telemetry:
        with self._stop_on_error():
            peak, stopped = self._move_and_wait(
                command.translation_speed, float(np.degrees(command.rotation_speed)), duration
            )
            self._count_safety_stop(stopped)
            det = self.detect(time.monotonic())
            tel = self._telemetry(det, peak, stopped)
            at_limit = "LIM" in self._last_flags
            tel.extras["travel_limit"] = float(at_limit)
            if at_limit and not self._warned_travel_limit:
                self._warned_travel_limit = True  # once a run: a policy may keep pushing
                log.warning(
                    "the robot is at its travel limit: it cannot insert the wire further "
                    "(it moves again when retracted)"
                )
            return tel

    def _count_safety_stop(self, stopped: bool, resetting: bool = False) -> None:
        """Count every over-current stop, in steps and in resets. A jam that outlasts resets
        must end the run, naming the over-current, not record 1-step episodes forever or
        time the reset out as if the camera had lost the tip. Only a step that moves
        without a stop clears the count: a reset that ends does not free a jammed wire."""
        if stopped:
            self.over_current_stops += 1
            self._stops_in_a_row += 1
            self._reset_stops += resetting
        elif not resetting:
            self._stops_in_a_row = self._reset_stops = 0
        limit = self.cfg.max_consecutive_safety_stops
        if limit and self._stops_in_a_row >= limit:
            raise RobotFault("OC", self._over_current_message("the run ends"))

    def _over_current_message(self, outcome: str) -> str:
        n = self._reset_stops
        in_resets = f", {n} of them while resetting the wire" if n else ""
        return (
            f"over-current: the motors went above the {self.cfg.current_limit_ma:.0f} mA "
            f"limit and were stopped {self._stops_in_a_row} times in a row{in_resets} "
            f"({self.over_current_stops} this run), so {outcome}: the wire is jammed or the "
            "robot is faulty; free it, then run again (at most "
            f"backend.max_consecutive_safety_stops={self.cfg.max_consecutive_safety_stops} "
            "stops in a row)"
        )

    @contextmanager
    def _stop_on_error(self) -> Iterator[None]:
        try:
            yield
        except RobotLinkError:
            raise  # the link is gone: nothing can be sent (the robot's watchdog stops it)
        except BaseException as e:  # Ctrl-C included
            try:
                self.robot.stop()
            except (RobotLinkError, RobotFault) as stop_error:
                log.error("after %r: %s", e, self.robot.stop_outcome(stop_error))
            raise

    def close(self) -> None:
        self.robot.close()
        self.camera.close()
