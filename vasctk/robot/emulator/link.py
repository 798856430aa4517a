"""The serial line: a pseudo-terminal whose slave end the host opens as its port, as it
would a real robot's USB serial device."""

from __future__ import annotations

import contextlib
import os
import select
import time
import tty
from collections.abc import Callable, Iterator


class PtyLink:
    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # bytes pass through untouched (no echo, no line editing)
        self.port = os.ttyname(self.slave)
        self._buffer = b""

    def lines(self, running: Callable[[], bool], poll_s: float = 0.1) -> Iterator[bytes]:
        """The host's lines, one at a time (blank ones skipped), while ``running()``."""
        while running():
            ready, _, _ = select.select([self.master], [], [], poll_s)
            if not ready:
                continue
            try:
                self._buffer += os.read(self.master, 4096)
            except OSError:  # no host on the other end yet, or it closed the port
                time.sleep(0.05)
                continue
            while b"\n" in self._buffer:
                line, self._buffer = self._buffer.split(b"\n", 1)
                if line.strip():
                    yield line

    def write(self, data: bytes) -> None:
        # the host may be gone; the watchdog takes care of the motors then
        with contextlib.suppress(OSError):
            os.write(self.master, data)

    def close(self) -> None:
        for fd in (self.master, self.slave):
            with contextlib.suppress(OSError):
                os.close(fd)
