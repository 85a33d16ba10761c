"""Keep freed memory in the process for reuse: glibc's allocator set for many same-sized arrays.

Why: a training step allocates and frees the same arrays of a few hundred kB again and again
(SARL's pair activations and their gradients). glibc serves an allocation above its mmap
threshold (128 kB at start, raised as large blocks are freed) from a fresh mapping, and hands
freed heap above its trim threshold back to the kernel, so each step touches new pages, each a
page fault the kernel must zero: about 500 a SARL step (docs/speed.md). Fixing both thresholds
at the top of glibc's own adaptive range keeps those pages for the next step. Results do not
change: only where the arrays live. Elsewhere than glibc (macOS, musl) this does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # mallopt(3)
MMAP_THRESHOLD = 32 << 20  # glibc's largest adaptive mmap threshold on 64-bit systems
TRIM_THRESHOLD = 2 * MMAP_THRESHOLD  # glibc's own rule: twice the mmap threshold

_done = False


def keep_freed_memory() -> bool:
    """Set the thresholds once per process; True where glibc took them."""
    global _done
    if _done:
        return True
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # no glibc
        return False
    _done = bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    return _done
