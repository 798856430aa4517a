"""The physics loop: the robot's two motors driving the simulated wire in real time, the
watchdog that stops them when the host falls silent, and the motor-current sensor."""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np

from ...config.backends import EmulatorConfig, MujocoWireParams, WireParams
from ...phantoms.tree import VesselTree
from ...physics.backend import RobotCommand, StartState, Telemetry
from ...physics.simulators import make_simulator
from .events import EventLog
from .faults import FaultInjector

RETRACTED_MM = -10.0  # the carriage's back stop: the wire withdrawn into the introducer


@dataclasses.dataclass
class Motion:
    v: float = 0.0  # mm/s
    w: float = 0.0  # deg/s
    start: float = 0.0  # monotonic time the motion was commanded
    until: float = 0.0  # monotonic end of a MOVE; inf for SPEED


class Motors:
    """Motion commands in, simulated wire out. Every method expects ``lock`` held, except
    ``run`` (the physics thread), which takes it each tick."""

    def __init__(
        self,
        tree: VesselTree,
        cfg: EmulatorConfig,
        wire: WireParams | MujocoWireParams,
        faults: FaultInjector,
        rng: np.random.Generator,
        event: EventLog,
    ) -> None:
        self.cfg, self.faults, self.rng, self.event = cfg, faults, rng, event
        self.sim = make_simulator(tree, dataclasses.replace(wire, substeps=cfg.substeps))
        # the wire starts withdrawn into the introducer, out of the camera's view
        self.tel: Telemetry = self.sim.reset(StartState(insertion=-5.0, rotation=0.0))
        self.travel = cfg.travel_mm or self.sim.wire_length - 5.0
        self.motion = Motion()
        self.flags: set[str] = set()  # latched protocol flags (P.FAULT_FLAGS)
        self.current_ma = self._filtered_ma = cfg.idle_current_ma
        self.last_rx = time.monotonic()  # the host's last command (the watchdog's clock)
        self.lock = threading.Lock()
        self._simulated_to = time.monotonic()
        self._pending = 0.0

    @property
    def moving(self) -> bool:
        return bool(self.motion.v or self.motion.w)

    def command(self, v: float, w: float, duration_s: float, now: float) -> None:
        """Run at ``v`` mm/s and ``w`` deg/s for ``duration_s`` (inf: until told otherwise),
        the running motion simulated up to ``now`` first."""
        self.advance(now)
        self.motion = Motion(v, w, now, now + duration_s)
        self.flags.discard("WD")

    def stop(self, now: float) -> None:
        self.advance(now)
        self.halt()

    def halt(self) -> None:
        self.motion = Motion()
        self._pending = 0.0

    def tick(self, now: float) -> None:
        """One pass of the physics loop: the watchdog, the motion up to ``now``, the current."""
        if self.moving and now - self.last_rx > self.cfg.watchdog_s:
            self.advance(self.last_rx + self.cfg.watchdog_s)
            self.halt()
            self.flags.add("WD")
            self.event("watchdog_stop", silent_s=round(now - self.last_rx, 3))
        force = self.advance(now)
        self.current_ma = self.current_reading(force, self.moving)

    def run(self, stop: threading.Event) -> None:
        """The physics thread: ``tick`` every ``tick_s`` until ``stop``."""
        while not stop.is_set():
            time.sleep(self.cfg.tick_s)
            with self.lock:
                self.tick(time.monotonic())

    def advance(self, now: float) -> float:
        """Simulate the running motion up to ``now`` (in ticks; returns the peak force).

        Exactly the wall time the motion was active is simulated, so a loaded machine makes
        the loop late, not the wire short of its commanded travel."""
        m, force = self.motion, 0.0
        active = min(now, m.until) - max(self._simulated_to, m.start)
        self._simulated_to = now
        if (m.v or m.w) and active > 0:
            v = m.v
            pos = self.tel.insertion
            if (v > 0 and pos >= self.travel) or (v < 0 and pos <= RETRACTED_MM):
                v = 0.0
                self.flags.add("LIM")
            # whole ticks only (a sliver of a step reads as a huge force); the remainder
            # carries over to the next call, at most one tick is lost when a motion ends
            self._pending = min(self._pending + active, 1.0)
            tick = self.cfg.tick_s
            while self._pending >= tick:
                self.tel = self.sim.step(RobotCommand(v, np.radians(m.w)), tick)
                force = max(force, self.tel.force)
                self._pending -= tick
        if now >= m.until:
            if m.v or m.w:
                self.event("motion_end", until=m.until)  # a MOVE ran its duration out
            self.halt()
        return force

    def current_reading(self, force_n: float, moving: bool) -> float:
        """What the current sensor reads this tick (mA). The motor's current follows the
        force on the wire; the sensor low-pass filters it (motor inductance, filter), so the
        start of a motion does not read as a jam and a sustained load does. An injected
        over-current replaces the reading while the motors run."""
        cfg = self.cfg
        load = cfg.ma_per_newton * force_n if moving else 0.0
        current = cfg.idle_current_ma + load + self.rng.normal(0.0, cfg.current_noise_ma)
        a = cfg.tick_s / (cfg.current_filter_s + cfg.tick_s)
        self._filtered_ma += a * (current - self._filtered_ma)
        injected = self.faults.current(moving, self.tel.insertion, self.motion.v > 0)
        return float(self._filtered_ma) if injected is None else injected

    def wire_points(self) -> np.ndarray | None:
        """The wire's centerline now, for the camera (takes the lock)."""
        with self.lock:
            return None if self.tel.wire_points is None else self.tel.wire_points.copy()
