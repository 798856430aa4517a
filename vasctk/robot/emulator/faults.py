"""Fault injection: what goes wrong on a real robot's line and motors, on demand, so the
driver's handling of it is tested (``emulator.faults.*``)."""

from __future__ import annotations

import numpy as np

from ...config.backends import FaultConfig
from .events import EventLog


class FaultInjector:
    """Decides, reply by reply and command by command, which configured fault strikes. The
    random ones draw from ``rng`` (the emulator's seeded generator)."""

    def __init__(self, cfg: FaultConfig, rng: np.random.Generator, event: EventLog) -> None:
        self.cfg, self.rng, self.event = cfg, rng, event
        self.motion_commands = 0
        self._mute_next = self._muted = False
        self._overcurrent_injected = False

    def motion_command(self) -> None:
        """A MOVE or SPEED was accepted."""
        self.motion_commands += 1
        if self.motion_commands == self.cfg.mute_after_moves:
            self._mute_next = True

    def current(
        self, moving: bool, insertion_mm: float = 0.0, pushing: bool = False
    ) -> float | None:
        """The over-current reading that replaces the sensor's while the motors run, from
        the ``overcurrent_after``-th motion command on, or while the wire is pushed in beyond
        ``overcurrent_beyond_mm``; None: no fault."""
        after, depth = self.cfg.overcurrent_after, self.cfg.overcurrent_beyond_mm
        by_count = bool(after) and self.motion_commands >= after
        by_depth = bool(depth) and pushing and insertion_mm > depth
        if not (moving and (by_count or by_depth)):
            return None
        if not self._overcurrent_injected:
            self._overcurrent_injected = True
            self.event("overcurrent_injected", current_ma=self.cfg.overcurrent_ma)
        return float(self.cfg.overcurrent_ma)

    def loses_reply_to(self, verb: str) -> bool:
        """A command that runs but whose replies (and a retry's) never leave."""
        if verb != self.cfg.drop_replies_to:
            return False
        self.event("fault_drop_reply", verb=verb)
        return True

    def disconnects(self, commands: int) -> bool:
        """The link goes dead after ``disconnect_after`` commands."""
        n = self.cfg.disconnect_after
        if n and commands >= n:
            self.event("fault_disconnect", after_commands=commands)
            return True
        return False

    def outgoing(self, reply: bytes) -> tuple[bytes | None, float]:
        """What of ``reply`` goes out, and how late (s): None when it is lost."""
        cfg = self.cfg
        if self._muted or not reply:
            return None, 0.0
        if self._mute_next:  # this reply still leaves; none after it
            self._muted = True
            self.event("fault_mute", after_moves=self.motion_commands)
        if cfg.drop and self.rng.random() < cfg.drop:
            self.event("fault_drop")
            return None, 0.0
        if cfg.garble and self.rng.random() < cfg.garble:
            b = bytearray(reply)
            for i in self.rng.choice(len(b) - 1, size=min(3, len(b) - 1), replace=False):
                b[i] = int(self.rng.integers(33, 127))
            reply = bytes(b)
            self.event("fault_garble")
        if cfg.delay_p and self.rng.random() < cfg.delay_p:
            self.event("fault_delay", delay_s=cfg.delay_s)
            return reply, cfg.delay_s
        return reply, 0.0
