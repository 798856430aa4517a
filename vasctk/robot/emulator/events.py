"""What the emulator did, for the tests and for a person reading along: stops, watchdog
trips, injected faults, as log lines and as JSON lines in ``events.jsonl``. Every event
goes to ``events.jsonl``; the log shows the ones a person wants to see (a trip, a fault,
a bad frame) at INFO, and the routine ones of every move (a move running its course, the
host's STOP) at DEBUG."""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

log = logging.getLogger("vasctk.robot.emulator")


ROUTINE = frozenset({"motion_end", "stop"})  # several an episode: 177 log lines at INFO


class EventLog:
    def __init__(self, path: Path | None = None) -> None:
        self.path = path  # set once the emulator serves (next to its endpoint file)

    def __call__(self, name: str, **data: object) -> None:
        level = logging.DEBUG if name in ROUTINE else logging.INFO
        log.log(level, "emulator: %s %s", name, data or "")
        if self.path is not None:
            with self.path.open("a") as f:
                f.write(json.dumps({"t": time.monotonic(), "event": name, **data}) + "\n")
