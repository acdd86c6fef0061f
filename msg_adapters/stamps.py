"""Times and durations: builtin_interfaces Time / Duration <-> float seconds.

A ``header.stamp`` is an absolute time (the node clock's), as Header.stamp means
everywhere in ROS; a plan's poses carry the time the robot is planned to be there, the
plan's start plus the time from the start (:func:`time_after`, in integer nanoseconds, so
nothing of a stamp of the epoch is lost to float rounding). Zero is the one exception, and
only on a JointTrajectory: "start on receipt".

Example
-------
>>> seconds_from_duration(duration_from_seconds(1.25))
1.25
>>> time_from_seconds(2.5).sec, time_from_seconds(2.5).nanosec
(2, 500000000)
>>> t = time_after(Time(sec=1_700_000_000, nanosec=999_000_000), 0.25)
>>> t.sec, t.nanosec, seconds_between(t, Time(sec=1_700_000_000, nanosec=999_000_000))
(1700000001, 249000000, 0.25)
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


def nanoseconds_from_time(msg: Time) -> int:
    """Nanoseconds of a Time (an exact integer)."""
    return int(msg.sec) * 1_000_000_000 + int(msg.nanosec)


def time_from_nanoseconds(ns: int) -> Time:
    """A Time of ``ns`` nanoseconds (>= 0)."""
    ns = int(ns)
    if ns < 0:
        raise InputError(f"time {ns} ns must not be negative")
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def time_after(start: Time | float, t: float) -> Time:
    """The absolute time ``t`` seconds (>= 0) after ``start`` (a Time, or seconds)."""
    base = (nanoseconds_from_time(start) if isinstance(start, Time)
            else nanoseconds_from_time(time_from_seconds(start)))
    sec, nsec = _split(t)
    return time_from_nanoseconds(base + sec * 1_000_000_000 + nsec)


def seconds_between(later: Time, earlier: Time) -> float:
    """``later - earlier`` in seconds (exact to the nanosecond before the float)."""
    return (nanoseconds_from_time(later) - nanoseconds_from_time(earlier)) / 1e9
