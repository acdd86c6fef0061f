"""Wall and CPU timing of repeated calls (medians), and the median of optional values.

Examples
--------
>>> tm, value = timed(lambda: sum(range(10)), repeats=3)
>>> value, tm.seconds >= 0.0, tm.cpu_seconds >= 0.0
(45, True, True)
>>> median_or_none([None, 1.0, 3.0]), median_or_none([None])
(2.0, None)
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Timing:
    """Median wall time and median process CPU time of some repeats.

    Attributes
    ----------
    seconds : float
        Median wall time (s).
    cpu_seconds : float
        Median process CPU time (s).
    """

    seconds: float
    cpu_seconds: float


def timed(fn: Callable[[], Any], repeats: int) -> tuple[Timing, Any]:
    """Medians of ``repeats`` calls of ``fn`` (wall and CPU time), and the last call's value.

    CPU time is far less sensitive than wall time to other processes sharing the cores.

    Parameters
    ----------
    fn : callable
        Called without arguments, at least once.
    repeats : int
        Number of calls (at least 1).

    Returns
    -------
    Timing, object
        The medians (s) and the value of the last call.
    """
    wall, cpu, out = [], [], None
    for _ in range(max(1, repeats)):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return Timing(statistics.median(wall), statistics.median(cpu)), out


def median_or_none(xs: Sequence[float | None]) -> float | None:
    """Median of the values that are not None; None if there are none."""
    vals = [x for x in xs if x is not None]
    return statistics.median(vals) if vals else None
