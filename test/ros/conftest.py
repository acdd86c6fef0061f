"""Fixtures of the ROS tests: processes started by a test are stopped at its end."""

from __future__ import annotations

import pytest

from fws_planner.ros.processes import leftover_processes


@pytest.fixture
def launched():
    """``launch(start, *args, **kwargs)``: the :class:`~fws_planner.ros.harness.Pair` that
    ``start`` (``start_pair`` or ``start_alone``) returns. Every pair is stopped at the end
    of the test, even on failure, and none may leave a process behind."""
    pairs = []

    def launch(start, *args, **kwargs):
        pairs.append(start(*args, **kwargs))
        return pairs[-1]
    yield launch
    for p in pairs:
        p.stop()
    for p in pairs:
        assert not leftover_processes(p.pids)
