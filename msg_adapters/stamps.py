"""Times and durations: builtin_interfaces Time / Duration <-> float seconds.

Example
-------
>>> seconds_from_duration(duration_from_seconds(1.25))
1.25
>>> time_from_seconds(2.5).sec, time_from_seconds(2.5).nanosec
(2, 500000000)
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Duration, Time

from fws_planner.exceptions import InputError


def _split(t: float) -> tuple[int, int]:
    if not math.isfinite(t) or t < 0:
        raise InputError(f"time {t!r} s must be finite and not negative")
    sec = math.floor(t)
    nsec = round((t - sec) * 1e9)
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return sec, nsec


def time_from_seconds(t: float) -> Time:
    """A Time of ``t`` seconds (>= 0)."""
    sec, nsec = _split(t)
    return Time(sec=sec, nanosec=nsec)


def seconds_from_time(msg: Time) -> float:
    """Seconds of a Time."""
    return msg.sec + msg.nanosec * 1e-9


def duration_from_seconds(t: float) -> Duration:
    """A Duration of ``t`` seconds (>= 0)."""
    sec, nsec = _split(t)
    return Duration(sec=sec, nanosec=nsec)


def seconds_from_duration(msg: Duration) -> float:
    """Seconds of a Duration."""
    return msg.sec + msg.nanosec * 1e-9
