"""PyBullet's C code prints its build banner on import (to stderr) and ``argv[0]=`` on every
connect (to stdout), straight to the process's file descriptors; a command's output should
be its own."""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator

_libc: ctypes.CDLL | None
try:
    _libc = ctypes.CDLL(None)
except OSError:  # no C library to flush (not Linux/macOS): say nothing, change nothing
    _libc = None


@contextlib.contextmanager
def c_output_silenced() -> Iterator[None]:
    """Send what C code writes to file descriptors 1 and 2 to /dev/null while the block runs
    (Python exceptions still propagate, and are printed after it)."""
    if _libc is None:
        yield
        return
    sys.stdout.flush()
    sys.stderr.flush()
    _libc.fflush(None)
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        _libc.fflush(None)  # C's buffers may still hold the text: flush it into null
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(null)
