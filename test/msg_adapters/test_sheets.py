"""Maps that agree with plans (issue 11, item 3), at the library level (no DDS).

The node's body-space maps are one raster per sheet of the left limb
(:func:`fws_planner.ros.worker.sheet_grids`); :func:`~fws_planner.ros.worker.sheet_of` says
which sheet a configuration is on. A plan's body path, point by point, must lie in free
cells of the sheet it is on, for plans nobody picked: random start/goal pairs, uniform in
random feasible leaves, on both sheets, under the three weights, in several stances.
"""

from __future__ import annotations

import numpy as np
import pytest

from fws_planner.core import margin
from fws_planner.core.bodyspace import FREE, body_map
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import FwsError
from fws_planner.planning import planner
from fws_planner.planning.gait import left_elbow_up
from fws_planner.planning.stance import Stance
from fws_planner.ros.settings import default_values, settings_from
from fws_planner.ros.worker import Job, build_active, make_cache, sheet_grids, sheet_of, sheets_of
from msg_adapters.grid import SHEETS, occupancy_from_body_map

#: (parameters, pose, depth, height of the left contact (m)) of the FWs tried.
CASES = [("table1", 1, 6, 0.0), ("table1", 2, 6, 0.45), ("table2", 1, 6, -0.2)]
PLANS = 24  # per case and weight
WEIGHTS = ("margin", "distance", "bottleneck")


def _fw(name: str, pose: int, depth: int):
    return build_force_workspace(PlanarClimber(ClimberParams.from_name(name), pose=pose),
                                 depth=depth)


@pytest.fixture(scope="module", params=CASES, ids=[f"{c[0]}-P{c[1]}" for c in CASES])
def case(request):
    name, pose, depth, y0 = request.param
    fw = _fw(name, pose, depth)
    res = 0.005 * fw.model.params.L / 0.304
    return fw, res, y0, sheet_grids(fw, res, y_offset=y0)


def random_plans(fw, y0: float, weight: str, n: int, seed: int):
    """``n`` plans between random configurations of random feasible leaves (pairs the
    planner refuses, unconnected ones, are skipped), and how many pairs were drawn."""
    rng = np.random.default_rng(seed)
    feas = np.nonzero(fw.label == FEASIBLE)[0]
    out, tried = [], 0
    while len(out) < n:
        tried += 1
        assert tried < 20 * n, "test premise: most random pairs are connected"
        a, b = (fw.lo[i] + rng.random(2) * (fw.hi[i] - fw.lo[i]) for i in rng.choice(feas, 2))
        try:
            out.append(planner.plan(fw, a, b, weight=weight, y_offset=y0))
        except FwsError:
            continue
    return out, tried


def off_free(grids, path) -> int:
    """Points of ``path`` not in a free cell of the sheet they are on."""
    return sum(grids[sheet_of(w.q)].value_at(*w.body) != 0 for w in path.waypoints)


@pytest.mark.parametrize("weight", WEIGHTS)
def test_body_paths_lie_in_free_cells_of_their_sheets(case, weight):
    fw, _res, y0, grids = case
    plans, _ = random_plans(fw, y0, weight, PLANS, seed=WEIGHTS.index(weight))
    sheets = {s for p in plans for s in sheets_of(p.qs)}
    assert sheets == set(SHEETS), "test premise: the plans use both sheets"
    assert sum(len(p.waypoints) for p in plans) > 10 * PLANS
    bad = [(k, off_free(grids, p)) for k, p in enumerate(plans)]
    assert all(n == 0 for _, n in bad), bad


def test_the_check_can_fail_on_a_raster_of_cell_centres():
    """The same plans checked on rasters labelled by their cell centres only (the old map,
    and the old map of each sheet): many leave free cells, so the check above is not
    vacuous."""
    fw = _fw("table1", 1, 6)
    plans, _ = random_plans(fw, 0.0, "margin", PLANS, seed=5)
    centres = {s: occupancy_from_body_map(body_map(fw, 0.005, e))
               for s, e in zip(SHEETS, ("down", "up"))}
    one_sheet = {s: centres[SHEETS[0]] for s in SHEETS}
    crossing_one = sum(off_free(one_sheet, p) > 0 for p in plans)
    crossing_centres = sum(off_free(centres, p) > 0 for p in plans)
    assert crossing_one >= crossing_centres > PLANS // 4, (crossing_one, crossing_centres)
    assert sum(off_free(sheet_grids(fw, 0.005), p) > 0 for p in plans) == 0


def test_sheet_grids_only_add_free_cells_next_to_feasible_ones(case):
    fw, res, y0, grids = case
    for sheet, elbow in zip(SHEETS, ("down", "up")):
        bm = body_map(fw, res, elbow, y_offset=y0)
        centre = occupancy_from_body_map(bm).data
        g = grids[sheet]
        assert g.data.shape == centre.shape and g.origin == pytest.approx(
            (bm.x[0] - res / 2, bm.y[0] - res / 2))
        assert np.array_equal(g.data[centre == 0], centre[centre == 0])  # free stays free
        same = g.data == centre
        assert np.all(g.data[~same] == 0)  # what changes becomes free
        # ... and only where the feasible region passes through the cell, or within a
        # quarter cell of it: a dense sample there finds a feasible leaf of the sheet
        # (101 x 101: with solid walls the region can be a sliver along the wall x = 0,
        # which a 25 x 25 sample missed in a cell it does pass through)
        added = np.argwhere(~same)
        assert 0 < len(added) < 0.5 * (centre == 0).sum()
        rng = np.random.default_rng(1)
        e = 0.26 * res
        for i, j in added[rng.choice(len(added), min(40, len(added)), replace=False)]:
            x0, y_lo = g.origin[0] + j * res, g.origin[1] + i * res - y0
            pts = np.stack(np.meshgrid(np.linspace(x0 - e, x0 + res + e, 101),
                                       np.linspace(y_lo - e, y_lo + res + e, 101)),
                           -1).reshape(-1, 2)
            q = fw.model.ik_body(pts, elbow=elbow)
            ok = np.all(np.isfinite(q), axis=1)
            leaf = fw.locate(q[ok])
            near = np.abs(np.sin(q[ok, 0] - q[ok, 1])) < 0.05  # at the fold: either sheet
            assert np.any((fw.label[leaf] == FEASIBLE) | near), (sheet, i, j)


def test_sheet_of_agrees_with_the_inverse_kinematics_and_the_gait():
    fw = _fw("table1", 1, 4)
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.3, 0.3, (400, 2))
    pts = pts[(np.hypot(*pts.T) < 0.3) & (np.hypot(*pts.T) > 0.01)]
    for elbow, sheet in (("down", SHEETS[0]), ("up", SHEETS[1])):
        q = fw.model.ik_body(pts, elbow=elbow)
        assert set(sheets_of(q)) == {sheet}
        assert np.all(left_elbow_up(fw.model, q) == (sheet == SHEETS[1]))
    q = rng.uniform(-np.pi, np.pi, (200, 2))
    assert [sheet_of(v) for v in q] == list(sheets_of(q))
    assert list(sheets_of(q)) == [SHEETS[int(u)] for u in left_elbow_up(fw.model, q)]


def test_build_active_serves_both_sheets(tmp_path):
    values = {**default_values(), "cache.directory": ""}
    settings = settings_from({**values, "left_elbow": "up"})
    job = Job(1, Stance("limb1", "limb2", 0.2, 0.2), None, 1, settings)
    active = build_active(job, make_cache(2, ""))
    assert sorted(active.grids) == sorted(SHEETS)
    assert active.sheet == "elbow_up" and active.grid is active.grids["elbow_up"]
    want = sheet_grids(active.fw, settings.map_resolution, y_offset=0.2)
    for sheet in SHEETS:
        assert np.array_equal(active.grids[sheet].data, want[sheet].data)
        assert active.grids[sheet].origin == pytest.approx(want[sheet].origin)
        free = active.sheet_cells[sheet][FREE]
        assert len(free) > 0 and free[:, 1].min() > 0.2 - 0.31  # in world: above y_left - reach
    assert active.scene_cells is active.sheet_cells["elbow_up"]
    q = planner.resolve_body(active.fw, (0.2, 0.35), "up", y_offset=0.2)
    assert active.grid_at(q) is active.grids["elbow_up"] and margin.feasible(active.model, q)
    assert active.sheets([q, (0.0, 1.0)]) == ("elbow_up", "elbow_down")
