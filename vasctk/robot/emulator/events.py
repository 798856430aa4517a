"""What the emulator did, for the tests and for a person reading along: stops, watchdog
trips, injected faults, as log lines and as JSON lines in ``events.jsonl``."""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

log = logging.getLogger("vasctk.robot.emulator")


class EventLog:
    def __init__(self, path: Path | None = None) -> None:
        self.path = path  # set once the emulator serves (next to its endpoint file)

    def __call__(self, name: str, **data: object) -> None:
        log.info("emulator: %s %s", name, data or "")
        if self.path is not None:
            with self.path.open("a") as f:
                f.write(json.dumps({"t": time.monotonic(), "event": name, **data}) + "\n")
