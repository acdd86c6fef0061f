"""The stance graph of a climb through holds: stances, their components, transfers.

Stances. A stance id is ``(i_left, i_right, pose)``: the hold under the left-wall limb,
the hold under the right-wall limb (indices into a
:class:`~fws_planner.planning.holds.HoldSet`) and the pose P of the right limb. Its model
is the two-limb climber with h = y_right - y_left and the holds' coefficients (so the FW
cache shares one FW between stances with equal h, mu_left, mu_right and P: translation
invariance, design note section 6). The three limbs are identical, so which limb stands
where is bookkeeping done when a route is turned into a plan.

Raster. Transfer regions are sets of points of one body-space raster in ``world``, and
each stance has a *record* of its pointwise q and d* there, shared by translated stances
(:mod:`~fws_planner.planning.stance_raster`).

Nodes. Before its FW is built a stance is one *relaxed* node ``(sid, -1)`` whose members
are the raster points with d* > 0 pointwise; once *refined* (FW built) it is one node
``(sid, c)`` per connected component c of its feasible cells, whose members are the
raster points in feasible cells of c. Every configuration of a feasible cell has d* > 0
(the interval cell test), so refined members are relaxed members too: the relaxed graph
over-approximates the refined one, which is what makes a search on it a proof.

Edges. A step from a node to a stance that shares one hold with it places the free limb
on the other hold: its region is the set of raster points that are members of the node
(with the current chart's branch) and members of a node of the next stance (with either
branch of a new left limb, the same branch when the left limb stays); one edge per node
of the next stance whose region is not empty, at the point of the region with the largest
min(d* now, d* next). An edge is *exact* when both ends are refined.
:func:`transfer_edges_reference` recomputes an edge point by point, the slow reference.

Example (not run: it builds FWs)::

    graph = StanceGraph(ClimberParams.from_name("table3"), holds, depth=6)
    graph.refine((0, 3, 1))
    edges = graph.edges(graph.nodes_of((0, 3, 1))[0])
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fws_planner.core import margin
from fws_planner.core.climber import PlanarClimber
from fws_planner.exceptions import ParameterError
from fws_planner.planning.cache import FwCache
from fws_planner.planning.cells import planner_cells
from fws_planner.planning.graph import components
from fws_planner.planning.planner import attach
from fws_planner.planning.stance import Stance
from fws_planner.planning.stance_raster import Raster, Record, component_labels, pointwise_record

if TYPE_CHECKING:
    from fws_planner.core.params import ClimberParams
    from fws_planner.core.tree import ForceWorkspace
    from fws_planner.planning.holds import HoldSet

#: Largest raster (points x branches) of one stance record (bounds the resolution).
MAX_RASTER = 400_000
#: Most stances (hold pairs within reach, times the two poses) a hold set may give.
MAX_STANCES = 200_000
#: Poses of a right limb newly placed.
POSES = (1, 2)

StanceId = tuple[int, int, int]
Node = tuple[StanceId, int]


@dataclass(frozen=True)
class Edge:
    """A transfer from node ``source`` to node ``target`` at raster point (row, col).

    Attributes
    ----------
    source, target : node
        ``(stance id, component)``; component -1 for a relaxed node.
    d : float
        min(d* now, d* next) at the transfer point (N).
    row, col : int
        World row and column of the transfer point.
    e_from, e_to : int
        Left-limb branch (0 down, 1 up) in the source and target charts.
    exact : bool
        Both ends refined (the edge exists as computed); else an over-estimate.
    """

    source: Node
    target: Node
    d: float
    row: int
    col: int
    e_from: int
    e_to: int
    exact: bool


def stance_params(params: ClimberParams, holds: HoldSet, sid: StanceId) -> ClimberParams:
    """The robot parameters of stance ``sid``: h and both coefficients from its holds, the
    obstacles in its frame (:meth:`~fws_planner.planning.stance.Stance.params_for`)."""
    il, ir, pose = sid
    stance = Stance("left", "right", float(holds.y[il]), float(holds.y[ir]), pose,
                    float(holds.mu[il]), float(holds.mu[ir]))
    return stance.params_for(params)


@dataclass(frozen=True)
class _Members:
    """A node's record points: rows (local), columns, branches and d* (N)."""

    r: np.ndarray
    c: np.ndarray
    e: np.ndarray
    d: np.ndarray


class StanceGraph:
    """The stance graph of a climb through ``holds``, built lazily.

    Parameters
    ----------
    params : ClimberParams
        The climber (its h and coefficients are replaced per stance).
    holds : HoldSet
        The holds.
    depth : int
        Tree depth of every stance's FW.
    cache : FwCache, optional
        Where FWs come from (a private one if None); records and translated edges are kept
        with it, so a second climb over the same cache recomputes little.
    resolution : float
        Raster row spacing and about the column spacing (m).

    Raises
    ------
    ParameterError
        If the raster of one stance would exceed :data:`MAX_RASTER` points, or the holds
        give more than :data:`MAX_STANCES` stances (checked before any work).

    Attributes
    ----------
    rise : float
        The best single rise (m): the largest |h| of a stance with a point of d* > 0 on
        the raster (no transfer raises the higher contact by more).
    """

    def __init__(self, params: ClimberParams, holds: HoldSet, depth: int,
                 cache: FwCache | None = None, resolution: float = 0.02) -> None:
        self.params = params
        self.holds = holds
        self.depth = int(depth)
        self.cache = cache if cache is not None else FwCache(capacity=64)
        self.raster = Raster(params.L, float(resolution), params.a + params.b)
        if self.raster.size() > MAX_RASTER:
            raise ParameterError("resolution", resolution,
                                 f"gives {self.raster.size()} raster points per stance, more "
                                 f"than the limit of {MAX_RASTER}")
        self.h_max = math.sqrt(max(0.0, (2 * self.raster.reach) ** 2 - params.L ** 2))
        self.n_stances = len(POSES) * len(self._pairs())
        if self.n_stances > MAX_STANCES:
            raise ParameterError("holds", len(holds), f"give {self.n_stances} stances within "
                                 f"reach, more than the limit of {MAX_STANCES}")
        self._memo = self.cache.memo  # records and translated edges, kept with the cache
        self._params_key = params.key()
        self._models: dict[StanceId, PlanarClimber] = {}
        self._records: dict[StanceId, tuple[int, float, str, Record]] = {}
        self._labels: dict[StanceId, np.ndarray] = {}
        self._members: dict[Node, _Members] = {}
        self._tops: dict[Node, float] = {}
        self.fws: dict[StanceId, ForceWorkspace] = {}
        self._edges: dict[tuple[Node, StanceId], list[Edge]] = {}
        self._node_edges: dict[Node, list[Edge]] = {}
        self._into: dict[StanceId, set[Node]] = {}
        self.counts = {"records_computed": 0, "edges_evaluated": 0, "edges_translated": 0}
        self.rise = self._rise()

    # ----------------------------------------------------------------- stances
    def _pairs(self) -> list[tuple[float, int, int]]:
        """(|h|, left hold, right hold) of every hold pair within reach, |h| descending."""
        il, ir = self.holds.indices("left"), self.holds.indices("right")
        out = []
        for i in il:  # one row at a time: O(n) memory for up to MAX_HOLDS holds
            gap = np.abs(self.holds.y[ir] - self.holds.y[i])
            ok = gap <= self.h_max + 1e-12
            out += [(float(g), int(i), int(j)) for g, j in zip(gap[ok], ir[ok])]
        out.sort(reverse=True)
        return out

    def _rise(self) -> float:
        """Largest |h| of a stance with a positive record (records from the largest |h|
        down until the first such stance: those of infeasible stances are cheap)."""
        for gap, i, j in self._pairs():
            if any(self.record((i, j, p))[3].feasible for p in POSES):
                return gap
        return 0.0

    def all_stances(self) -> list[StanceId]:
        """Every stance within reach (for references and small hold sets)."""
        return sorted((i, j, p) for _g, i, j in self._pairs() for p in POSES)

    def model(self, sid: StanceId) -> PlanarClimber:
        """The two-limb model of stance ``sid`` in its own frame."""
        got = self._models.get(sid)
        if got is None:
            got = PlanarClimber(stance_params(self.params, self.holds, sid), pose=sid[2])
            self._models[sid] = got
        return got

    def y_left(self, sid: StanceId) -> float:
        return float(self.holds.y[sid[0]])

    def record(self, sid: StanceId) -> tuple[int, float, str, Record]:
        """(base row, fraction, model key, record) of stance ``sid``, made on first use."""
        got = self._records.get(sid)
        if got is None:
            base, frac = self.raster.base(self.y_left(sid))
            shape = self._shape(sid)
            mkey = self._memo.get(shape)
            if mkey is None:
                mkey = self._memo.put(shape, self.model(sid).key())
            key = ("record", mkey, frac, self.raster)
            rec = self._memo.get(key)
            if rec is None:
                rec = self._memo.put(key, pointwise_record(self.model(sid), self.raster, frac))
                self.counts["records_computed"] += 1
            got = self._records[sid] = (base, frac, mkey, rec)
        return got

    def known(self, sid: StanceId) -> bool | None:
        """Whether stance ``sid`` has a point of d* > 0, or None if its record is still to
        be computed (neither this graph nor the cache has it)."""
        got = self._records.get(sid)
        if got is None:
            frac = self.raster.base(self.y_left(sid))[1]
            mkey = self._memo.get(self._shape(sid))
            if mkey is None or ("record", mkey, frac, self.raster) not in self._memo:
                return None
            got = self.record(sid)
        return got[3].feasible

    def _shape(self, sid: StanceId) -> tuple:
        il, ir, pose = sid
        # the obstacles the stance's limbs can reach, in its own frame (none: shared by
        # every stance of this shape)
        world = self.model(sid).params.obstacles if self.params.obstacles else ()
        return ("model", self._params_key, round(float(self.holds.y[ir] - self.holds.y[il]), 9),
                float(self.holds.mu[il]), float(self.holds.mu[ir]), pose, world)

    def refined(self, sid: StanceId) -> bool:
        return sid in self._labels

    def refine(self, sid: StanceId) -> ForceWorkspace:
        """Build (or fetch) the FW of ``sid`` and split it into its components."""
        if sid in self.fws:
            return self.fws[sid]
        fw = self.cache.get_or_build(self.model(sid), self.depth)[0]
        _base, frac, _mkey, rec = self.record(sid)
        labels = fw.derived("hold_labels", lambda _fw: {})
        key = (frac, self.raster)
        lab = labels.get(key)
        if lab is None:
            lab = labels[key] = component_labels(fw, rec)
        self.fws[sid] = fw
        self._labels[sid] = lab
        self._members.pop((sid, -1), None)
        self._tops.pop((sid, -1), None)
        for key_ in [k for k in self._edges if k[1] == sid or k[0][0] == sid]:
            del self._edges[key_]
        for node in self._into.pop(sid, ()):  # their edges into sid are now exact
            self._node_edges.pop(node, None)
        self._node_edges.pop((sid, -1), None)
        return fw

    def labels(self, sid: StanceId) -> np.ndarray:
        """Component labels of the record points: the components if refined, else 0 where
        d* > 0 pointwise (one relaxed node), -1 elsewhere."""
        lab = self._labels.get(sid)
        if lab is None:
            lab = np.where(np.isfinite(self.record(sid)[3].d), 0, -1)
        return lab

    def nodes_of(self, sid: StanceId) -> list[Node]:
        """The nodes of stance ``sid`` (one per component once refined)."""
        lab = self.labels(sid)
        if not self.refined(sid):
            return [(sid, -1)] if (lab >= 0).any() else []
        return [(sid, int(c)) for c in np.unique(lab[lab >= 0])]

    def members(self, node: Node) -> np.ndarray:
        """(R, nx, 2) bool: the record points of ``node``."""
        sid, c = node
        lab = self.labels(sid)
        return (lab >= 0) if c < 0 else (lab == c)

    def _member_list(self, node: Node) -> _Members:
        got = self._members.get(node)
        if got is None:
            r, c, e = np.nonzero(self.members(node))
            d = self.record(node[0])[3].d[r, c, e]
            got = self._members[node] = _Members(r, c, e, d)
        return got

    def rows(self, sid: StanceId) -> np.ndarray:
        """World rows of the record of ``sid``."""
        base = self.record(sid)[0]
        return np.arange(base - self.raster.K, base + self.raster.K + 1)

    def top(self, node: Node) -> float:
        """Highest member body height (m, ``world``), -inf without members."""
        got = self._tops.get(node)
        if got is None:
            m = self._member_list(node)
            got = -math.inf if m.r.size == 0 else float(
                self.raster.row_y(self.record(node[0])[0] - self.raster.K + m.r.max()))
            self._tops[node] = got
        return got

    def point(self, node: Node, lowest: float, highest: float = math.inf
              ) -> tuple[int, int, int] | None:
        """(row, col, branch) of the member with the largest d* among those with body
        height in [lowest, highest] (m), or None."""
        m = self._member_list(node)
        rows = self.record(node[0])[0] - self.raster.K + m.r
        y = self.raster.row_y(rows)
        ok = np.nonzero((y >= lowest) & (y <= highest))[0]
        if ok.size == 0:
            return None
        k = ok[int(np.argmax(m.d[ok]))]
        return int(rows[k]), int(m.c[k]), int(m.e[k])

    def reaches(self, node: Node, xy: tuple[float, float], elbow: int,
                tolerance: float = 0.0) -> bool:
        """Whether the climb can end at body position ``xy`` (m, ``world``, left-limb
        branch ``elbow``: 0 down, 1 up) in ``node``: the configuration is in a feasible
        cell of the node's component or joins one by a checked straight move (relaxed: it
        is feasible pointwise), or a member lies within ``tolerance`` (m) of ``xy``."""
        sid, comp = node
        model = self.model(sid)
        local = np.array([xy[0], xy[1] - self.y_left(sid)])
        q = np.asarray(model.ik_body(local, elbow=("down", "up")[elbow]), dtype=float)
        if bool(np.all(np.isfinite(q))) and bool(margin.feasible(model, q[None])[0]):
            if comp < 0:
                return True
            fw = self.fws[sid]
            if attach(fw, planner_cells(fw), q, components(fw), allowed=comp) is not None:
                return True
        if tolerance > 0:
            m = self._member_list(node)
            rows = self.record(sid)[0] - self.raster.K + m.r
            dist = np.hypot(self.raster.xs[m.c] - xy[0], self.raster.row_y(rows) - xy[1])
            return bool((dist <= tolerance).any())
        return False

    def body(self, row: int, col: int) -> np.ndarray:
        """World body position (m) of raster point (row, col)."""
        return np.array([float(self.raster.xs[col]), (row + 0.5) * self.raster.res])

    def q_at(self, sid: StanceId, row: int, col: int, branch: int) -> np.ndarray:
        """q (rad) of stance ``sid`` at a raster point, left-limb ``branch``."""
        base, _f, _k, rec = self.record(sid)
        return np.array(rec.q[row - base + self.raster.K, col, branch], dtype=float)

    def d_at(self, sid: StanceId, row: int, col: int, branch: int) -> float:
        """Pointwise d* (N) of stance ``sid`` at a raster point."""
        base, _f, _k, rec = self.record(sid)
        return float(rec.d[row - base + self.raster.K, col, branch])

    # ----------------------------------------------------------------- steps
    def neighbours(self, node: Node, feasible: bool = True) -> list[StanceId]:
        """Stances one step from ``node``: the free limb on another hold of either wall,
        within reach of a member and of the hold that stays (with ``feasible``, only those
        with a point of d* > 0)."""
        sid = node[0]
        il, ir, pose = sid
        m = self._member_list(node)
        if m.r.size == 0:
            return []
        base = self.record(sid)[0] - self.raster.K
        lo = float(self.raster.row_y(base + m.r.min())) - self.raster.reach
        hi = float(self.raster.row_y(base + m.r.max())) + self.raster.reach
        out: list[StanceId] = []
        for wall, stay in (("left", ir), ("right", il)):
            idx = self.holds.indices(wall)
            y = self.holds.y[idx]
            ok = (y >= lo) & (y <= hi) & (np.abs(y - self.holds.y[stay]) <= self.h_max + 1e-12)
            for j in idx[ok]:
                j = int(j)
                if wall == "left" and j != il:
                    out.append((j, ir, pose))
                elif wall == "right" and j != ir:
                    out += [(il, j, p) for p in POSES]
        return [t for t in out if self.record(t)[3].feasible] if feasible else out

    def edges(self, node: Node) -> list[Edge]:
        """Every transfer out of ``node`` (memoised until an end is refined)."""
        out = self._node_edges.get(node)
        if out is None:
            out = []
            for t in self.neighbours(node):
                out += self.edges_to(node, t)
                self._into.setdefault(t, set()).add(node)
            self._node_edges[node] = out
        return out

    def edges_to(self, node: Node, t: StanceId) -> list[Edge]:
        """The transfers from ``node`` to the nodes of stance ``t``."""
        key = (node, t)
        got = self._edges.get(key)
        if got is None:
            got = self._edges[key] = self._transfer_edges(node, t)
        return got

    def region(self, node: Node, target: Node) -> np.ndarray:
        """(k, 2) body positions (m, ``world``) of the transfer region from ``node`` to
        ``target``."""
        r, c, _ea, _eb, _s, _lab, lo = self._valid(node, target[0], target[1])
        keep = np.unique(np.stack([r, c], axis=-1), axis=0).reshape(-1, 2)
        return np.stack([self.raster.xs[keep[:, 1]], self.raster.row_y(keep[:, 0] + lo)],
                        axis=-1)

    def _valid(self, node: Node, t: StanceId, only: int | None = None):
        """Member points of ``node`` with a member of stance ``t`` at the same place: their
        rows (relative to the first row of ``node``'s record), columns, branches, scores
        and labels in ``t``, and that first world row."""
        sa = node[0]
        base_a, _fa, _ka, _ra = self.record(sa)
        base_b, _fb, _kb, rec_b = self.record(t)
        m = self._member_list(node)
        K = self.raster.K
        rb = m.r - (base_b - base_a)
        inside = (rb >= 0) & (rb < 2 * K + 1)
        lab = self.labels(t)
        if sa[0] == t[0]:  # the left limb stays: the same branch
            e_b = m.e[inside][:, None]
        else:
            e_b = np.broadcast_to(np.array([[0, 1]]), (int(inside.sum()), 2))
        idx = np.nonzero(inside)[0][:, None]
        idx = np.broadcast_to(idx, e_b.shape)
        r_b = rb[idx]
        lb = lab[r_b, m.c[idx], e_b]
        ok = lb >= 0 if only is None or only < 0 else lb == only
        i, eb = idx[ok], e_b[ok]
        score = np.minimum(m.d[i], rec_b.d[rb[i], m.c[i], eb])
        return m.r[i], m.c[i], m.e[i], eb, score, lb[ok], base_a - K

    def _transfer_edges(self, node: Node, t: StanceId) -> list[Edge]:
        sa = node[0]
        refined_t = self.refined(t)
        base_a, fa, ka, _ra = self.record(sa)
        base_b, fb, kb, _rb = self.record(t)
        key = ("edges", self.depth, ka, fa, node[1], kb, fb, base_b - base_a, sa[0] == t[0],
               refined_t, self.raster)
        rel = self._memo.get(key)
        if rel is None:
            self.counts["edges_evaluated"] += 1
            rel = self._memo.put(key, self._relative_edges(node, t))
        else:
            self.counts["edges_translated"] += 1
        lo = base_a - self.raster.K
        exact = self.refined(sa) and refined_t
        return [Edge(node, (t, lab if refined_t else -1), d, lo + r, c, ea, eb, exact)
                for lab, d, r, c, ea, eb in rel]

    def _relative_edges(self, node: Node, t: StanceId) -> list[tuple]:
        """Edges as (label, d, row from the node's first row, col, e_from, e_to)."""
        r, c, ea, eb, score, lab, _lo = self._valid(node, t)
        if r.size == 0:
            return []
        order = np.lexsort((-score, lab))                 # best first within each label
        first = order[np.r_[True, lab[order][1:] != lab[order][:-1]]]
        return [(int(lab[i]), float(score[i]), int(r[i]), int(c[i]), int(ea[i]), int(eb[i]))
                for i in first]

    def stats(self) -> dict[str, Any]:
        """Sizes of the graph as explored so far."""
        nodes = sum(len(self.nodes_of(s)) for s in self._labels)
        return {"stances": self.n_stances, "stances_touched": len(self._records),
                "stances_refined": len(self._labels), "refined_nodes": nodes,
                "distinct_fws": len({id(f) for f in self.fws.values()}), **self.counts}


def transfer_edges_reference(graph: StanceGraph, node: Node, t: StanceId) -> dict[Node, float]:
    """The slow reference of :meth:`StanceGraph.edges` from ``node`` to stance ``t``: every
    raster point and branch pair in plain Python, q by fresh inverse kinematics, d* by
    :func:`fws_planner.core.margin.evaluate` one point at a time, components by
    ``fw.locate`` (refined ends) and the best min(d*) per target node.

    Returns
    -------
    dict
        Target node -> the largest min(d*) (N) over its region.
    """
    raster = graph.raster
    sa = node[0]
    models = {s: graph.model(s) for s in (sa, t)}
    elbows = ("down", "up")

    def member(s: StanceId, c: int, x: float, y: float, e: int) -> tuple[int, float] | None:
        m = models[s]
        q = m.ik_body(np.array([x, y - graph.y_left(s)]), elbow=elbows[e])
        if not np.all(np.isfinite(q)) or not bool(margin.admissible(m, q)):
            return None
        d = float(margin.evaluate(m, q).d_star)
        if not d > 0:
            return None
        if not graph.refined(s):
            return (-1, d) if c < 0 else None
        fw = graph.fws[s]
        leaf = int(fw.locate(q[None])[0])
        if not planner_cells(fw).feasible[leaf]:
            return None
        comp = int(components(fw)[leaf])
        return (comp, d) if c < 0 or comp == c else None

    best: dict[Node, float] = {}
    rows = sorted(set(graph.rows(sa).tolist()) & set(graph.rows(t).tolist()))
    for row in rows:
        y = float(raster.row_y(row))
        for x in raster.xs:
            for e_a in (0, 1):
                here = member(sa, node[1], float(x), y, e_a)
                if here is None:
                    continue
                for e_b in ((e_a,) if sa[0] == t[0] else (0, 1)):
                    there = member(t, -1, float(x), y, e_b)
                    if there is None:
                        continue
                    target = (t, there[0] if graph.refined(t) else -1)
                    best[target] = max(best.get(target, -math.inf), min(here[1], there[1]))
    return best
