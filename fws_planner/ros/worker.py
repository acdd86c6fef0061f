"""The planner node's build worker: FW jobs, the FW being served, the builder thread.

A :class:`Job` is one FW to build (stance, load, the right limb's pose, the settings, and
the generation number the node gave it); :func:`build_active` builds it through the FW
cache into an :class:`Active` (the FW, its body-space rasters, one per sheet of the left
limb, for ``~/force_workspace/<sheet>``, and its cells for ``~/markers``). The
:class:`Builder` runs the newest submitted job on a daemon thread, skipping older pending
ones; the node drops a result whose generation is no longer current.

Sheets. For a body position the left limb has two branches (design note, section 7):
elbow down (its knee clockwise of C_L -> body) and elbow up; a plan may use both, so each
has its own raster (:func:`sheet_grids`), and :func:`sheet_of` says which one a
configuration q is on. A raster cell of a sheet is free (0) when a configuration of a
feasible leaf, on that sheet, puts the body in it, so that a plan's body path, point by
point, lies in free cells of the sheet it is on; the other cells take the category of
their centre's configuration (100 obstacle, force, joint-range or geometric, or out of
reach; -1 mixed).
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

from fws_planner.core.bodyspace import (
    FREE,
    GEOMETRIC,
    JOINT_RANGE,
    OBSTACLE,
    UNRESOLVED,
    BodyMap,
    body_map,
)
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import FEASIBLE
from fws_planner.planning.cache import (
    DEFAULT_MAX_DISK_BYTES,
    DEFAULT_MAX_DISK_FILES,
    DEFAULT_MAX_FILE_BYTES,
    FwCache,
)
from fws_planner.planning.stance import Stance
from fws_planner.ros.settings import Settings
from msg_adapters.grid import SHEET_OF_ELBOW, SHEETS, OccupancyData, occupancy_from_body_map

#: Smallest cell of the ~/markers raster (m).
MARKER_CELL = 0.01
#: Body-space categories drawn as ~/markers cells (out of reach is not drawn).
MARKER_CATEGORIES = (FREE, OBSTACLE, UNRESOLVED, JOINT_RANGE, GEOMETRIC)
#: The library's ``elbow`` of each sheet.
ELBOW_OF_SHEET = {sheet: elbow for elbow, sheet in SHEET_OF_ELBOW.items()}
#: Body-space step (a fraction of the raster cell) between the samples of a leaf's edges.
EDGE_STEP = 0.5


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
    it took, its body-space rasters by sheet (:data:`~msg_adapters.grid.SHEETS`) and the
    marker cells of each sheet (cell size in m)."""

    job: Job
    fw: Any
    hit: bool
    seconds: float
    grids: dict[str, OccupancyData]
    sheet_cells: dict[str, dict]
    scene_cell_size: float

    @property
    def sheet(self) -> str:
        """The sheet the settings' ``left_elbow`` names (body-position goals use it)."""
        return SHEET_OF_ELBOW[self.job.settings.left_elbow]

    @property
    def grid(self) -> OccupancyData:
        """The raster of :attr:`sheet`."""
        return self.grids[self.sheet]

    @property
    def scene_cells(self) -> dict:
        """The marker cells of :attr:`sheet`."""
        return self.sheet_cells[self.sheet]

    def grid_at(self, q: Any) -> OccupancyData:
        """The raster of the sheet configuration ``q`` (rad) is on."""
        return self.grids[sheet_of(q)]

    @staticmethod
    def sheets(qs: Any) -> tuple[str, ...]:
        """The sheet of each configuration of ``qs`` (N, 2) (rad; :func:`sheets_of`)."""
        return sheets_of(qs)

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


# ----------------------------------------------------------------- sheets
def sheet_of(q: Any) -> str:
    """The sheet of the left limb configuration ``q`` = (q1, q2) (rad) is on.

    ``"elbow_up"`` where the knee J1 lies counter-clockwise of the direction C_L -> body,
    that is sin(q1 - q2) > 0 (J1 x X2 = a b sin(q2 - q1) < 0), else ``"elbow_down"`` (a
    straight limb, sin = 0, is on both; it is called elbow down). The same in every chart:
    q1, q2 are always the angles of the left limb's links.

    >>> sheet_of((0.0, 1.0)), sheet_of((1.0, 0.0))
    ('elbow_down', 'elbow_up')
    """
    q = np.asarray(q, dtype=float)
    return SHEETS[1] if math.sin(float(q[0]) - float(q[1])) > 0 else SHEETS[0]


def sheets_of(qs: Any) -> tuple[str, ...]:
    """:func:`sheet_of` each configuration of ``qs`` (N, 2) (rad): the sheet of each point
    of a path.

    >>> sheets_of([(0.0, 1.0), (1.0, 0.0)])
    ('elbow_down', 'elbow_up')
    """
    q = np.asarray(qs, dtype=float).reshape(-1, 2)
    up = np.sin(q[:, 0] - q[:, 1]) > 0
    return tuple(SHEETS[int(u)] for u in up)


def _edge_samples(lo: np.ndarray, hi: np.ndarray, dq: float) -> np.ndarray:
    """Points (M, 2) (rad) on the edges of the boxes [lo, hi] (N, 2), at most ``dq`` apart
    along each edge, corners included."""
    out = []
    for k in (0, 1):
        o = 1 - k
        w = hi[:, k] - lo[:, k]
        t = np.linspace(0.0, 1.0, int(np.ceil(float(w.max(initial=0.0)) / dq)) + 1)
        along = lo[:, k, None] + w[:, None] * t[None, :]
        for end in (lo[:, o], hi[:, o]):
            q = np.empty(along.shape + (2,))
            q[..., k], q[..., o] = along, end[:, None]
            out.append(q.reshape(-1, 2))
    return np.concatenate(out)


def _fold_samples(lo: np.ndarray, hi: np.ndarray, dq: float) -> np.ndarray:
    """Points (M, 2) (rad), at most ``dq`` apart, on the lines q2 = q1 + m pi inside the
    boxes [lo, hi]: the straight (or folded) left limb, where its two sheets meet."""
    t = np.linspace(0.0, 1.0, int(np.ceil(float((hi - lo).max(initial=0.0)) / dq)) + 1)
    out = [np.zeros((0, 2))]
    for m in range(-2, 3):
        c = m * math.pi
        s, e = np.maximum(lo[:, 0], lo[:, 1] - c), np.minimum(hi[:, 0], hi[:, 1] - c)
        ok = s <= e
        q1 = s[ok, None] + (e - s)[ok, None] * t[None, :]
        out.append(np.stack([q1, q1 + c], axis=-1).reshape(-1, 2))
    return np.concatenate(out)


def reach_of_feasible(fw: Any, resolution: float, n: int) -> dict[str, np.ndarray]:
    """Per sheet, the (n, n) cells of the body-space raster of :func:`body_map` (cell
    ``resolution`` m, from -(a + b) in the stance frame) that the body reaches, or comes
    within a quarter cell of, at a configuration of a feasible leaf on that sheet.

    A cell meets the body-space image of a feasible leaf's part on a sheet either inside
    it (then its centre is in that image, and :func:`body_map` finds the leaf there) or on
    its boundary, which is the image of the leaf's edges and of the fold lines inside it
    (the limb straight or folded, where the map from q to the body is singular). Those
    are sampled at most ``EDGE_STEP * resolution / (a + b)`` rad apart; the body moves at
    most a |dq1| + b |dq2| between two samples, so every boundary point lies within a
    quarter cell of a sample, and the cells of the square of that half-side about each
    sample are marked. Samples near a fold (|sin(q1 - q2)| below their spacing) are on
    both sheets.
    """
    p = fw.model.params
    reach = p.a + p.b
    dq = EDGE_STEP * resolution / reach
    feas = fw.label == FEASIBLE
    parts = []
    for level in np.unique(fw.level[feas]):  # one sampling per leaf size
        rows = feas & (fw.level == level)
        lo, hi = fw.lo[rows], fw.hi[rows]
        parts += [(_edge_samples(lo, hi, dq), False), (_fold_samples(lo, hi, dq), True)]
    marks = {sheet: np.zeros((n, n), dtype=bool) for sheet in SHEETS}
    if not parts:
        return marks
    q = np.concatenate([qs for qs, _ in parts])
    both = np.concatenate([np.full(len(qs), fold) for qs, fold in parts])
    s = np.sin(q[:, 0] - q[:, 1])
    both |= np.abs(s) <= 2.0 * dq
    on = {SHEETS[0]: (s <= 0) | both, SHEETS[1]: (s > 0) | both}
    X = fw.model.body_position(q)
    r = 0.5 * dq * reach * (1.0 + 1e-6) + 1e-12  # half the body step between samples
    for dx in (-r, r):
        for dy in (-r, r):
            j = np.floor((X[:, 0] + dx + reach) / resolution).astype(np.int64)
            i = np.floor((X[:, 1] + dy + reach) / resolution).astype(np.int64)
            inside = (i >= 0) & (i < n) & (j >= 0) & (j < n)
            for sheet, sel in on.items():
                m = inside & sel
                marks[sheet][i[m], j[m]] = True
    return marks


def sheet_maps(fw: Any, resolution: float, y_offset: float = 0.0) -> dict[str, BodyMap]:
    """The body map of each sheet (:func:`~fws_planner.core.bodyspace.body_map`, cells of
    ``resolution`` m, the stance's left contact at height ``y_offset`` m), each cell the
    body reaches on that sheet at a feasible leaf's configuration made FREE
    (:func:`reach_of_feasible`)."""
    maps = {sheet: body_map(fw, resolution, ELBOW_OF_SHEET[sheet], y_offset=y_offset)
            for sheet in SHEETS}
    n = maps[SHEETS[0]].category.shape[0]
    marks = reach_of_feasible(fw, resolution, n)
    out = {}
    for sheet, bm in maps.items():
        cat = bm.category.copy()
        cat[marks[sheet]] = FREE
        out[sheet] = replace(bm, category=cat)
    return out


def sheet_grids(fw: Any, resolution: float, y_offset: float = 0.0
                ) -> dict[str, OccupancyData]:
    """The occupancy raster of each sheet, by sheet name (:func:`sheet_maps`): what
    ``~/force_workspace/<sheet>`` publishes."""
    return {sheet: occupancy_from_body_map(bm)
            for sheet, bm in sheet_maps(fw, resolution, y_offset).items()}


def _marker_cells(bm: BodyMap) -> tuple[dict, float]:
    """Cell centres per category of :data:`MARKER_CATEGORIES` of a body map, on cells of
    at least MARKER_CELL m."""
    k = max(1, math.ceil(MARKER_CELL / bm.resolution))  # RViz needs no finer cells
    centres = np.stack(np.meshgrid(bm.x[::k], bm.y[::k]), axis=-1)
    cat = bm.category[::k, ::k]
    return {c: centres[cat == c] for c in MARKER_CATEGORIES}, k * bm.resolution


def build_active(job: Job, cache: FwCache) -> Active:
    """The FW of ``job`` (from ``cache``, or built and stored there), its lazy parts
    prewarmed, with the body-space raster of each sheet (``map_resolution``, m) and its
    marker cells."""
    s = job.settings
    t0 = time.perf_counter()
    fw, hit = cache.get_or_build(job.model(), s.depth, s.test)
    prewarm(fw)
    maps = sheet_maps(fw, s.map_resolution, y_offset=job.stance.y_left)
    grids = {sheet: occupancy_from_body_map(bm) for sheet, bm in maps.items()}
    cells = {sheet: _marker_cells(bm) for sheet, bm in maps.items()}
    size = cells[SHEETS[0]][1]
    return Active(job, fw, bool(hit), time.perf_counter() - t0, grids,
                  {sheet: c for sheet, (c, _) in cells.items()}, size)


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
