"""How the learner process gets its host memory back after each update (``train.host_memory``).

An update at Table I settings allocates and frees tensors of 20-160 MB dozens of times (the
activations of 512 images of 140 px and their gradients). glibc serves every block above
32 MB with a fresh ``mmap`` and returns it with ``munmap``, so each new tensor starts as
untouched pages that the kernel zero-fills on first write: an element-wise pass over a new
80 MB tensor took 22 ms here against 6.6 ms over one that is reused. ``reuse`` tells glibc
to serve large blocks from its heap and keep up to 1 GiB of freed heap, so a freed
activation's pages serve the next one: the update runs about twice as fast in bf16 (README,
benchmark table). The price is a higher resident size: the heap keeps what the largest
update needed (about 1.5x the peak otherwise; 2.5 GB instead of 1.7 GB at Table I).
``release`` keeps the C library's own behaviour. Only glibc (Linux) has these settings; on
other systems ``reuse`` changes nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging

log = logging.getLogger(__name__)

HOST_MEMORY = ("reuse", "release")
_M_TRIM_THRESHOLD, _M_MMAP_MAX = -1, -4  # mallopt parameters, glibc's malloc.h
_KEEP_FREED = 1 << 30  # bytes of freed heap kept before glibc trims it
_GLIBC_DEFAULTS = (65536, 128 * 1024)  # M_MMAP_MAX, M_TRIM_THRESHOLD
_reusing = False


def set_host_memory(mode: str) -> bool:
    """Apply ``train.host_memory`` to this process; True if the allocator was changed.
    ``release`` after ``reuse`` puts glibc's defaults back (a benchmark compares both)."""
    global _reusing
    if mode not in HOST_MEMORY:
        raise ValueError(
            f"train.host_memory='{mode}' is unknown: use reuse (keep freed tensors' memory "
            "for the next ones, faster updates) or release (the C library's default)"
        )
    if mode == "release" and not _reusing:
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        log.debug("train.host_memory=%s: no glibc mallopt here; allocator unchanged", mode)
        return False
    # with mmap off, large blocks come from the heap, and the trim threshold keeps what
    # they leave behind
    mmap_max, trim = (0, _KEEP_FREED) if mode == "reuse" else _GLIBC_DEFAULTS
    changed = bool(mallopt(_M_MMAP_MAX, mmap_max)) and bool(mallopt(_M_TRIM_THRESHOLD, trim))
    if not changed:
        log.warning("train.host_memory=%s: glibc refused the setting", mode)
    _reusing = changed if mode == "reuse" else not changed
    return changed
