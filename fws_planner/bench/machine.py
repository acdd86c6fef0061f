"""The machine a benchmark ran on: cores, CPU model, load, versions, commit and date.

Examples
--------
>>> m = machine_info()
>>> m["nproc"] >= 1 and {"cpu", "python", "numpy", "scipy", "git", "date"} <= set(m)
True
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
from typing import Any

import numpy as np


def _cpu_model() -> str:
    """The ``model name`` of /proc/cpuinfo, else :func:`platform.processor`."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or ""


def _git_describe() -> str | None:
    """``git describe --always --dirty`` of the checkout holding this package, if any."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        return subprocess.run(["git", "-C", here, "describe", "--always", "--dirty"],
                              capture_output=True, text=True, timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def machine_info() -> dict[str, Any]:
    """nproc, CPU model, load, versions and the date (UTC).

    Returns
    -------
    dict
        ``nproc``, ``cpu``, ``python``, ``git`` (None outside a checkout), ``numpy``,
        ``scipy``, ``date`` and ``loadavg_start`` (1, 5, 15 min; None where unknown).
    """
    try:
        nproc = len(os.sched_getaffinity(0))
    except AttributeError:
        nproc = os.cpu_count()
    import scipy

    return {
        "nproc": nproc, "cpu": _cpu_model(), "python": platform.python_version(),
        "git": _git_describe(), "numpy": np.__version__, "scipy": scipy.__version__,
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "loadavg_start": load_average(),
    }


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages, or None where the platform has none."""
    return list(os.getloadavg()) if hasattr(os, "getloadavg") else None
