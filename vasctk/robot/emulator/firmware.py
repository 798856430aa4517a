"""The firmware's side of the vasctk protocol (``robot/protocol.py``): one reply per line,
a repeated sequence number answered from the reply cache without running twice."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ...config.backends import EmulatorConfig
from .. import protocol as P
from .events import EventLog
from .faults import FaultInjector
from .motors import Motors

FIRMWARE = "vasctk-emu-1.0"


class Firmware:
    def __init__(
        self, cfg: EmulatorConfig, motors: Motors, faults: FaultInjector, event: EventLog
    ) -> None:
        self.cfg, self.motors, self.faults, self.event = cfg, motors, faults, event
        self.t0 = time.monotonic()
        self.commands = 0
        self._cache: tuple[int, bytes] | None = None
        self._verbs: dict[str, Callable[[P.Frame], bytes]] = {
            P.HELLO: self._hello,
            P.PING: lambda f: P.encode(f.seq, P.OK),
            P.STOP: self._stop,
            P.RESET: self._reset,
            P.STATUS: self._status,
            P.MOVE: self._motion,
            P.SPEED: self._motion,
        }

    def handle(self, line: bytes) -> bytes:
        """The reply to one received line (empty: none leaves)."""
        try:
            frame = P.decode(line)
        except P.ProtocolError as e:
            head = line.split(b" ", 1)[0]
            seq = int(head) if head.isdigit() else 0
            self.event("bad_frame", error=str(e))
            return P.encode(seq, P.ERR, "E01", "bad checksum or framing")
        self.motors.last_rx = time.monotonic()
        if self._cache is not None and self._cache[0] == frame.seq:
            return self._cache[1]  # a retry: answer again, do not execute twice
        self.commands += 1
        run = self._verbs.get(frame.verb)
        if run is None:
            reply = P.encode(frame.seq, P.ERR, "E02", "unknown_command")
        else:
            with self.motors.lock:
                reply = run(frame)
        if self.faults.loses_reply_to(frame.verb):
            reply = b""  # executed; its reply (and a retry's) never leaves
        self._cache = (frame.seq, reply)
        return reply

    def _hello(self, f: P.Frame) -> bytes:
        return P.encode(f.seq, P.OK, FIRMWARE, f"proto={P.PROTOCOL_VERSION}",
                        f"watchdog_ms={int(self.cfg.watchdog_s * 1000)}")  # fmt: skip

    def _stop(self, f: P.Frame) -> bytes:
        self.motors.stop(time.monotonic())
        self.event("stop", by="host")
        return P.encode(f.seq, P.OK)

    def _reset(self, f: P.Frame) -> bytes:
        self.motors.flags.clear()
        return P.encode(f.seq, P.OK)

    def _status(self, f: P.Frame) -> bytes:
        m = self.motors
        st = P.RobotStatus(
            int((time.monotonic() - self.t0) * 1000),
            m.tel.insertion,
            np.degrees(m.tel.rotation),
            m.current_ma,
            m.moving,
            tuple(sorted(m.flags)),
        )
        return P.encode(f.seq, P.TEL, *st.args())

    def _motion(self, f: P.Frame) -> bytes:
        """MOVE v w ms (bounded: the robot stops by itself) or SPEED v w (until told)."""
        try:
            v, w = f.float_args(2)
            ms = f.float_args(3)[2] if f.verb == P.MOVE else 0.0
        except P.ProtocolError as e:
            return P.encode(f.seq, P.ERR, "E03", str(e).replace(" ", "_"))
        if abs(v) > self.cfg.max_translation_mm_s or abs(w) > self.cfg.max_rotation_deg_s:
            return P.encode(f.seq, P.ERR, "E06", "speed_outside_limits")
        self.faults.motion_command()
        duration = ms / 1000.0 if f.verb == P.MOVE else float("inf")
        self.motors.command(v, w, duration, time.monotonic())
        return P.encode(f.seq, P.OK)
