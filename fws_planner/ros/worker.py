"""The planner node's build worker: FW jobs, the FW being served, the builder thread.

A :class:`Job` is one FW to build (stance, load, the right limb's pose, the settings, and
the generation number the node gave it); :func:`build_active` builds it through the FW
cache into an :class:`Active` (the FW, its body-space raster for ``~/force_workspace`` and
its cells for ``~/markers``). The :class:`Builder` runs the newest submitted job on a
daemon thread, skipping older pending ones; the node drops a result whose generation is
no longer current.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from fws_planner.core.bodyspace import FREE, OBSTACLE, UNRESOLVED, body_map
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.planning.cache import (
    DEFAULT_MAX_DISK_BYTES,
    DEFAULT_MAX_DISK_FILES,
    DEFAULT_MAX_FILE_BYTES,
    FwCache,
)
from fws_planner.planning.stance import Stance
from fws_planner.ros.settings import Settings
from msg_adapters.grid import OccupancyData, occupancy_from_body_map

#: Smallest cell of the ~/markers raster (m).
MARKER_CELL = 0.01


@dataclass(frozen=True)
class Job:
    """One FW to build: the stance, the load (None = weight; N, N, N m), the right limb's
    pose and the settings, numbered by the node's generation counter."""

    generation: int
    stance: Stance
    load: tuple[float, float, float] | None
    pose: int
    settings: Settings

    def params(self) -> ClimberParams:
        """The stance's robot parameters under the job's load."""
        p = self.stance.params_for(self.settings.robot)
        return replace(p, load=self.load) if self.load is not None else p

    def model(self) -> PlanarClimber:
        """The model whose FW the job builds."""
        return PlanarClimber(self.params(), pose=self.pose)


@dataclass(frozen=True)
class Active:
    """The FW being served: its job, the FW, whether it came from the cache, the seconds
    it took, its body-space raster and the cells of its markers (cell size in m)."""

    job: Job
    fw: Any
    hit: bool
    seconds: float
    grid: OccupancyData
    scene_cells: dict
    scene_cell_size: float

    @property
    def stance(self) -> Stance:
        """The stance the FW is of."""
        return self.job.stance

    @property
    def model(self) -> PlanarClimber:
        """The FW's model."""
        return self.fw.model

    @property
    def feasible(self) -> int:
        """Number of feasible leaf cells of the FW."""
        return int(self.fw.stats.count.get("feasible", 0))


def make_cache(capacity: int, directory: str, max_files: int = DEFAULT_MAX_DISK_FILES,
               max_bytes: int = DEFAULT_MAX_DISK_BYTES,
               max_file_bytes: int = DEFAULT_MAX_FILE_BYTES,
               memo_bytes: int = 32 << 20) -> FwCache:
    """An :class:`~fws_planner.planning.cache.FwCache` of ``capacity`` FWs in memory
    (thread-safe; no disk part when ``directory`` is empty), its disk part bounded by
    ``max_files`` files and ``max_bytes`` bytes (least recently used removed past them),
    files that would decompress past ``max_file_bytes`` bytes ignored, and at most
    ``memo_bytes`` bytes of climb data kept beside the FWs."""
    d = Path(directory).expanduser() if directory else None
    return FwCache(capacity, d, max_disk_files=max_files, max_disk_bytes=max_bytes,
                   max_file_bytes=max_file_bytes, memo_bytes=memo_bytes)


def cache_of(s: Settings) -> FwCache:
    """The FW cache the settings ``s`` describe (:func:`make_cache`)."""
    return make_cache(s.cache_capacity, s.cache_directory, s.cache_max_files,
                      s.cache_max_bytes, s.cache_max_file_bytes, s.cache_memo_bytes)


def disk_dict(cache: Any) -> dict[str, str]:
    """How full the cache's disk part is, for /diagnostics (``fw_cache.disk_*``; {} when
    it has none)."""
    usage = getattr(cache, "disk_usage", None)
    u = usage() if callable(usage) else None
    if u is None:
        return {}
    return {"fw_cache.disk_files": str(u.files), "fw_cache.disk_bytes": str(u.bytes),
            "fw_cache.disk_max_files": str(u.max_files),
            "fw_cache.disk_max_bytes": str(u.max_bytes),
            "fw_cache.disk_fraction": f"{u.fraction:.3f}",
            "fw_cache.disk_evicted": str(getattr(u, "evicted", ""))}


def stats_dict(stats: Any) -> dict[str, Any]:
    """Cache statistics as a flat dict, whatever shape FwCache gives them."""
    if stats is None:
        return {}
    if isinstance(stats, Mapping):
        return dict(stats)
    if hasattr(stats, "to_dict"):
        return dict(stats.to_dict())
    if hasattr(stats, "__dataclass_fields__"):
        return {k: getattr(stats, k) for k in stats.__dataclass_fields__}
    return {"stats": str(stats)}


def prewarm(fw: Any) -> None:
    """Build the FW's lazy parts now, in the builder thread, before any request can touch
    them: the point locator (ForceWorkspace.locate fills it on first use, unguarded, so
    concurrent first calls could see it half-built) and the search graph."""
    fw.locate(fw.centres[:1])
    try:
        from fws_planner.planning import graph

        graph.search_graph(fw)
        graph.components(fw)
    except Exception:  # planning builds them itself if this fails
        pass


def build_active(job: Job, cache: FwCache) -> Active:
    """The FW of ``job`` (from ``cache``, or built and stored there), its lazy parts
    prewarmed, with its body-space raster (``map_resolution``, m) and marker cells."""
    s = job.settings
    t0 = time.perf_counter()
    fw, hit = cache.get_or_build(job.model(), s.depth, s.test)
    prewarm(fw)
    bm = body_map(fw, s.map_resolution, s.left_elbow, y_offset=job.stance.y_left)
    grid = occupancy_from_body_map(bm)
    k = max(1, math.ceil(MARKER_CELL / bm.resolution))  # RViz needs no finer cells
    centres = np.stack(np.meshgrid(bm.x[::k], bm.y[::k]), axis=-1)
    cat = bm.category[::k, ::k]
    cells = {c: centres[cat == c] for c in (FREE, OBSTACLE, UNRESOLVED)}
    return Active(job, fw, bool(hit), time.perf_counter() - t0, grid, cells, k * bm.resolution)


class Builder:
    """A daemon thread building the newest submitted job (older pending jobs are skipped).

    Parameters
    ----------
    work : callable
        ``work(job)``, run on the thread for each job taken; it reports its own errors.
    """

    def __init__(self, work: Callable[[Job], None]) -> None:
        self._work = work
        self._cv = threading.Condition()
        self._job: Job | None = None
        self._stop = False
        self.busy = False
        self._thread = threading.Thread(target=self._run, name="fw-builder", daemon=True)
        self._thread.start()

    def submit(self, job: Job) -> None:
        """Make ``job`` the next one (replacing any job not yet started)."""
        with self._cv:
            self._job = job
            self._cv.notify()

    def stop(self, timeout: float = 0.5) -> None:
        """Stop after the current job (waiting for it up to ``timeout`` s)."""
        with self._cv:
            self._stop = True
            self._cv.notify()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._cv:
                while self._job is None and not self._stop:
                    self._cv.wait()
                if self._stop:
                    return
                job, self._job = self._job, None
                self.busy = True
            try:
                self._work(job)
            except Exception:  # the work reports its own errors; the thread must live on
                pass
            finally:
                self.busy = False
