"""The vasctk robot line protocol (version 1), shared by the driver and the emulator.

One ASCII line per frame, in both directions::

    <seq> <VERB> [arg ...]*<checksum>\\n

``seq`` is a decimal sequence number (0-9999, wrapping) chosen by the host; a reply carries
the seq of the command it answers. ``checksum`` is the CRC-16/CCITT-FALSE of every byte
before the ``*``, as four upper-case hex digits. (An XOR byte, as in NMEA, let one garbled
reply in a few hundred through in testing.) Full description: ``docs/robot.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

PROTOCOL_VERSION = 1
SEQ_MODULO = 10_000

# host → robot
HELLO = "HELLO"  # → OK <firmware> proto=<version> watchdog_ms=<ms>
PING = "PING"  # keep-alive → OK
MOVE = "MOVE"  # MOVE <mm/s> <deg/s> <ms>: move at these speeds for ms, then stop → OK
SPEED = "SPEED"  # SPEED <mm/s> <deg/s>: move until the next command (watchdog-guarded) → OK
STOP = "STOP"  # stop both motors now → OK
STATUS = "STATUS"  # → TEL <t_ms> <pos_mm> <angle_deg> <current_mA> <moving> <flags>
RESET = "RESET"  # clear a latched fault (over-current, watchdog) → OK
VERBS = (HELLO, PING, MOVE, SPEED, STOP, STATUS, RESET)

# robot → host
OK = "OK"
TEL = "TEL"
ERR = "ERR"  # ERR <code> <text>

# latched fault flags of a TEL reply: over-current, watchdog stop, travel limit
FAULT_FLAGS = ("OC", "WD", "LIM")

# error codes of ERR replies
ERROR_CODES = {
    "E01": "bad checksum",
    "E02": "unknown command",
    "E03": "bad arguments",
    "E04": "over-current: motors stopped",
    "E05": "watchdog: motors stopped",
    "E06": "speed outside the robot's limits",
    "E07": "travel limit reached",
}


class ProtocolError(ValueError):
    """A line that is not a valid frame (the text says why)."""


def checksum(body: str) -> str:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) as four hex digits."""
    crc = 0xFFFF
    for byte in body.encode("ascii"):
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return f"{crc:04X}"


def encode(seq: int, verb: str, *args: object) -> bytes:
    body = " ".join([str(seq % SEQ_MODULO), verb, *(_fmt(a) for a in args)])
    return f"{body}*{checksum(body)}\n".encode("ascii")


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


@dataclass(frozen=True)
class Frame:
    seq: int
    verb: str
    args: tuple[str, ...]

    def float_args(self, n: int) -> tuple[float, ...]:
        if len(self.args) < n:
            raise ProtocolError(f"{self.verb} needs {n} numbers, got {len(self.args)}")
        try:
            return tuple(float(a) for a in self.args[:n])
        except ValueError as e:
            raise ProtocolError(f"{self.verb}: {e}") from e


def decode(line: bytes) -> Frame:
    """Parse one line (with or without its newline); raise ProtocolError naming the fault."""
    try:
        text = line.decode("ascii").strip()
    except UnicodeDecodeError as e:
        raise ProtocolError(f"non-ASCII bytes in frame {line!r}") from e
    if "*" not in text:
        raise ProtocolError(f"frame without checksum: {text!r}")
    body, _, given = text.rpartition("*")
    if checksum(body) != given.upper():
        raise ProtocolError(f"checksum mismatch in {text!r} (computed {checksum(body)})")
    parts = body.split()
    if len(parts) < 2 or not parts[0].isdigit():
        raise ProtocolError(f"frame without sequence number and verb: {text!r}")
    return Frame(int(parts[0]), parts[1], tuple(parts[2:]))


@dataclass(frozen=True)
class RobotStatus:
    """A TEL reply: time (ms since power-up), translation encoder (mm), rotation encoder
    (deg), motor current (mA), whether the motors are moving, and latched fault flags
    (``-`` for none; ``OC`` over-current, ``WD`` watchdog, ``LIM`` travel limit)."""

    time_ms: int
    position_mm: float
    angle_deg: float
    current_ma: float
    moving: bool
    flags: tuple[str, ...]

    @classmethod
    def from_frame(cls, frame: Frame) -> RobotStatus:
        if frame.verb != TEL or len(frame.args) < 6:
            raise ProtocolError(f"expected TEL with 6 fields, got {frame.verb} {frame.args}")
        t, pos, ang, cur = frame.float_args(4)
        flags = () if frame.args[5] == "-" else tuple(frame.args[5].split(","))
        return cls(int(t), pos, ang, cur, frame.args[4] == "1", flags)

    def args(self) -> tuple[object, ...]:
        return (
            int(self.time_ms),
            float(self.position_mm),
            float(self.angle_deg),
            float(self.current_ma),
            int(self.moving),
            ",".join(self.flags) or "-",
        )
