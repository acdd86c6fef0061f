"""The node's heap helpers (fws_planner.ros.memory): on glibc they take effect and give
back what a burst of threads freed; elsewhere they report that they did nothing."""

from __future__ import annotations

import threading

import numpy as np
import psutil
import pytest

from fws_planner.ros import memory

GLIBC = memory._libc() is not None


def test_the_helpers_say_whether_they_acted():
    assert memory.limit_arenas() is GLIBC
    assert isinstance(memory.release_free_memory(), bool)


@pytest.mark.skipif(not GLIBC, reason="malloc_trim is glibc's")
def test_memory_freed_by_threads_goes_back_to_the_system():
    """Eight threads each allocate and free 40 MB in 400 KB arrays, keeping one array in
    ten: the trim returns most of the freed memory (RSS drops by over half of it)."""
    np.ones(1 << 19)  # a 4 MB array freed: glibc serves smaller ones from arenas from now
    kept: list[np.ndarray] = []
    lock = threading.Lock()

    def work():
        arrays = [np.ones(50_000) for _ in range(100)]
        with lock:
            kept.extend(arrays[::10])

    proc = psutil.Process()
    threads = [threading.Thread(target=work) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    before = proc.memory_info().rss
    memory.release_free_memory()
    after = proc.memory_info().rss
    freed = 8 * 90 * 50_000 * 8  # bytes freed by the threads
    assert before - after > freed / 2, (before, after, freed)
    assert len(kept) == 80
