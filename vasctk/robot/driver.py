"""Host side of the robot protocol over a serial port (pyserial).

Every command waits for its reply, matched by sequence number and checked by checksum. A
garbled, dropped or late reply is retried with the same sequence number (the robot answers
a repeated number from its cache and does not execute twice). A keep-alive thread sends
``PING`` while the host is idle, so the robot's watchdog stops the motors only when the host
is really gone. Speeds are clamped to the configured limits here, the one place commands are
written, so nothing outside them is ever sent.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import serial

from . import protocol as P

if TYPE_CHECKING:
    from ..config.backends import SerialBackendConfig

log = logging.getLogger(__name__)


class RobotLinkError(RuntimeError):
    """The serial link is lost or keeps failing; the message names the fault."""


class RobotFault(RuntimeError):
    """The robot refused a command or latched a fault (ERR reply)."""

    def __init__(self, code: str, text: str) -> None:
        super().__init__(f"robot fault {code}: {text}")
        self.code = code


@dataclass
class Limits:
    """Speeds the host will never exceed (the robot has its own limits too)."""

    translation_mm_s: float = 10.0
    rotation_deg_s: float = 120.0


class SerialRobot:
    def __init__(
        self,
        port: str,
        baud: int = 115200,
        timeout_s: float = 0.25,
        retries: int = 3,
        keepalive_s: float = 0.2,
        limits: Limits | None = None,
    ) -> None:
        self.port, self.timeout_s, self.retries = port, timeout_s, retries
        self.keepalive_s, self.limits = keepalive_s, limits or Limits()
        try:
            self._ser = serial.serial_for_url(port, baudrate=baud, timeout=timeout_s,
                                              write_timeout=timeout_s)  # fmt: skip
        except (serial.SerialException, OSError, ValueError) as e:
            raise RobotLinkError(
                f"cannot open serial port '{port}': {e}. Check backend.port (the emulator "
                "prints its port when it starts)"
            ) from e
        self._serial_error = (serial.SerialException, OSError)
        self._lock = threading.RLock()
        self._seq = 0
        self._last_tx = time.monotonic()
        self._closed = False
        self._lost: Exception | None = None
        # the longest MOVE sent: the robot's watchdog period once HELLO has told it
        self.max_move_s = 0.5
        self._keepalive = threading.Thread(target=self._keep_alive, daemon=True)
        self._keepalive.start()
        atexit.register(self.close)

    @classmethod
    def from_config(cls, cfg: SerialBackendConfig) -> SerialRobot:
        """The robot a ``backend=serial`` config names (port, link settings, limits)."""
        return cls(cfg.port, cfg.baud, cfg.timeout_s, cfg.retries, cfg.keepalive_s,
                   Limits(cfg.max_translation_mm_s, cfg.max_rotation_deg_s))  # fmt: skip

    # ------------------------------------------------------------------ transactions
    def transact(self, verb: str, *args: object, expect: tuple[str, int] = (P.OK, 0)) -> P.Frame:
        """Send one command and return its reply; retry garbled, dropped or late replies.
        ``expect``: the reply's verb and least number of fields (else it counts as garbled)."""
        with self._lock:
            if self._closed:
                raise RobotLinkError(f"serial link to {self.port} is closed")
            if self._lost is not None:
                raise RobotLinkError(f"serial link to {self.port} was lost: {self._lost}")
            self._seq = (self._seq + 1) % P.SEQ_MODULO
            seq, frame_bytes = self._seq, P.encode(self._seq, verb, *args)
            fault = ""
            for attempt in range(self.retries + 1):
                if attempt:
                    log.warning("%s to %s: %s; retry %d of %d", verb, self.port, fault,
                                attempt, self.retries)  # fmt: skip
                try:
                    self._ser.write(frame_bytes)
                    self._ser.flush()
                    self._last_tx = time.monotonic()
                    reply, fault = self._read_reply(seq)
                except self._serial_error as e:
                    self._lost = e
                    raise RobotLinkError(
                        f"serial link lost on {self.port} during {verb} (disconnected: {e})"
                    ) from e
                if reply is not None:
                    if reply.verb == P.ERR:
                        code = reply.args[0] if reply.args else "E??"
                        if code == "E01":  # our command arrived garbled: send it again
                            fault = "garbled command: the robot saw a bad checksum"
                            continue
                        text = " ".join(reply.args[1:]) or P.ERROR_CODES.get(code, "")
                        sent = " ".join([verb, *map(str, args)])
                        raise RobotFault(code, f"{text} (the reply to '{sent}' on {self.port})")
                    if reply.verb != expect[0] or len(reply.args) < expect[1]:
                        fault = f"garbled reply: expected {expect[0]} with {expect[1]} fields"
                        continue
                    return reply
            raise RobotLinkError(
                f"no valid reply to {verb} from {self.port} after {self.retries + 1} tries; "
                f"last fault: {fault}"
            )

    def _read_reply(self, seq: int) -> tuple[P.Frame | None, str]:
        deadline = time.monotonic() + self.timeout_s
        while True:
            line = self._ser.readline()
            if not line:
                return None, f"timeout: no reply within {self.timeout_s:.2f} s (dropped or delayed)"
            try:
                frame = P.decode(line)
            except P.ProtocolError as e:
                return None, f"garbled reply: {e}"
            if frame.seq == seq:
                return frame, ""
            # a late reply to an earlier try or command: skip it and keep listening
            if time.monotonic() > deadline:
                return None, f"timeout: only stale replies (seq {frame.seq}, wanted {seq})"

    def _keep_alive(self) -> None:
        while not self._closed and self._lost is None:
            time.sleep(self.keepalive_s / 2)
            if self._closed or time.monotonic() - self._last_tx < self.keepalive_s:
                continue
            try:
                self.transact(P.PING)
            except (RobotLinkError, RobotFault) as e:
                if not self._closed:
                    log.error("keep-alive to %s failed: %s", self.port, e)
                return

    # ------------------------------------------------------------------ commands
    def hello(self) -> dict[str, str]:
        reply = self.transact(P.HELLO, expect=(P.OK, 2))
        info = {"firmware": reply.args[0] if reply.args else "?"}
        for arg in reply.args[1:]:
            if "=" in arg:
                key, value = arg.split("=", 1)
                info[key] = value
        if info.get("proto") != str(P.PROTOCOL_VERSION):
            raise RobotLinkError(
                f"robot on {self.port} speaks protocol {info.get('proto')}, this driver "
                f"{P.PROTOCOL_VERSION}: update the firmware or vasctk"
            )
        try:
            self.max_move_s = max(int(info.get("watchdog_ms", "")) / 1000.0, 0.05)
        except ValueError:
            log.warning("robot on %s did not say its watchdog period; moves are cut at %.1f s",
                        self.port, self.max_move_s)  # fmt: skip
        return info

    def clamp(self, mm_s: float, deg_s: float) -> tuple[float, float]:
        lt, lr = self.limits.translation_mm_s, self.limits.rotation_deg_s
        v, w = min(max(mm_s, -lt), lt), min(max(deg_s, -lr), lr)
        if (v, w) != (mm_s, deg_s):
            log.debug("speed (%.2f mm/s, %.1f deg/s) clamped to the limits", mm_s, deg_s)
        return v, w

    def move(self, mm_s: float, deg_s: float, duration_s: float) -> float:
        """Move at these speeds for ``duration_s`` but at most the robot's watchdog period,
        after which the robot stops by itself; returns the seconds sent. A longer move is
        sent again before it ends (``SerialBackend``): if the link fails, the wire stops
        within one watchdog period of the last command even while the robot still hears the
        host's keep-alives (a broken robot-to-host line)."""
        v, w = self.clamp(mm_s, deg_s)
        granted = min(duration_s, self.max_move_s)
        self.transact(P.MOVE, float(v), float(w), int(round(granted * 1000)))
        return granted

    def speed(self, mm_s: float, deg_s: float) -> None:
        """Move until the next command (the watchdog stops it if the host goes silent)."""
        v, w = self.clamp(mm_s, deg_s)
        self.transact(P.SPEED, float(v), float(w))

    def stop(self) -> None:
        self.transact(P.STOP)

    def stop_outcome(self, error: Exception) -> str:
        """What became of a STOP whose reply did not come: the robot's own status says
        whether it executed (only the reply was lost) or the motors may still run."""
        try:
            moving = self.status().moving
        except (RobotLinkError, RobotFault):
            return f"STOP to {self.port} got no reply ({error}) and the robot does not answer"
        if moving:
            return f"STOP to {self.port} did not take effect ({error}): the motors still run"
        return f"STOP's reply from {self.port} was lost ({error}), but the robot is stopped"

    def status(self) -> P.RobotStatus:
        return P.RobotStatus.from_frame(self.transact(P.STATUS, expect=(P.TEL, 6)))

    def clear_faults(self) -> None:
        self.transact(P.RESET)

    def close(self) -> None:
        """Stop the motors (best effort, one try) and release the port."""
        if self._closed:
            return
        if self._lost is None:
            try:
                with self._lock:
                    self.retries, saved = 0, self.retries
                    self.transact(P.STOP)
                    self.retries = saved
            except (RobotLinkError, RobotFault) as e:
                log.warning("%s", self.stop_outcome(e))
        self._closed = True
        with contextlib.suppress(*self._serial_error):
            self._ser.close()
