"""Design sweeps: a grid of design points, one FW and its measures per point.

A sweep takes a base :class:`~fws_planner.core.params.ClimberParams` and one or more varied
keys (``--vary KEY=V1,V2,...`` or ``--vary KEY=LO:HI:N``; several make a grid, the
first key varying slowest). Each point resolves its values with
:func:`fws_planner.design.measures.apply_values`, builds the FW and measures it in body space
(:func:`fws_planner.design.measures.measure`).

Executors
---------
* ``local``: the points one after another in this process.
* ``dask``: the points as tasks on a ``dask.distributed`` cluster, at a given scheduler
  address or on a :class:`distributed.LocalCluster` this module starts (worker
  processes, one thread each, every socket on 127.0.0.1) and closes. Results stream
  back with ``as_completed``. A task is a plain dict and a point is a plain dict, so any
  worker with the same fws_planner installed can run it; the numbers are bit-identical
  to the local executor's (the same deterministic numpy code).

Output
------
The document (see :meth:`SweepSpec.header`) is rewritten atomically (temporary file in
the same directory, then ``os.replace``) after every finished point, so an interrupted
sweep leaves a valid file with every finished point, and ``resume=True`` skips the
points already in it (matched on their values; the file must be for the same
parameters, pose, depth and measure settings). Every point read back is checked before
anything is written (:func:`check_point`: the sweep's keys, finite values on its grid,
the fields of a computed point; no point twice): a tampered file is refused with one
line naming the point and the key, and left as it is.

Example
-------
>>> [v.values for v in parse_vary(["i_nd=0.4,0.5", "a_nd=0.4:0.6:3"])]
[(0.4, 0.5), (0.4, 0.5, 0.6)]
>>> len(grid(parse_vary(["i_nd=0.4,0.5", "a_nd=0.4:0.6:3"])))
6
"""

from __future__ import annotations

import itertools
import json
import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.files import write_json
from fws_planner.core.params import ClimberParams
from fws_planner.core.progress import progress_bar
from fws_planner.core.tree import MAX_DEPTH, build_force_workspace
from fws_planner.design import measures as design
from fws_planner.exceptions import InputError, ParameterError

#: Executors of :func:`run_sweep`.
EXECUTORS = ("local", "dask")
#: Largest grid accepted (points).
MAX_POINTS = 1_000_000
#: Header keys that must agree for ``--resume`` to reuse a file's points.
RESUME_KEYS = ("params", "pose", "depth", "test", "elbow", "resolution", "connectivity",
               "min_component_area", "varied")


@dataclass(frozen=True)
class Vary:
    """One varied key and its values (in the key's units: see :mod:`.measures`)."""

    key: str
    values: tuple[float, ...]


def _number(text: str, item: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise InputError(f"--vary {item}: {text!r} is not a number") from None
    if not math.isfinite(x):
        raise InputError(f"--vary {item}: {text!r} is not a finite number")
    return x


def parse_vary(items: Sequence[str]) -> tuple[Vary, ...]:
    """Parse ``KEY=V1,V2,...`` and ``KEY=LO:HI:N`` (N values from LO to HI inclusive).

    >>> parse_vary(["mu=0.5:0.8:4"])[0].values
    (0.5, 0.6, 0.7, 0.8)
    """
    out: list[Vary] = []
    if not items:
        raise InputError("give at least one --vary KEY=V1,V2,... or KEY=LO:HI:N")
    for item in items:
        if "=" not in item:
            raise InputError(f"--vary {item!r}: expected KEY=V1,V2,... or KEY=LO:HI:N")
        key, spec = (s.strip() for s in item.split("=", 1))
        if key not in design.DESIGN_KEYS:
            raise InputError(f"--vary {item!r}: unknown key {key!r}; known: "
                             f"{', '.join(design.DESIGN_KEYS)}")
        if any(v.key == key for v in out):
            raise InputError(f"--vary {item!r}: key {key!r} is varied twice")
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) != 3:
                raise InputError(f"--vary {item!r}: a range is LO:HI:N")
            lo, hi = _number(parts[0], item), _number(parts[1], item)
            try:
                n = int(parts[2])
            except ValueError:
                raise InputError(f"--vary {item!r}: N={parts[2]!r} is not an integer") from None
            if n < 1:
                raise InputError(f"--vary {item!r}: N must be at least 1")
            if n == 1 and lo != hi:
                raise InputError(f"--vary {item!r}: N=1 needs LO == HI")
            # 12 significant digits: 0.3:0.75:10 gives 0.35, not 0.35000000000000003
            values = tuple(float(f"{v:.12g}") for v in np.linspace(lo, hi, n))
        else:
            parts = [p.strip() for p in spec.split(",")]
            if not spec.strip() or any(not p for p in parts):
                raise InputError(f"--vary {item!r}: empty value in the list")
            values = tuple(_number(p, item) for p in parts)
        if len(set(values)) != len(values):
            raise InputError(f"--vary {item!r}: repeated value")
        out.append(Vary(key, values))
    return tuple(out)


def grid(varies: Sequence[Vary]) -> list[dict[str, float]]:
    """All combinations of the varied values, the first key varying slowest."""
    n = 1
    for v in varies:
        n *= len(v.values)
    if n > MAX_POINTS:
        raise InputError(f"the grid has {n} points; at most {MAX_POINTS} are accepted")
    keys = [v.key for v in varies]
    return [dict(zip(keys, combo)) for combo in itertools.product(*(v.values for v in varies))]


def point_key(values: Mapping[str, Any]) -> tuple[tuple[str, float], ...]:
    """The identity of a point: its (key, value) pairs, sorted by key, values as floats."""
    return tuple(sorted((str(k), float(v)) for k, v in values.items()))


# --------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class SweepSpec:
    """One sweep: base parameters, varied keys, FW and measure settings.

    Attributes
    ----------
    params: the base robot (with ``--set`` applied) (N, m, N m).
    varies: the varied keys and values.
    pose: limb 2 pose P (1 elbow-down, 2 elbow-up).
    depth: finest tree level.
    elbow: left-limb branch of the body-space measures.
    resolution: body-space raster cell (m); None = L / 150 of each point.
    connectivity: 1 (edges) or 2 (edges and corners) for feasible components.
    min_component_area: smallest counted component (m^2); None = (L / 50)^2 of each point.
    test: force cell test, ``default`` or ``paper``.
    source: how the base parameters were named (``table1`` or a file path).
    """

    params: ClimberParams
    varies: tuple[Vary, ...]
    pose: int = 1
    depth: int = 7
    elbow: str = "down"
    resolution: float | None = None
    connectivity: int = 1
    min_component_area: float | None = None
    test: str = "default"
    source: str = ""
    _points: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.pose not in (1, 2):
            raise ParameterError("pose", self.pose, "must be 1 (elbow-down) or 2 (elbow-up)")
        if not isinstance(self.depth, int) or not 0 <= self.depth <= MAX_DEPTH:
            raise ParameterError("depth", self.depth, f"must be an integer in 0..{MAX_DEPTH}")
        if self.elbow not in ("down", "up"):
            raise ParameterError("elbow", self.elbow, "must be down or up")
        if self.resolution is not None and not self.resolution > 0:
            raise ParameterError("resolution", self.resolution, "must be positive")
        if self.connectivity not in (1, 2):
            raise ParameterError("connectivity", self.connectivity, "must be 1 or 2")
        if self.min_component_area is not None and not self.min_component_area >= 0:
            raise ParameterError("min_component_area", self.min_component_area,
                                 "cannot be negative")
        object.__setattr__(self, "_points", tuple(grid(self.varies)))
        for values in self._points:  # refuse a bad point before any work is done
            design.apply_values(self.params, values)

    @property
    def keys(self) -> list[str]:
        return [v.key for v in self.varies]

    def points(self) -> list[dict[str, float]]:
        """The grid, first key slowest."""
        return [dict(p) for p in self._points]

    def settings(self) -> dict[str, Any]:
        """What every point of this sweep is built and measured with."""
        return {
            "params": self.params.to_dict(),
            "pose": self.pose,
            "depth": self.depth,
            "test": self.test,
            "elbow": self.elbow,
            "resolution": self.resolution,
            "connectivity": self.connectivity,
            "min_component_area": self.min_component_area,
        }

    def header(self) -> dict[str, Any]:
        """The document without its points."""
        return {
            "params_source": self.source,
            **self.settings(),
            "world": self.params.world_dict(),
            "varied": self.keys,
            "vary": {v.key: list(v.values) for v in self.varies},
        }

    def task(self, values: Mapping[str, float]) -> dict[str, Any]:
        """The plain-dict payload of one point for :func:`evaluate_point`."""
        return {**self.settings(), "values": dict(values)}


def evaluate_point(task: Mapping[str, Any]) -> dict[str, Any]:
    """Build and measure the FW of one point (runs on a worker); a JSON-ready dict.

    >>> spec = SweepSpec(ClimberParams.from_name("table1"), parse_vary(["i_nd=0.5"]), depth=4)
    >>> pt = evaluate_point(spec.task({"i_nd": 0.5}))
    >>> sorted(pt)[:4]
    ['components', 'elbow', 'feasible_area', 'feasible_area_bounds']
    >>> lo, hi = pt["feasible_area_bounds"]
    >>> lo == pt["feasible_area"] and hi == lo + pt["unresolved_lens_area"]
    True
    """
    t0 = time.perf_counter()
    base = ClimberParams.from_mapping(task["params"])
    params = design.apply_values(base, task["values"])
    model = PlanarClimber(params, pose=int(task["pose"]))
    fw = build_force_workspace(model, depth=int(task["depth"]), test=task.get("test", "default"))
    m = design.measure(fw, resolution=task.get("resolution"), elbow=task.get("elbow", "down"),
                       connectivity=int(task.get("connectivity", 1)),
                       min_component_area=task.get("min_component_area"))
    return {"values": dict(task["values"]), **m.to_dict(), "leaves": fw.n_leaves,
            "seconds": time.perf_counter() - t0}


# --------------------------------------------------------------------------- the file
#: The fields of a computed point (:func:`evaluate_point`) and what each must hold: ``area``
#: a finite number >= 0 (m^2, m), ``real`` a finite number, ``positive`` a finite number
#: > 0, ``count`` an integer >= 0, ``bounds`` [lower, upper] finite with lower <= upper,
#: ``areas`` an object of finite numbers >= 0 by name, ``elbow`` the sweep's elbow.
POINT_FIELDS = {
    "values": "values", "feasible_area": "area", "feasible_fraction": "area",
    "obstacles": "areas", "components": "count", "vertical_reach": "area",
    "reachable_area": "area", "unresolved_area": "area", "small_components": "count",
    "resolution": "positive", "elbow": "elbow", "unresolved_lens_area": "area",
    "feasible_area_bounds": "bounds", "feasible_fraction_bounds": "bounds",
    "leaves": "count", "seconds": "real",
}


def _real(x: Any) -> bool:
    """Whether ``x`` is a finite JSON number (not a boolean)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _shown(x: Any, n: int = 60) -> str:
    r = repr(x)
    return r if len(r) <= n else r[: n - 3] + "..."


def _field_problem(kind: str, x: Any, elbow: Any) -> str | None:
    """What is wrong with the value ``x`` of a point field of ``kind``, or None."""
    if kind == "count":
        ok = isinstance(x, int) and not isinstance(x, bool) and x >= 0
        return None if ok else "not an integer >= 0"
    if kind == "bounds":
        ok = (isinstance(x, list) and len(x) == 2 and all(_real(v) for v in x)
              and x[0] <= x[1])
        return None if ok else "not [lower, upper], two finite numbers, lower first"
    if kind == "areas":
        return None if isinstance(x, dict) else "not an object of areas by name"
    if kind == "elbow":
        return None if x == elbow else f"not this sweep's elbow {elbow!r}"
    if not _real(x):
        return "not a finite number"
    if kind == "area" and x < 0:
        return "negative"
    if kind == "positive" and not x > 0:
        return "not positive"
    return None


def grid_values(header: Mapping[str, Any]) -> dict[str, frozenset[float]]:
    """The values of each varied key of the sweep of ``header`` (its ``vary``)."""
    return {k: frozenset(float(v) for v in header["vary"][k]) for k in header["varied"]}


def check_point(pt: Any, i: int, header: Mapping[str, Any],
                values_of: Mapping[str, frozenset[float]] | None = None,
                ) -> tuple[tuple[str, float], ...]:
    """Check point ``i`` read back from a sweep file against the sweep of ``header``; its
    :func:`point_key`. InputError (one line naming the point and the key) if it is not a
    point this sweep computes: its values must be the sweep's varied keys, finite, each
    one of the sweep's values of its key (``values_of``: :func:`grid_values` of
    ``header`` if None); its other fields those of :data:`POINT_FIELDS`.

    >>> spec = SweepSpec(ClimberParams.from_name("table1"), parse_vary(["i_nd=0.5,0.6"]))
    >>> check_point({"values": {"i_nd": "0.5"}}, 3, spec.header())
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.InputError: points[3].values.i_nd is '0.5': not a finite number
    """
    where = f"points[{i}]"
    if not isinstance(pt, dict):
        raise InputError(f"{where} is {_shown(pt)}: not an object")
    values_of = grid_values(header) if values_of is None else values_of
    _check_values(pt.get("values"), where, list(header["varied"]), values_of)
    values = pt["values"]
    at = "the point " + ", ".join(f"{k}={float(values[k]):g}" for k in header["varied"])
    for k in pt:
        if k not in POINT_FIELDS:
            raise InputError(f"{where}.{k}: not a field of a computed point ({at})")
    for k, kind in POINT_FIELDS.items():
        if k not in pt:
            raise InputError(f"{where} ({at}) has no {k}, which every computed point has")
        problem = None if kind == "values" else _field_problem(kind, pt[k], header["elbow"])
        if problem is not None:
            raise InputError(f"{where}.{k} is {_shown(pt[k])}: {problem} ({at})")
        for name, area in pt[k].items() if kind == "areas" else ():
            problem = _field_problem("area", area, None)
            if problem is not None:
                raise InputError(f"{where}.{k}.{name} is {_shown(area)}: {problem} ({at})")
    return point_key(values)


def _check_values(values: Any, where: str, keys: list[str],
                  values_of: Mapping[str, frozenset[float]]) -> None:
    """InputError unless ``values`` are the varied ``keys``, each finite and one of its
    key's values in ``values_of``."""
    if not isinstance(values, dict):
        raise InputError(f"{where}.values is {_shown(values)}: not an object of "
                         f"{', '.join(keys)}")
    for k in values:
        if k not in keys:
            raise InputError(f"{where}.values.{k}: not a varied key of this sweep "
                             f"({', '.join(keys)})")
    for k in keys:
        if k not in values:
            raise InputError(f"{where}.values has no {k} (this sweep varies {', '.join(keys)})")
        v = values[k]
        if not _real(v):
            raise InputError(f"{where}.values.{k} is {_shown(v)}: not a finite number")
        if float(v) not in values_of[k]:
            listed = sorted(values_of[k])
            shown = ", ".join(f"{g:g}" for g in listed[:8])
            more = ", ..." if len(listed) > 8 else ""
            raise InputError(f"{where}.values.{k} = {v!r} is not on this sweep's grid "
                             f"({k} = {shown}{more})")


def load_for_resume(path: Path, header: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Points of an earlier run of the same sweep in ``path`` ([] if there is no file).

    Every point is checked (:func:`check_point`; no point twice) before any is returned,
    so a tampered file is refused (InputError, one line naming the point and the key)
    before anything is written.
    """
    path = Path(path)
    if not path.exists():
        return []
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"--resume: cannot read {path}: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("points"), list):
        raise InputError(f"--resume: {path} is not a sweep file (no 'points' list)")
    for key in RESUME_KEYS:
        if doc.get(key) != header.get(key):
            raise InputError(f"--resume: {path} was written with a different {key} "
                             f"({doc.get(key)!r}, now {header.get(key)!r}); use another --out")
    seen: dict[tuple, int] = {}
    values_of = grid_values(header)
    for i, pt in enumerate(doc["points"]):
        try:
            key = check_point(pt, i, header, values_of)
        except InputError as exc:
            raise InputError(f"--resume: {path}: {exc}; the file is left as it is (fix or "
                             "remove that point, or use another --out)") from None
        if key in seen:
            raise InputError(f"--resume: {path}: points[{i}] has the values of "
                             f"points[{seen[key]}]; the file is left as it is")
        seen[key] = i
    return list(doc["points"])


@dataclass
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    document: the final JSON document (as written to the output file).
    computed: points computed in this run.
    reused: points taken from the file (``resume``).
    seconds: wall time of this run (s).
    """

    document: dict[str, Any]
    computed: int
    reused: int
    seconds: float


# --------------------------------------------------------------------------- executors
def iter_local(tasks: Sequence[Mapping[str, Any]]) -> Iterator[dict[str, Any]]:
    """Run the tasks one after another in this process."""
    for task in tasks:
        yield evaluate_point(task)


def iter_dask(tasks: Sequence[Mapping[str, Any]], scheduler: str | None = None,
              workers: int = 2, log: Callable[[str], None] | None = None,
              connect_timeout: str = "20s") -> Iterator[dict[str, Any]]:
    """Run the tasks on a dask.distributed cluster, yielding points as they complete.

    ``scheduler``: address of a running scheduler (e.g. ``tcp://127.0.0.1:8786``); if None
    a LocalCluster of ``workers`` processes (one thread each, on 127.0.0.1, dashboard on a
    free loopback port) is started here and closed when the iterator finishes or is
    closed (Ctrl-C).
    """
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        if workers < 1:
            raise ParameterError("workers", workers, "must be at least 1")
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address="127.0.0.1:0",
                               silence_logs=40)
        address = cluster.scheduler_address
    else:
        address = scheduler
    try:
        try:
            client = Client(address, timeout=connect_timeout)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"cannot reach the dask scheduler at {address}: {exc}") from None
        try:
            if log is not None:
                n = len(client.scheduler_info(n_workers=-1).get("workers", {}))
                log(f"dask: scheduler {address}, {n} workers")
            futures = [client.submit(evaluate_point, t, pure=False) for t in tasks]
            try:
                for fut in as_completed(futures):
                    yield fut.result()
            finally:
                client.cancel(futures)
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()


def run_sweep(
    spec: SweepSpec,
    out: Path,
    executor: str = "local",
    scheduler: str | None = None,
    workers: int = 2,
    resume: bool = False,
    progress: bool = True,
    log: Callable[[str], None] | None = None,
    flush_seconds: float = 0.5,
    previous: Sequence[Mapping[str, Any]] | None = None,
) -> SweepResult:
    """Run ``spec``, rewriting ``out`` as points finish; see the module docstring.

    With ``resume``, the points of ``out`` are read and checked first
    (:func:`load_for_resume`: a tampered file is refused, and left as it is, before
    anything is written), or ``previous`` is taken as them: points the caller has already
    read with :func:`load_for_resume` from ``out``.

    The file is rewritten after a finished point unless the last rewrite is younger than
    ``flush_seconds`` (a bound on the cost of rewriting a file of thousands of points
    for fast points); whatever happens, the finished points are written before this
    returns or raises. A KeyboardInterrupt (Ctrl-C) propagates after they are on disk.
    """
    if executor not in EXECUTORS:
        raise ParameterError("executor", executor, f"choose one of {EXECUTORS}")
    t0 = time.perf_counter()
    out = Path(out)
    header = spec.header()
    grid_points = spec.points()
    order = {point_key(v): i for i, v in enumerate(grid_points)}
    done: dict[tuple, dict[str, Any]] = {}
    if resume:
        for pt in load_for_resume(out, header) if previous is None else previous:
            done[point_key(pt["values"])] = dict(pt)
    reused = len(done)
    todo = [v for v in grid_points if point_key(v) not in done]

    def document() -> dict[str, Any]:
        pts = sorted(done.items(), key=lambda kv: order.get(kv[0], len(order)))
        missing = [v for v in grid_points if point_key(v) not in done]
        return {**header, "executor": executor, "complete": not missing,
                "n_points": len(grid_points), "points": [pt for _, pt in pts]}

    write_json(out, document(), indent=1)
    bar = progress_bar(len(grid_points), enabled=progress, initial=reused, unit="FW",
                       desc="sweep", smoothing=0.0, dynamic_ncols=True, leave=True)
    tasks = [spec.task(v) for v in todo]
    computed = 0
    last_write = time.monotonic()
    dirty = False
    if executor == "local":
        stream = iter_local(tasks)
    else:
        stream = iter_dask(tasks, scheduler=scheduler, workers=workers, log=log)
    try:
        for pt in stream:
            done[point_key(pt["values"])] = pt
            computed += 1
            dirty = True
            if time.monotonic() - last_write >= flush_seconds or computed == len(todo):
                write_json(out, document(), indent=1)
                last_write, dirty = time.monotonic(), False
            if bar is not None:
                bar.update(1)
    finally:
        if dirty:
            write_json(out, document(), indent=1)
        close = getattr(stream, "close", None)
        if close is not None:
            close()
        if bar is not None:
            bar.close()
    return SweepResult(document(), computed, reused, time.perf_counter() - t0)
