"""The 2^n-tree Force-Workspace: subdivision, labels, merge, point location, JSON.

The root box is the model's C-space box. A cell at level l has integer coordinates
``index`` in [0, 2^l)^n and side ``(upper - lower) / 2^l``. Building proceeds level by
level, testing every box of a level in one vectorised call per test (kinematic, joint
range, force), so the cost is a handful of numpy calls per level, not a solver per cell.
Mixed boxes are split into 2^n children down to ``depth``. A leaf still mixed at ``depth``
is bounded once more through its sub-boxes (:func:`~fws_planner.core.celltests.refine`,
``refine`` levels deep): proven feasible (infeasible) if every sub-box is; the leaves stay
those of ``depth``. What is still mixed stays mixed (unresolved) and is never planned
through.

Each leaf stores its d* at the centre (N; NaN where the centre is out of reach) and what
binds there: ``kinematic``, ``joint_limit`` or the force rows of the binding pair, so an
obstacle can be explained as the paper explains its A, B and C.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=5)
>>> sorted(fw.stats.count)
['feasible', 'infeasible', 'mixed']
>>> int(fw.label_at([[0.0, 1.4]])[0]) in (0, 1, 2)
True
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from fws_planner.core import celltests, margin
from fws_planner.core.angles import wrap_into
from fws_planner.core.progress import progress_bar
from fws_planner.core.robot import (
    BIND_JOINT,
    BIND_KINEMATIC,
    BIND_NAMES,
    BIND_NONE,
    BIND_OBSTACLE,
    FEASIBLE,
    INFEASIBLE,
    LABEL_NAMES,
    MIXED,
)
from fws_planner.exceptions import ParameterError

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel

#: Deepest tree accepted (2^(n*depth) finest cells).
MAX_DEPTH = 12
#: Revision of the cell tests: bump whenever a change could alter the labels a build
#: gives, so that FWs cached on disk by an older engine are rebuilt, not served.
ENGINE_VERSION = 5
#: Levels of internal subdivision of the finest mixed leaves (``refine`` of the build).
DEFAULT_REFINE = 3


@dataclass(frozen=True)
class TreeStats:
    """Counts and timing of one build.

    Attributes
    ----------
    count: leaves per label name.
    d_star_evaluations: configurations or boxes whose d* (or force bounds) were evaluated.
    boxes_tested: boxes that went through the cell tests.
    seconds: wall time of the build (s).
    """

    count: dict[str, int]
    d_star_evaluations: int
    boxes_tested: int
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "count": dict(self.count),
            "d_star_evaluations": self.d_star_evaluations,
            "boxes_tested": self.boxes_tested,
            "seconds": self.seconds,
        }


_T = TypeVar("_T")


@dataclass(frozen=True, eq=False)
class ForceWorkspace:
    """A built FW: leaves of the 2^n-tree as parallel arrays (one row per leaf).

    Attributes
    ----------
    model: the robot model (one stance, one pose).
    depth: finest level.
    test: force test used, ``"default"`` or ``"paper"``.
    level: (N,) level of each leaf.
    index: (N, n) integer coordinates of each leaf at its level.
    label: (N,) INFEASIBLE / FEASIBLE / MIXED.
    d_star: (N,) d* at the leaf centre (N), NaN out of reach.
    upper_row, lower_row: (N,) binding rows at the centre (-1 where none).
    binding: (N,) code: BIND_KINEMATIC, BIND_JOINT, a force row index, or BIND_NONE.
    stats: build statistics.

    Data derived from the leaves (the point-location table, the search graph, the
    planner's cell arrays, ...) is built on first use by :meth:`derived` and lives as long
    as the FW does.

    Examples
    --------
    >>> from fws_planner import ClimberParams, Label, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=4)
    >>> fw.lo.shape == fw.hi.shape == (fw.n_leaves, 2)
    True
    >>> {Label(v).name for v in fw.label.tolist()} <= {"FEASIBLE", "INFEASIBLE", "MIXED"}
    True
    """

    model: RobotModel
    depth: int
    test: str
    level: np.ndarray
    index: np.ndarray
    label: np.ndarray
    d_star: np.ndarray
    upper_row: np.ndarray
    lower_row: np.ndarray
    binding: np.ndarray
    stats: TreeStats
    _derived: dict = field(default_factory=dict, repr=False)
    _derived_lock: Any = field(default_factory=threading.Lock, repr=False)
    _derived_locks: dict = field(default_factory=dict, repr=False)  # one per name

    # ----------------------------------------------------------------- geometry
    @property
    def n_leaves(self) -> int:
        return int(self.level.shape[0])

    def side(self, level: np.ndarray | int) -> np.ndarray:
        """Side lengths (..., n) (rad) of cells at ``level``."""
        span = self.model.upper - self.model.lower
        return span / (2.0 ** np.asarray(level, dtype=float))[..., None]

    @property
    def lo(self) -> np.ndarray:
        return self.model.lower + self.index * self.side(self.level)

    @property
    def hi(self) -> np.ndarray:
        return self.lo + self.side(self.level)

    @property
    def centres(self) -> np.ndarray:
        return self.lo + 0.5 * self.side(self.level)

    def binding_names(self) -> list[str | None]:
        """Per leaf: ``kinematic``, ``joint_limit``, ``wall_left``, ``wall_right``,
        ``obstacle``, ``limb_contact``, the binding force row, or None."""
        return [binding_name(self.model, int(b)) for b in self.binding]

    # ----------------------------------------------------------------- point location
    def locate(self, q: np.ndarray) -> np.ndarray:
        """Leaf index of each configuration q (..., n) (rad); angles are wrapped into the box."""
        q = np.asarray(q, dtype=float)
        shape = q.shape[:-1]
        q = wrap_into(self.model, q.reshape(-1, self.model.dim))
        locator = self.derived("locator", _build_locator)
        out = np.full(q.shape[0], -1, dtype=np.int64)
        for lev, (keys, rows) in locator.items():
            m = 1 << lev
            idx = np.floor((q - self.model.lower) / self.side(lev)).astype(np.int64)
            idx = np.clip(idx, 0, m - 1)
            key = linear_index(idx, m)
            pos = np.searchsorted(keys, key)
            pos = np.clip(pos, 0, len(keys) - 1)
            hit = keys[pos] == key
            out = np.where(hit & (out < 0), rows[pos], out)
        return out.reshape(shape)

    def __repr__(self) -> str:
        c = np.bincount(self.label.astype(np.int64), minlength=3)
        return (f"ForceWorkspace(depth={self.depth}, test={self.test!r}, "
                f"leaves={self.n_leaves}, feasible={c[FEASIBLE]}, "
                f"infeasible={c[INFEASIBLE]}, mixed={c[MIXED]})")

    def label_at(self, q: np.ndarray) -> np.ndarray:
        """Label of the leaf containing each q (..., n) (rad)."""
        return self.label[self.locate(q)]

    def derived(self, name: str, build: Callable[[ForceWorkspace], _T]) -> _T:
        """Data derived from this FW, built by ``build(self)`` on first use and kept with it.

        Thread-safe and built once: the first caller of a ``name`` builds it under that
        name's own lock while later callers wait for it (a fine grid costs tens of MB of
        temporaries, which a burst of requests on a new FW would otherwise multiply), and
        a reader never sees a half-built value. Other names are built meanwhile. A build
        that raises leaves nothing stored: the next caller tries again. The value is
        released with the FW.

        Parameters
        ----------
        name : str
            Key of the derived data, one per kind (``"locator"``, ``"search_graph"``, ...).
        build : callable
            ``build(fw)`` returns the value.

        Returns
        -------
        object
            The value stored under ``name``.

        Examples
        --------
        >>> from fws_planner import ClimberParams, PlanarClimber
        >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), 3)
        >>> fw.derived("n_feasible", lambda f: int((f.label == FEASIBLE).sum())) >= 0
        True
        """
        try:
            return self._derived[name]
        except KeyError:
            pass
        with self._derived_lock:
            lock = self._derived_locks.setdefault(name, threading.Lock())
        with lock:
            try:
                return self._derived[name]
            except KeyError:
                value = build(self)
                self._derived[name] = value
                return value

    # ----------------------------------------------------------------- export
    def to_dict(self, space: str = "joint") -> dict[str, Any]:
        """The JSON document of ``fws map``: params, pose, depth, test, cells and counts.

        Parameters
        ----------
        space : str
            ``"joint"`` or ``"body"``: the space of the figure that goes with it (the
            cells are always in joint space, rad).

        Returns
        -------
        dict
            Keys ``params``, ``pose``, ``depth``, ``space``, ``test``, ``cells`` (see
            :meth:`cells`) and ``stats`` (label counts, d* evaluations, boxes tested,
            seconds).
        """
        stats = self.stats.to_dict()
        return {
            "params": self.model.params.to_dict(),
            "pose": self.model.pose,
            "depth": self.depth,
            "space": space,
            "test": self.test,
            "cells": self.cells(),
            "stats": {
                **stats["count"],
                "d_star_evaluations": stats["d_star_evaluations"],
                "boxes_tested": stats["boxes_tested"],
                "seconds": stats["seconds"],
            },
        }

    def cells(self) -> list[dict[str, Any]]:
        """JSON-ready list of ``{"lo", "hi", "label", "d_star", "binding"}`` (joint space, rad);
        a cell whose centre touches an obstacle also has ``"obstacle"`` (its name)."""
        lo, hi = self.lo, self.hi
        names = self.binding_names()
        out = []
        for i in range(self.n_leaves):
            d = float(self.d_star[i])
            cell = {
                "lo": [float(v) for v in lo[i]],
                "hi": [float(v) for v in hi[i]],
                "label": LABEL_NAMES[int(self.label[i])],
                "d_star": d if np.isfinite(d) else None,
                "binding": names[i],
            }
            if names[i] == "obstacle":
                cell["obstacle"] = obstacle_name(self.model, int(self.binding[i]))
            out.append(cell)
        return out

    def area(self, label: int) -> float:
        """Total C-space volume (rad^n) of leaves with ``label``."""
        vol = np.prod(self.side(self.level), axis=-1)
        return float(vol[self.label == label].sum())


def binding_name(model: RobotModel, code: int) -> str | None:
    """Name of a binding code: a force row's name, ``kinematic``, ``joint_limit``,
    ``wall_left``, ``wall_right``, ``obstacle``, ``limb_contact``, or None."""
    if code in BIND_NAMES:
        return BIND_NAMES[code]
    if code <= BIND_OBSTACLE:
        return "obstacle"
    if code < 0:
        return None
    return model.row_names[code]


def obstacle_name(model: RobotModel, code: int) -> str | None:
    """The obstacle's name for a code ``BIND_OBSTACLE - k``, else None."""
    if code > BIND_OBSTACLE:
        return None
    names = getattr(model, "obstacle_names", ())
    k = BIND_OBSTACLE - int(code)
    return names[k] if k < len(names) else None


def locate(fw: ForceWorkspace, q: np.ndarray) -> np.ndarray:
    """Leaf index of each configuration in ``q`` (point location in the 2^n-tree).

    Parameters
    ----------
    fw : ForceWorkspace
        A built FW.
    q : array_like
        Configurations (..., n) (rad); periodic axes are wrapped into the box first.

    Returns
    -------
    numpy.ndarray
        Leaf rows (...) of ``fw``, int64; ``fw.label[locate(fw, q)]`` are their labels.

    Examples
    --------
    >>> from fws_planner import ClimberParams, Label, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=5)
    >>> leaf = locate(fw, [[0.0, 1.4], [2 * np.pi, 1.4]])   # the same place twice
    >>> bool(leaf[0] == leaf[1]), Label(fw.label[leaf[0]]).name in Label.__members__
    (True, True)
    """
    return fw.locate(q)


def _build_locator(fw: ForceWorkspace) -> dict:
    """Point-location table of ``fw``: per level, the sorted linear keys and their rows."""
    table = {}
    for lev in np.unique(fw.level):
        rows = np.nonzero(fw.level == lev)[0]
        keys = linear_index(fw.index[rows], 1 << int(lev))
        order = np.argsort(keys)
        table[int(lev)] = (keys[order], rows[order])
    return table


def linear_index(idx: np.ndarray, m: int) -> np.ndarray:
    """Row-major linear index of integer coordinates ``idx`` (M, n) in [0, m)^n."""
    key = np.zeros(idx.shape[0], dtype=np.int64)
    for j in range(idx.shape[1]):
        key = key * m + idx[:, j]
    return key


def pick_binding(model: RobotModel, upper_row: np.ndarray, lower_row: np.ndarray) -> np.ndarray:
    """One row per pair: the actuator member of a binding pair if there is one, else the
    upper row (or the lower one where there is no upper). Obstacle A of the paper (actuator
    1 against left-wall friction) is then attributed to ``actuator_1``."""
    names = np.array(list(model.row_names) + [""], dtype=object)
    is_act = np.array([n.startswith("actuator") for n in names])
    u = np.where(upper_row >= 0, upper_row, len(names) - 1)
    lw = np.where(lower_row >= 0, lower_row, len(names) - 1)
    choice = np.where(is_act[lw] & ~is_act[u], lower_row, np.where(upper_row >= 0, upper_row,
                                                                   lower_row))
    return choice.astype(np.int16)


def centre_margins(model: RobotModel,
                   centres: np.ndarray) -> tuple[margin.MarginResult, np.ndarray]:
    """d* (N), binding rows and binding code at leaf centres (rad), all vectorised."""
    res = margin.evaluate(model, centres)
    reach = model.reach(centres)
    joint = model.joint_ok(centres)
    geometry = getattr(model, "geometry_binding", None)
    binding = pick_binding(model, res.upper_row, res.lower_row)
    if geometry is not None:
        geom = np.asarray(geometry(centres))
        binding = np.where(geom != BIND_NONE, geom, binding)
    binding = np.where(reach <= 0, BIND_KINEMATIC, np.where(~joint, BIND_JOINT, binding))
    binding = np.where(np.isnan(res.d_star) & (reach > 0), BIND_NONE, binding)
    return res, binding.astype(np.int16)


def build_force_workspace(
    model: RobotModel,
    depth: int = 6,
    test: str = "default",
    merge: bool = False,
    progress: bool = False,
    split: int = 1,
    refine: int = DEFAULT_REFINE,
) -> ForceWorkspace:
    """Build the force workspace of ``model`` down to ``depth``.

    Every box of a level is tested at once (kinematic reach, joint ranges, forces); mixed
    boxes are split into 2^n children down to ``depth`` (cells of side span / 2^depth, rad).

    Parameters
    ----------
    model : RobotModel
        One stance of one robot (:class:`~fws_planner.core.robot.RobotModel`).
    depth : int
        Finest level, 0..``MAX_DEPTH``.
    test : str
        Force cell test: ``"default"`` (rigorous interval bounds: a feasible or infeasible
        label is proven) or ``"paper"`` (centre LP plus a local search, for comparison).
    merge : bool
        Merge equal-labelled siblings after subdivision.
    progress : bool
        Show a progress bar on stderr when the build takes more than a second.
    split : int
        Sub-boxes per axis that the default force test bounds separately at every level
        (1 = none, the default: the tree's own subdivision does that above the finest
        level, and ``refine`` at it).
    refine : int
        Levels of internal subdivision of the finest leaves the default test leaves
        mixed (:func:`~fws_planner.core.celltests.refine`; 0 = none): a leaf becomes
        feasible when all of its 4^refine sub-boxes (at most) are proven feasible.

    Returns
    -------
    ForceWorkspace
        The leaves with their labels, d* at the centres (N) and binding constraints.

    Raises
    ------
    ParameterError
        If ``depth`` or ``test`` is out of range.

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=5)
    >>> fw
    ForceWorkspace(depth=5, test='default', leaves=..., feasible=..., infeasible=..., mixed=...)
    >>> fw.stats.count["feasible"] > 0
    True
    """
    if not isinstance(depth, (int, np.integer)) or not 0 <= depth <= MAX_DEPTH:
        raise ParameterError("depth", depth, f"must be an integer in 0..{MAX_DEPTH}")
    if test not in celltests.FORCE_TESTS:
        raise ParameterError("test", test, f"choose one of {celltests.FORCE_TESTS}")
    t0 = time.perf_counter()
    n = model.dim
    offsets = np.array(list(itertools.product((0, 1), repeat=n)), dtype=np.int64)
    idx = np.zeros((1, n), dtype=np.int64)
    # geometric label of each box: FEASIBLE once a box (or its parent) is proven clear, so
    # that its children skip the geometric test
    geom = np.full(1, celltests.UNKNOWN, dtype=np.int8)
    levels, indices, labels = [], [], []
    evaluations = tested = 0
    bar = _progress(depth + 1, progress)
    span = model.upper - model.lower
    for lev in range(depth + 1):
        side = span / 2.0**lev
        lo = model.lower + idx * side
        hi = lo + side
        tested += lo.shape[0]
        lab, ev = celltests.classify(model, lo, hi, test, split, geometry=geom)
        evaluations += ev
        if lev == depth and refine > 0 and test == "default":
            # the finest level: decide what the whole-box bounds leave mixed by bounding
            # sub-boxes (the leaves stay; a label holds for the whole leaf)
            und = np.nonzero(lab == MIXED)[0]
            if und.size:
                sub, ev = celltests.refine(model, lo[und], hi[und], refine, geometry=geom[und])
                lab[und] = sub
                evaluations += ev
        final = lab != MIXED if lev < depth else np.ones_like(lab, dtype=bool)
        levels.append(np.full(int(final.sum()), lev, dtype=np.int8))
        indices.append(idx[final])
        labels.append(lab[final])
        parents = idx[~final]
        idx = (parents[:, None, :] * 2 + offsets[None, :, :]).reshape(-1, n)
        geom = np.repeat(np.where(geom[~final] == FEASIBLE, FEASIBLE, celltests.UNKNOWN),
                         offsets.shape[0]).astype(np.int8)
        if bar is not None:
            bar.update(1)
            bar.set_postfix(level=lev, boxes=int(lo.shape[0]), refresh=False)
        if idx.shape[0] == 0:
            if bar is not None:
                bar.update(depth - lev)
            break
    if bar is not None:
        bar.close()
    level = np.concatenate(levels)
    index = np.concatenate(indices).reshape(-1, n)
    label = np.concatenate(labels).astype(np.int8)
    if merge:
        level, index, label = _merge(level, index, label, n)
    fw = _finish(model, depth, test, level, index, label, evaluations, tested, t0)
    if merge:
        # a merged infeasible cell keeps one binding; recompute at the merged centres
        pass
    return fw


def _finish(model, depth, test, level, index, label, evaluations, tested, t0) -> ForceWorkspace:
    span = model.upper - model.lower
    centres = model.lower + (index + 0.5) * (span / (2.0 ** level.astype(float))[:, None])
    res, binding = centre_margins(model, centres)
    evaluations += int(centres.shape[0])
    count = {name: int((label == code).sum()) for code, name in LABEL_NAMES.items()}
    stats = TreeStats(count, evaluations, int(tested), time.perf_counter() - t0)
    return ForceWorkspace(
        model=model, depth=depth, test=test, level=level, index=index, label=label,
        d_star=res.d_star, upper_row=res.upper_row.astype(np.int16),
        lower_row=res.lower_row.astype(np.int16), binding=binding, stats=stats,
    )


def _merge(level, index, label, n):
    """Merge complete sets of 2^n equal-labelled (feasible or infeasible) siblings."""
    level, index, label = level.copy(), index.copy(), label.copy()
    k = 1 << n
    for lev in range(int(level.max(initial=0)), 0, -1):
        at = np.nonzero((level == lev) & (label != MIXED))[0]
        if at.size == 0:
            continue
        parent = index[at] // 2
        m = 1 << (lev - 1)
        key = linear_index(parent, m) * 3 + label[at]
        _uniq, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
        full = counts[inverse] == k
        if not full.any():
            continue
        drop = at[full]
        first = np.unique(inverse[full], return_index=True)[1]
        new_idx = parent[full][first]
        new_lab = label[drop][first]
        keep = np.ones(level.shape[0], dtype=bool)
        keep[drop] = False
        level = np.concatenate([level[keep], np.full(new_idx.shape[0], lev - 1, np.int8)])
        index = np.concatenate([index[keep], new_idx])
        label = np.concatenate([label[keep], new_lab])
    return level, index, label


def _progress(total: int, enabled: bool):
    return progress_bar(total, enabled=enabled, desc="FW levels", unit="level", delay=1.0)
