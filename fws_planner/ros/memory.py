"""The node's heap: few malloc arenas, and freed memory given back to the system.

A burst of requests on a loaded machine runs a dozen executor threads at once, each
allocating numpy temporaries; glibc gives every thread its own arena and keeps what is
freed in it, so the node's resident size stays near its busiest moment instead of what it
holds. Measured (storms of 1000 messages repeated, one core kept busy by another
process, docs/reliability.md): the resident size levels off near 315 MB with glibc's
defaults, and near 210 MB with two arenas and :func:`release_free_memory` after activity.
Their cost is within this shared machine's noise: ``benchmarks/bench_node.py`` run
alternately with and without them gave ~/plan round trips of 38-53 ms and 34-51 ms
(median of 60 calls, four runs each); a fixed mmap threshold, the other remedy, makes
plans about twice as slow. Elsewhere than glibc both calls do nothing.

Example
-------
>>> isinstance(release_free_memory(), bool)
True
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import cache

#: glibc's ``mallopt`` parameter of the arena limit.
M_ARENA_MAX = -8
#: Arenas the node's threads share (glibc's default: 8 per core).
ARENAS = 2


@cache
def _libc() -> ctypes.CDLL | None:
    """glibc, or None where the C library is another one (no ``malloc_trim``)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.malloc_trim, libc.mallopt  # noqa: B018 - glibc's extensions, or AttributeError
    except (OSError, AttributeError):
        return None
    return libc


def limit_arenas(n: int = ARENAS) -> bool:
    """Let at most ``n`` malloc arenas serve the process's threads (call it before the
    threads start); whether the C library took it."""
    libc = _libc()
    return bool(libc is not None and libc.mallopt(M_ARENA_MAX, int(n)) == 1)


def release_free_memory() -> bool:
    """Give the free pages of every arena back to the system (``malloc_trim(0)``: about
    3 ms when there is little to give); whether any was given."""
    libc = _libc()
    return bool(libc is not None and libc.malloc_trim(0) == 1)
