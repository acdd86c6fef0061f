"""The node's independent geometric re-check of every plan it sends.

The planner and :func:`~fws_planner.planning.planner.verify_path` test the chain against
the walls, the obstacles and the other limb with :func:`fws_planner.core.chain_geometry.binding`
(vectorised, on the obstacles each stance keeps); before a plan leaves, the node checks
it again by the slow, independent route
:func:`~fws_planner.core.chain_geometry.binding_reference` (shapely distances between the
links C_L J1, J1 X2, X2 J3, J3 C_R and each polygon, in plain Python), at every waypoint
and at the middle of every segment between two, against every obstacle of the world
moved into the stance's frame (:func:`reference_params`: not only those the stance's FW
was built with). A configuration whose chain touches a wall, an obstacle or, with
``limbs_share_plane``, the other limb fails the plan.

Example
-------
>>> import numpy as np
>>> from fws_planner.core.climber import PlanarClimber
>>> from fws_planner.core.params import ClimberParams
>>> model = PlanarClimber(ClimberParams.from_name("table1"))
>>> q = model.ik_body(np.array([[0.2, 0.15]]), elbow="down")
>>> first_clash(model, model.params, q) is None
True
>>> samples(np.array([[3.1, 0.0], [-3.1, 0.2]])).round(4).tolist()
[[3.1, 0.0], [-3.1416, 0.1], [-3.1, 0.2]]
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from fws_planner.core.angles import wrapped_difference
from fws_planner.core.chain_geometry import binding_reference
from fws_planner.core.obstacles import shifted
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import BIND_NONE, BIND_OBSTACLE
from fws_planner.core.tree import binding_name
from fws_planner.planning.stance import Stance


def reference_params(world: ClimberParams, stance: Stance, model: Any) -> ClimberParams:
    """``model``'s parameters (its h, load, coefficients, walls, link radius) with every
    obstacle of ``world`` (the walls' frame, m) moved into the frame of ``stance`` (left
    contact at the origin)."""
    return replace(model.params, obstacles=shifted(world.obstacles, stance.y_left))


def samples(qs: np.ndarray) -> np.ndarray:
    """The configurations (rad) the re-check visits: each waypoint of ``qs`` (k, 2) and
    the middle of each segment between two (the shorter way round each angle), in path
    order, (2k - 1, 2)."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    if len(qs) < 2:
        return qs
    mids = qs[:-1] + 0.5 * wrapped_difference(qs[1:], qs[:-1])
    mids = (mids + np.pi) % (2 * np.pi) - np.pi
    out = np.empty((2 * len(qs) - 1, qs.shape[1]))
    out[0::2], out[1::2] = qs, mids
    return out


def near_chains(params: ClimberParams, chains: np.ndarray) -> ClimberParams:
    """``params`` with only the obstacles whose bounding box comes within
    ``link_radius`` of the bounding box of every chain (C_L, C_R and the points ``chains``
    (N, 3, 2) J1, X2, J3, m): the links are segments between those points, so no other
    obstacle can touch them (the indices of the obstacles kept change; their names not).
    """
    pts = chains.reshape(-1, 2)
    pts = np.vstack([pts[np.isfinite(pts).all(axis=1)], [[0.0, 0.0], [params.L, params.h]]])
    r = params.link_radius
    lo, hi = pts.min(axis=0) - r, pts.max(axis=0) + r
    keep = tuple(o for o in params.obstacles
                 if not (o.bounds[0] > hi[0] or o.bounds[2] < lo[0]
                         or o.bounds[1] > hi[1] or o.bounds[3] < lo[1]))
    return params if len(keep) == len(params.obstacles) else replace(params, obstacles=keep)


def first_clash(model: Any, params: ClimberParams, qs: np.ndarray
                ) -> tuple[int, str, np.ndarray] | None:
    """The first configuration of :func:`samples` of ``qs`` (rad) whose chain, by
    :func:`~fws_planner.core.chain_geometry.binding_reference` with ``params``, touches a
    wall, an obstacle or the other limb (or is out of reach): its index among the samples,
    what it touches (``wall_left``, ``wall_right``, ``obstacle 'name'``,
    ``limb_contact``, ``no chain (out of reach)``) and its points (3, 2) J1, X2, J3 (m,
    stance frame); None when every sample is clear."""
    chains = np.stack([np.stack(v, axis=-1) for v in model.points(samples(qs))], axis=1)
    params = near_chains(params, chains)
    for i, pts in enumerate(chains):  # (3, 2): J1, X2, J3
        if not np.isfinite(pts).all():
            return i, "no chain (out of reach)", pts
        code = binding_reference(pts[0], pts[1], pts[2], params)
        if code != BIND_NONE:
            if code <= BIND_OBSTACLE:
                k = BIND_OBSTACLE - int(code)
                what = f"obstacle {params.obstacles[k].name!r}"
            else:
                what = str(binding_name(model, int(code)))
            return i, what, pts
    return None


def clash_text(clash: tuple[int, str, np.ndarray], n: int) -> str:
    """A failed re-check for a refusal line (``n``: the plan's waypoints)."""
    i, what, pts = clash
    where = f"waypoint {i // 2}" if i % 2 == 0 else f"the middle of segment {i // 2}"
    j1, x2, j3 = (f"({p[0]:.4f}, {p[1]:.4f})" for p in pts)
    return (f"{where} of {n} touches {what} (J1 {j1}, X2 {x2}, J3 {j3} m in the stance "
            "frame, by the shapely route)")
