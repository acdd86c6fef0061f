"""Design studies: non-dimensional design parameters and the measures of one design.

Non-dimensional parameters (design note, section 3; the source paper's equation 8)
-----------------------------------------------------------------------------------
The sign of d*, hence every label of the FW, depends only on

* ``i_nd`` = tau_max / (W L) for all three actuators (or ``i_nd1``, ``i_nd2``, ``i_nd3``
  one joint each); resolving sets tau_max = i_nd W L and tau_min = -tau_max;
* ``a_nd`` = a / L, ``b_nd`` = b / L, ``h_nd`` = h / L (``ab_nd`` sets a_nd = b_nd, the
  paper's a = b reduction);
* ``mu_left``, ``mu_right`` (already dimensionless);

and on q and the pose P. :func:`apply_values` resolves such keys against a base
:class:`~fws_planner.core.params.ClimberParams` with the base's W and L (after any
dimensional keys of the same point: ``W``, ``a``, ``b``, ``L``, ``h``, ``mu``,
``tau_max``, ``tau_min`` are applied first, as ``--set`` would). Only the fields a key
names are changed, so a point that varies ``i_nd`` keeps a, b, h bit for bit.

Measures (all in body space, one branch of the left limb)
---------------------------------------------------------
:func:`measure` rasterises the FW over body positions with
:func:`fws_planner.core.bodyspace.body_map` (left elbow ``down`` by default) and reports

* ``feasible_area`` (m^2): raster cells whose leaf is feasible (a sound lower bound on the
  true feasible area at this depth: mixed leaves are counted in ``unresolved_area``, and
  ``feasible_area_bounds`` = [feasible_area, feasible_area + unresolved_lens_area] brackets
  the truth on the raster, ``unresolved_lens_area`` being the unresolved cells inside the
  lens, where alone a cell can be feasible; ``feasible_fraction_bounds`` the same over the
  lens);
* ``reachable_area`` (m^2): the lens both limbs can reach, |X - C_L| and |X - C_R| in
  [|a - b|, a + b], evaluated exactly at the raster cell centres;
* ``feasible_fraction`` = feasible_area / reachable_area;
* ``obstacles`` (m^2 per binding name): constraint-obstacle cells grouped by the binding
  constraint of their leaf (``fw.binding_names()``: ``actuator_1`` ... ``friction_right``,
  ``joint_limit``), every force-row name present, 0.0 where there is none;
* ``components``: connected feasible regions of the raster (``scipy.ndimage.label``)
  of at least ``min_component_area`` (default (L / 50)^2, about 9 raster cells);
  connectivity 1 (the default) joins raster cells that share an edge, 2 also joins
  cells that touch at a corner. Smaller regions (specks: one finest leaf next to
  mixed ones, or a leaf squeezed thin near a kinematic singularity, typically 1 to 5
  cells) are counted separately in ``small_components``; they depend on the raster
  resolution and would make the count meaningless;
* ``vertical_reach`` (m): the largest height difference between two cell centres of one
  connected feasible region: how far one pull-up can lift the body without leaving
  the feasible set (0.0 if nothing is feasible).

:func:`measure_reference` computes the same numbers cell by cell with plain Python
loops (inverse kinematics, point location, a breadth-first flood fill); the tests check
the two agree exactly.

Example
-------
>>> from fws_planner.core.params import ClimberParams
>>> p = apply_values(ClimberParams.from_name("table1"), {"i_nd": 0.5, "a_nd": 0.5})
>>> round(p.tau_max[0] / (p.W * p.L), 12), p.tau_min[0] == -p.tau_max[0], p.a == 0.152
(0.5, True, True)
>>> round(value_of(ClimberParams.from_name("table1"), "i_nd"), 3)
0.499
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.ndimage

from fws_planner.core.bodyspace import (
    FREE,
    GEOMETRIC,
    JOINT_RANGE,
    OBSTACLE,
    UNRESOLVED,
    BodyMap,
    body_map,
)
from fws_planner.core.params import ClimberParams, finite_number
from fws_planner.core.robot import BIND_KINEMATIC, FEASIBLE, INFEASIBLE
from fws_planner.core.tree import binding_name
from fws_planner.exceptions import ParameterError

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.tree import ForceWorkspace

#: Non-dimensional design keys.
ND_KEYS = ("i_nd", "i_nd1", "i_nd2", "i_nd3", "a_nd", "b_nd", "ab_nd", "h_nd",
           "mu_left", "mu_right")
#: Dimensional keys (those of ``--set`` that take one number).
DIM_KEYS = ("W", "a", "b", "L", "h", "mu_left", "mu_right", "mu", "tau_max", "tau_min")
#: Every key a design point may set.
DESIGN_KEYS = tuple(dict.fromkeys(ND_KEYS + DIM_KEYS))

#: Measures a design chart can show, with their axis labels.
CHART_MEASURES = {
    "feasible_fraction": "feasible fraction of the reachable lens (-)",
    "vertical_reach": "vertical reach in one feasible component (m)",
    "feasible_area": "feasible area (m^2)",
}

#: Raster cells per wall separation L of the default body-space resolution.
CELLS_PER_L = 150
#: Default smallest counted component: a square of side L / this.
COMPONENT_SIDE_PER_L = 50


def apply_values(base: ClimberParams, values: Mapping[str, Any]) -> ClimberParams:
    """``base`` with the design keys of one point applied (see the module docstring).

    Dimensional keys go first; non-dimensional keys are then resolved with the resulting
    W and L. Unknown keys and meaningless values raise :class:`ParameterError`.

    >>> p = apply_values(ClimberParams.from_name("table1"), {"W": 10.0, "i_nd1": 1.0})
    >>> p.tau_max, p.tau_min[0]
    ((3.04, 5.74, 5.74), -3.04)
    """
    for key in values:
        if key not in DESIGN_KEYS:
            raise ParameterError(key, values[key],
                                 f"unknown design key; known: {', '.join(DESIGN_KEYS)}")
    vals = {k: finite_number(k, v) for k, v in values.items()}
    dim = {k: v for k, v in vals.items() if k in DIM_KEYS}
    p = base.with_overrides(dim) if dim else base
    W, L = p.W, p.L
    changes: dict[str, Any] = {}
    tmax, tmin = list(p.tau_max), list(p.tau_min)
    joints = [("i_nd", (0, 1, 2))] + [(f"i_nd{i + 1}", (i,)) for i in range(3)]
    for key, which in joints:
        if key in vals:
            i_nd = vals[key]
            if i_nd < 0.0:
                raise ParameterError(key, i_nd, "torque limit ratio cannot be negative")
            for j in which:
                tmax[j] = i_nd * W * L
                tmin[j] = -tmax[j]
            changes["tau_max"], changes["tau_min"] = tuple(tmax), tuple(tmin)
    for key, fields in (("ab_nd", ("a", "b")), ("a_nd", ("a",)), ("b_nd", ("b",)),
                        ("h_nd", ("h",))):
        if key in vals:
            x = vals[key]
            if key != "h_nd" and x <= 0.0:
                raise ParameterError(key, x, "link length ratio must be positive")
            for f in fields:
                changes[f] = x * L
    return replace(p, **changes) if changes else p


def value_of(params: ClimberParams, key: str) -> float:
    """The value of design ``key`` for ``params`` (i_nd: of joint 1's tau_max).

    >>> value_of(ClimberParams.from_name("table1"), "a_nd")
    0.5
    """
    p = params
    nd = {
        "i_nd": p.tau_max[0] / (p.W * p.L),
        "i_nd1": p.tau_max[0] / (p.W * p.L),
        "i_nd2": p.tau_max[1] / (p.W * p.L),
        "i_nd3": p.tau_max[2] / (p.W * p.L),
        "a_nd": p.a / p.L, "b_nd": p.b / p.L, "ab_nd": p.a / p.L, "h_nd": p.h / p.L,
        "mu": p.mu_left, "tau_max": p.tau_max[0], "tau_min": p.tau_min[0],
    }
    if key in nd:
        return float(nd[key])
    if key in DESIGN_KEYS:
        return float(getattr(p, key))
    raise ParameterError(key, None, f"unknown design key; known: {', '.join(DESIGN_KEYS)}")


def default_resolution(params: ClimberParams) -> float:
    """Body-space raster cell size (m): L / :data:`CELLS_PER_L`."""
    return params.L / CELLS_PER_L


def default_min_component_area(params: ClimberParams) -> float:
    """Smallest feasible region (m^2) counted in ``components``: (L / 50)^2."""
    return (params.L / COMPONENT_SIDE_PER_L) ** 2


# --------------------------------------------------------------------------- measures
@dataclass(frozen=True)
class DesignMeasures:
    """What one design (one FW) offers, measured in body space.

    Attributes
    ----------
    feasible_area: body-space area (m^2) of feasible raster cells.
    reachable_area: area (m^2) of the lens both limbs can reach.
    feasible_fraction: feasible_area / reachable_area (-); 0 if the lens is empty.
    unresolved_area: area (m^2) of raster cells in mixed (unresolved) leaves.
    obstacles: area (m^2) of constraint-obstacle cells per binding constraint name.
    components: number of connected feasible regions of at least the minimum area.
    small_components: number of smaller connected feasible regions (specks).
    vertical_reach: largest height difference (m) inside one connected feasible region.
    resolution: raster cell size (m).
    elbow: the left limb's branch, ``"down"`` or ``"up"``.
    unresolved_lens_area: the part of ``unresolved_area`` inside the lens (m^2): only
        there can a cell be feasible (the cells of a mixed leaf outside the lens are out
        of reach), so it is what the bracket adds above the proven area.
    """

    feasible_area: float
    reachable_area: float
    feasible_fraction: float
    unresolved_area: float
    obstacles: dict[str, float]
    components: int
    small_components: int
    vertical_reach: float
    resolution: float
    elbow: str
    unresolved_lens_area: float | None = None

    @property
    def feasible_area_bounds(self) -> tuple[float, float]:
        """The bracket of the true feasible area (m^2): every feasible raster cell is proven,
        and the cells of mixed leaves inside the lens are all that could still be feasible
        (``unresolved_area`` where the lens part is not known)."""
        extra = (self.unresolved_area if self.unresolved_lens_area is None
                 else self.unresolved_lens_area)
        return self.feasible_area, self.feasible_area + extra

    @property
    def feasible_fraction_bounds(self) -> tuple[float, float]:
        """:attr:`feasible_area_bounds` as fractions of the reachable lens (-)."""
        if self.reachable_area <= 0:
            return 0.0, 0.0
        lo, hi = self.feasible_area_bounds
        return lo / self.reachable_area, hi / self.reachable_area

    def to_dict(self) -> dict[str, Any]:
        """JSON form: every attribute, plus ``feasible_area_bounds`` and
        ``feasible_fraction_bounds`` ([lower, upper])."""
        return {
            "feasible_area": self.feasible_area,
            "feasible_fraction": self.feasible_fraction,
            "obstacles": dict(self.obstacles),
            "components": self.components,
            "vertical_reach": self.vertical_reach,
            "reachable_area": self.reachable_area,
            "unresolved_area": self.unresolved_area,
            "small_components": self.small_components,
            "resolution": self.resolution,
            "elbow": self.elbow,
            "unresolved_lens_area": self.unresolved_lens_area,
            "feasible_area_bounds": list(self.feasible_area_bounds),
            "feasible_fraction_bounds": list(self.feasible_fraction_bounds),
        }


def obstacle_names(model: PlanarClimber) -> list[str]:
    """Binding names an obstacle can carry for ``model``: its force rows, joint_limit (with
    joint ranges) and the geometric ones of its world (wall_left, wall_right with solid
    walls, obstacle, limb_contact)."""
    names = list(dict.fromkeys(model.row_names))
    p = model.params
    if getattr(p, "joint_min", None) is not None:
        names.append("joint_limit")
    if getattr(p, "solid_walls", False):
        names += ["wall_left", "wall_right"]
    if getattr(p, "obstacles", ()):
        names.append("obstacle")
    if getattr(p, "limbs_share_plane", False):
        names.append("limb_contact")
    return names


def lens_mask(params: ClimberParams, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(ny, nx) True where both limbs reach the body position (x, y) (m, stance frame)."""
    X, Y = np.meshgrid(x, y)
    lo, hi = abs(params.a - params.b), params.a + params.b
    d1 = np.hypot(X, Y)
    d2 = np.hypot(X - params.L, Y - params.h)
    return (d1 >= lo) & (d1 <= hi) & (d2 >= lo) & (d2 <= hi)


def _structure(connectivity: int) -> np.ndarray:
    if connectivity not in (1, 2):
        raise ParameterError("connectivity", connectivity, "must be 1 (edges) or 2 (corners)")
    return scipy.ndimage.generate_binary_structure(2, connectivity)


def leaf_binding_names(fw: ForceWorkspace) -> np.ndarray:
    """Per leaf: the binding name as an object array (None where nothing binds)."""
    codes = np.asarray(fw.binding, dtype=np.int64)
    uniq, inv = np.unique(codes, return_inverse=True)
    names = np.array([binding_name(fw.model, int(c)) for c in uniq], dtype=object)
    return names[inv.reshape(codes.shape)]


def measure(fw: ForceWorkspace, resolution: float | None = None, elbow: str = "down",
            connectivity: int = 1, min_component_area: float | None = None,
            bm: BodyMap | None = None) -> DesignMeasures:
    """The design measures of ``fw`` (a climber FW), vectorised over the raster (cells of
    ``resolution`` m; ``min_component_area`` in m^2).

    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=5)
    >>> m = measure(fw, resolution=0.01)
    >>> 0.0 < m.feasible_fraction < 1.0 and m.components >= 1
    True
    """
    p = fw.model.params
    res = float(resolution) if resolution is not None else default_resolution(p)
    if not res > 0.0:
        raise ParameterError("resolution", resolution, "must be positive")
    structure = _structure(connectivity)
    bm = bm if bm is not None else body_map(fw, resolution=res, elbow=elbow)
    cell = bm.resolution**2
    free = bm.category == FREE
    lens = lens_mask(p, bm.x, bm.y)
    reachable = float(lens.sum()) * cell
    feasible = float(free.sum()) * cell
    obstacles = dict.fromkeys(obstacle_names(fw.model), 0.0)
    obst = np.isin(bm.category, (OBSTACLE, JOINT_RANGE, GEOMETRIC))
    if obst.any():
        codes = np.asarray(fw.binding, dtype=np.int64)[bm.leaf[obst]]
        uniq, counts = np.unique(codes, return_counts=True)
        for c, n in zip(uniq, counts):
            name = binding_name(fw.model, int(c)) or "unattributed"
            obstacles[name] = obstacles.get(name, 0.0) + float(n) * cell
    min_area = (default_min_component_area(p) if min_component_area is None
                else float(min_component_area))
    labels, n_comp = scipy.ndimage.label(free, structure=structure)
    reach, big = 0.0, 0
    if n_comp:
        rows = np.nonzero(free)[0]
        lab = labels[free] - 1
        top = np.full(n_comp, -1, dtype=np.int64)
        bottom = np.full(n_comp, np.iinfo(np.int64).max, dtype=np.int64)
        np.maximum.at(top, lab, rows)
        np.minimum.at(bottom, lab, rows)
        reach = float(np.max(bm.y[top] - bm.y[bottom]))
        big = int((np.bincount(lab, minlength=n_comp) * cell >= min_area).sum())
    return DesignMeasures(
        feasible_area=feasible,
        reachable_area=reachable,
        feasible_fraction=feasible / reachable if reachable > 0 else 0.0,
        unresolved_area=float((bm.category == UNRESOLVED).sum()) * cell,
        unresolved_lens_area=float(((bm.category == UNRESOLVED) & lens).sum()) * cell,
        obstacles=obstacles,
        components=big,
        small_components=int(n_comp) - big,
        vertical_reach=reach,
        resolution=bm.resolution,
        elbow=elbow,
    )


def true_feasible_area(model: PlanarClimber, bm: BodyMap) -> float:
    """The dense truth on a body-space raster (m^2): the cells whose configuration (the
    raster's inverse kinematics, ``bm.q``) is feasible pointwise (reach, joint ranges,
    d* > 0). A sound FW's ``feasible_area_bounds`` on the same raster contain it."""
    from fws_planner.core import margin

    q = bm.q.reshape(-1, bm.q.shape[-1])
    ok = np.all(np.isfinite(q), axis=-1)
    truth = np.zeros(q.shape[0], dtype=bool)
    truth[ok] = margin.feasible(model, q[ok])
    return float(truth.sum()) * bm.resolution**2


def measure_reference(fw: ForceWorkspace, resolution: float | None = None, elbow: str = "down",
                      connectivity: int = 1,
                      min_component_area: float | None = None) -> DesignMeasures:
    """The slow, obviously correct route of :func:`measure`: one raster cell (``resolution``
    m) at a time.

    Uses the same raster grid as :func:`~fws_planner.core.bodyspace.body_map` (cell centres
    ``-(a + b) + res (k + 1/2)``) but its own inverse kinematics call, point location,
    category rule and a breadth-first flood fill per component.
    """
    p = fw.model.params
    res = float(resolution) if resolution is not None else default_resolution(p)
    reach_r = p.a + p.b
    n = max(2, int(np.ceil(2 * reach_r / res)))
    coords = [-reach_r + res * (k + 0.5) for k in range(n)]
    cell = res * res
    category: dict[tuple[int, int], str] = {}
    names = dict.fromkeys(obstacle_names(fw.model), 0.0)
    lens = 0
    in_lens: set[tuple[int, int]] = set()
    lo_r, hi_r = abs(p.a - p.b), p.a + p.b
    for iy, y in enumerate(coords):
        for ix, x in enumerate(coords):
            d1, d2 = math.hypot(x, y), math.hypot(x - p.L, y - p.h)
            if lo_r <= d1 <= hi_r and lo_r <= d2 <= hi_r:
                lens += 1
                in_lens.add((iy, ix))
            q = fw.model.ik_body(np.array([x, y]), elbow=elbow)
            if not np.all(np.isfinite(q)):
                continue
            leaf = int(fw.locate(q[None, :])[0])
            label, code = int(fw.label[leaf]), int(fw.binding[leaf])
            if label == FEASIBLE:
                category[(iy, ix)] = "free"
            elif label == INFEASIBLE and code != BIND_KINEMATIC:
                name = binding_name(fw.model, code) or "unattributed"
                names[name] = names.get(name, 0.0) + cell
                category[(iy, ix)] = "obstacle"
            elif label != INFEASIBLE:
                category[(iy, ix)] = "mixed"
    if connectivity == 1:
        steps = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    else:
        steps = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]
    min_area = (default_min_component_area(p) if min_component_area is None
                else float(min_component_area))
    seen: set[tuple[int, int]] = set()
    components, small, best = 0, 0, 0.0
    for start, cat in sorted(category.items()):
        if cat != "free" or start in seen:
            continue
        seen.add(start)
        todo = deque([start])
        ys = []
        while todo:
            iy, ix = todo.popleft()
            ys.append(coords[iy])
            for dy, dx in steps:
                nb = (iy + dy, ix + dx)
                if nb not in seen and category.get(nb) == "free":
                    seen.add(nb)
                    todo.append(nb)
        best = max(best, max(ys) - min(ys))
        if len(ys) * cell >= min_area:
            components += 1
        else:
            small += 1
    n_free = sum(1 for c in category.values() if c == "free")
    feasible, reachable = n_free * cell, lens * cell
    return DesignMeasures(
        feasible_area=feasible,
        reachable_area=reachable,
        feasible_fraction=feasible / reachable if reachable > 0 else 0.0,
        unresolved_area=sum(1 for c in category.values() if c == "mixed") * cell,
        unresolved_lens_area=sum(1 for k, c in category.items()
                                 if c == "mixed" and k in in_lens) * cell,
        obstacles=names,
        components=components,
        small_components=small,
        vertical_reach=best,
        resolution=res,
        elbow=elbow,
    )


# --------------------------------------------------------------------------- obstacle regions
@dataclass(frozen=True)
class ObstacleRegion:
    """One connected constraint obstacle in body space.

    Attributes
    ----------
    binding: the binding constraint covering most of its area (e.g. ``actuator_1``).
    area: its area (m^2).
    centroid: mean body position of its cells (m, stance frame).
    anchor: the region's cell nearest the centroid (m): a label point inside it.
    """

    binding: str
    area: float
    centroid: tuple[float, float]
    anchor: tuple[float, float]


def obstacle_regions(fw: ForceWorkspace, bm: BodyMap,
                     connectivity: int = 1) -> list[ObstacleRegion]:
    """Connected obstacle regions of one binding constraint each, largest first.

    Cells are first grouped by the binding constraint of their leaf, then split into
    connected regions, so two obstacles of different constraints that touch (at small
    torque limits obstacle B meets A and C) stay two regions: the paper's A, B and C.
    """
    obst = bm.category == OBSTACLE
    if not obst.any():
        return []
    X, Y = np.meshgrid(bm.x, bm.y)
    names = leaf_binding_names(fw)
    cell_names = np.full(bm.category.shape, "", dtype=object)
    cell_names[obst] = [n or "unattributed" for n in names[bm.leaf[obst]]]
    structure = _structure(connectivity)
    cell = bm.resolution**2
    out = []
    for name in sorted(set(cell_names[obst])):
        labels, n = scipy.ndimage.label(cell_names == name, structure=structure)
        for k in range(1, n + 1):
            m = labels == k
            xs, ys = X[m], Y[m]
            cx, cy = float(xs.mean()), float(ys.mean())
            j = int(np.argmin((xs - cx) ** 2 + (ys - cy) ** 2))
            out.append(ObstacleRegion(str(name), float(m.sum()) * cell, (cx, cy),
                                      (float(xs[j]), float(ys[j]))))
    return sorted(out, key=lambda r: -r.area)
