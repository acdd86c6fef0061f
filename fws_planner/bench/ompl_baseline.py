"""The OMPL baseline of the planning benchmark: one RRTConnect query in SO2 x ... x SO2.

OMPL is optional and imported only when a query runs (:func:`ompl_available` says
whether it can).
"""

from __future__ import annotations

import importlib
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from fws_planner.core import margin
from fws_planner.core.angles import wrap_into

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber

_OMPL_SEEDED = False


def ompl_available() -> bool:
    """Whether ``ompl.base`` and ``ompl.geometric`` can be imported."""
    try:
        importlib.import_module("ompl.base")
        importlib.import_module("ompl.geometric")
    except ImportError:
        return False
    return True


def _seed_once(seed: int) -> None:
    """OMPL's global RNG is seeded once per process (and its log quietened)."""
    from ompl import util as ou

    global _OMPL_SEEDED
    if not _OMPL_SEEDED:
        ou.setLogLevel(ou.LOG_ERROR)
        ou.RNG.setSeed(int(seed))
        _OMPL_SEEDED = True


def ompl_rrtconnect(model: PlanarClimber, start: np.ndarray, goal: np.ndarray, resolution: float,
                    time_limit: float, seed: int) -> tuple[bool, str, float, np.ndarray]:
    """One OMPL RRTConnect query in SO2 x SO2 (one SO2 per periodic axis).

    Validity: :func:`margin.feasible` (reach, joint ranges, d* > 0) at the state; motion
    checking: OMPL's discrete motion validator at ``resolution``.

    Parameters
    ----------
    model : PlanarClimber
        The model; every axis must be periodic.
    start, goal : numpy.ndarray
        (n,) configurations (rad).
    resolution : float
        Motion-check spacing (rad; the FW's finest cell side).
    time_limit : float
        OMPL time limit (s).
    seed : int
        Seed of OMPL's RNG (used by the first query of the process only).

    Returns
    -------
    tuple
        (exact solution found, OMPL's status text, seconds of solve (s), waypoints (k, n)
        in rad, each in [-pi, pi); (0, n) without an exact solution).
    """
    from ompl import base as ob
    from ompl import geometric as og

    _seed_once(seed)
    if not all(model.periodic):
        raise NotImplementedError("this benchmark's OMPL space assumes periodic axes")
    space = ob.CompoundStateSpace()
    for _ in range(model.dim):
        space.addSubspace(ob.SO2StateSpace(), 1.0)
    # compound distance = sum of the SO2 distances, so this fraction of the extent is a
    # motion step of at most `resolution` on each axis
    space.setLongestValidSegmentFraction(resolution / space.getMaximumExtent())
    ss = og.SimpleSetup(space)

    def valid(state: Any) -> bool:  # an ompl.base compound state of SO2 states
        q = wrap_into(model, np.array([state[j].value for j in range(model.dim)]))
        return bool(margin.feasible(model, q))

    ss.setStateValidityChecker(valid)
    s = space.allocState()
    g = space.allocState()
    for j in range(model.dim):
        s[j].value = float(start[j])
        g[j].value = float(goal[j])
    ss.setStartAndGoalStates(s, g)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    t0 = time.perf_counter()
    status = ss.solve(float(time_limit))
    sec = time.perf_counter() - t0
    exact = status.getStatus() == ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION
    path = np.zeros((0, model.dim))
    if exact:
        states = ss.getSolutionPath().getStates()
        path = np.array([[st[j].value for j in range(model.dim)] for st in states])
    return bool(exact), status.asString(), sec, path
