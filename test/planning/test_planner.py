"""Planning in one FW: feasibility of every waypoint and segment, margin vs distance,
refusals with reasons, goal tolerance, the +-pi seam, n = 3."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
from fws_planner.core import margin
from fws_planner.core.analytic import BallModel
from fws_planner.core.angles import wrap_angle
from fws_planner.core.robot import FEASIBLE
from fws_planner.exceptions import InputError, ParameterError, PlanningError
from fws_planner.planning.graph import components
from fws_planner.planning.planner import plan, resolve_body, verify_path

#: The paper's A and B for Table 2 (our choice): either side of the actuator 3 / right
#: wall friction obstacle near the right wall, left elbow down. They are the paper's
#: example, in the paper's world: with solid walls B puts the right knee in the right wall
#: (test_paper_b_is_in_the_wall_with_solid_walls).
A_BODY = (0.62, 0.60)
B_BODY = (0.75, -0.10)
#: Table 2 in the paper's world (walls not solid, no obstacles).
TABLE2_PAPER = ClimberParams.from_name("table2").paper_world()


@pytest.fixture(scope="module")
def fw2():
    return build_force_workspace(PlanarClimber(TABLE2_PAPER), depth=7)


def test_paper_b_is_in_the_wall_with_solid_walls():
    """The paper's A -> B does not exist with solid walls: B puts limb 2's knee in the right
    wall with limb 2 elbow-down, A does with elbow-up."""
    p = ClimberParams.from_name("table2")
    for pose, body in ((1, B_BODY), (2, A_BODY)):
        m = PlanarClimber(p, pose=pose)
        q = m.ik_body(np.array(body))
        J3 = np.array([float(v) for v in m.points(q)[2]])
        assert J3[0] > p.L  # the knee is inside the right wall
        fw = build_force_workspace(m, depth=6)
        with pytest.raises(PlanningError, match="wall_right"):
            plan(fw, resolve_body(fw, A_BODY), resolve_body(fw, B_BODY))
        assert bool(margin.feasible(PlanarClimber(p.paper_world(), pose=pose), q[None])[0]) \
            or pose == 2


@pytest.fixture(scope="module")
def paths(fw2):
    a, b = resolve_body(fw2, A_BODY), resolve_body(fw2, B_BODY)
    return a, b, plan(fw2, a, b, weight="distance"), plan(fw2, a, b, weight="margin")


def _dense_feasible(model, qs, per_segment=40):
    t = np.linspace(0.0, 1.0, per_segment, endpoint=False)
    pts = (qs[:-1, None, :] + t[None, :, None] * np.diff(qs, axis=0)[:, None, :]).reshape(-1, 2)
    return margin.feasible(model, np.vstack([pts, qs[-1:]]))


def test_every_waypoint_and_sampled_segment_is_feasible(fw2, paths):
    a, b, dist, marg = paths
    for p in (dist, marg):
        qs = p.qs
        assert np.allclose(qs[0], a) and np.allclose(qs[-1], b)
        assert margin.feasible(fw2.model, qs).all()
        assert _dense_feasible(fw2.model, qs).all()
        assert verify_path(fw2.model, qs, samples_per_segment=32) > 0
        assert p.min_d_star == pytest.approx(verify_path(fw2.model, qs), rel=0.05)
        # and the segments stay in feasible cells of the tree
        t = np.linspace(0, 1, 9)
        pts = (qs[:-1, None] + t[None, :, None] * np.diff(qs, axis=0)[:, None]).reshape(-1, 2)
        assert (fw2.label_at(pts) == FEASIBLE).all()
        steps = np.linalg.norm(np.diff(qs, axis=0), axis=1)
        assert steps.max() <= p.stats["spacing"] + 1e-9


def test_waypoint_d_star_agrees_with_the_lp(fw2, paths):
    _, _, dist, _ = paths
    for w in dist.waypoints[:: max(1, len(dist.waypoints) // 5)]:
        g, r = fw2.model.lp_rows(np.array(w.q))
        assert w.d_star == pytest.approx(margin.d_star_highs(g, r), rel=1e-6, abs=1e-6)


def test_fast_dijkstra_agrees_with_networkx_reference(fw2):
    from fws_planner.planning.graph import search_graph
    from fws_planner.planning.route import cell_path as _cell_path
    from fws_planner.planning.route import cell_path_reference

    g = search_graph(fw2)
    comp = components(fw2)
    main = comp[fw2.locate(resolve_body(fw2, A_BODY))]
    cells = np.nonzero(comp == main)[0]
    rng = np.random.default_rng(3)

    def cost(path, weight, alpha):
        total = 0.0
        dn = fw2.d_star / fw2.model.force_scale
        for u, v in itertools.pairwise(path):
            d = g.edges[u, v]["distance"]
            total += d if weight == "distance" else d * (0.5 * (1 / dn[u] + 1 / dn[v])) ** alpha
        return total

    for weight, alpha in (("distance", 5.0), ("margin", 5.0), ("margin", 2.0)):
        for _ in range(5):
            s, t = (int(c) for c in rng.choice(cells, 2, replace=False))
            fast = _cell_path(fw2, g, s, t, weight, alpha)
            ref = cell_path_reference(fw2, s, t, weight, alpha)
            assert fast[0] == s and fast[-1] == t
            assert all(g.has_edge(u, v) for u, v in itertools.pairwise(fast))
            assert cost(fast, weight, alpha) == pytest.approx(cost(ref, weight, alpha),
                                                              rel=1e-9)


def test_margin_path_has_more_margin_and_is_longer(paths):
    _, _, dist, marg = paths
    assert marg.min_d_star > dist.min_d_star
    assert marg.length_body > 1.3 * dist.length_body
    assert dist.weight == "distance" and marg.weight == "margin"


def test_waypoint_reports_within_limits(fw2, paths):
    p = fw2.model.params
    for path in paths[2:]:
        for w in path.waypoints:
            d = w.to_dict()
            assert sorted(d) == ["body", "d_star", "friction_ratio", "q", "torques"]
            assert len(d["torques"]) == 3 and len(d["friction_ratio"]) == 2
            assert all(lo - 1e-6 <= t <= hi + 1e-6
                       for t, lo, hi in zip(d["torques"], p.tau_min, p.tau_max))
            assert d["friction_ratio"][0] <= p.mu_left + 1e-9
            assert d["friction_ratio"][1] <= p.mu_right + 1e-9
        assert path.waypoints[0].body == pytest.approx(A_BODY)
        assert path.waypoints[-1].body == pytest.approx(B_BODY)
        doc = path.to_dict()
        assert {"waypoints", "length_body", "min_d_star", "goal_adjusted"} <= set(doc)


def test_y_offset_shifts_body_positions(fw2):
    a = resolve_body(fw2, (A_BODY[0], A_BODY[1] + 2.0), y_offset=2.0)
    b = resolve_body(fw2, (B_BODY[0], B_BODY[1] + 2.0), y_offset=2.0)
    p = plan(fw2, a, b, y_offset=2.0)
    assert p.waypoints[0].body == pytest.approx((A_BODY[0], A_BODY[1] + 2.0))


def test_infeasible_goal_is_refused_with_the_binding_constraints(fw2):
    a = resolve_body(fw2, A_BODY)
    inside_obstacle = resolve_body(fw2, (0.25, 0.0))  # the big obstacle near the left wall
    assert not margin.feasible(fw2.model, inside_obstacle[None])[0]
    with pytest.raises(PlanningError) as exc:
        plan(fw2, a, inside_obstacle)
    assert exc.value.reason == "goal_infeasible"
    msg = str(exc.value)
    assert msg.startswith("goal is infeasible: ") and "binds there" in msg
    assert any(name in msg for name in ("actuator_", "friction_"))
    # out of reach of the right limb, given in joint space
    with pytest.raises(PlanningError) as exc:
        plan(fw2, a, [math.pi - 0.1, math.pi - 0.1])
    assert exc.value.reason == "goal_infeasible" and "kinematic" in str(exc.value)
    with pytest.raises(PlanningError) as exc:
        plan(fw2, inside_obstacle, a)
    assert exc.value.reason == "start_infeasible"


def test_unconnected_goal_is_refused_and_tolerance_finds_the_nearest(fw2):
    comp = components(fw2)
    a = resolve_body(fw2, A_BODY)
    main = comp[fw2.locate(a)]
    others = np.nonzero((comp >= 0) & (comp != main))[0]
    assert others.size, "table2 depth 7 has a small separate feasible pocket"
    goal = fw2.centres[others[0]]
    with pytest.raises(PlanningError) as exc:
        plan(fw2, a, goal)
    assert exc.value.reason == "no_connection"
    assert "no feasible connection at this resolution" in str(exc.value)
    # a goal inside the obstacle: refused without tolerance, adjusted with it
    target = np.array((0.40, 0.30))
    near = resolve_body(fw2, target)
    assert not margin.feasible(fw2.model, near[None])[0]
    with pytest.raises(PlanningError):
        plan(fw2, a, near)
    with pytest.raises(PlanningError) as exc:
        plan(fw2, a, near, tolerance=0.02)
    assert exc.value.reason == "goal_infeasible" and "within 0.02 m" in str(exc.value)
    p = plan(fw2, a, near, tolerance=0.3)
    assert p.goal_adjusted and p.stats["goal_offset_body"] <= 0.3
    end = np.array(p.waypoints[-1].body)
    assert np.linalg.norm(end - target) == pytest.approx(p.stats["goal_offset_body"], abs=1e-9)
    # nearest: compare with a fine body-space raster of the connected feasible cells
    from fws_planner.core.bodyspace import body_map
    best = np.inf
    for elbow in ("down", "up"):
        bm = body_map(fw2, resolution=0.004, elbow=elbow)
        ok = (bm.leaf >= 0) & (comp[np.maximum(bm.leaf, 0)] == main)
        X, Y = np.meshgrid(bm.x, bm.y)
        best = min(best, float(np.min(np.hypot(X[ok] - target[0], Y[ok] - target[1]))))
    assert best - 0.005 <= p.stats["goal_offset_body"] <= best + 0.02
    assert verify_path(fw2.model, p.qs) > 0


def test_resolve_body_refuses_unreachable_positions(fw2):
    with pytest.raises(InputError, match="left limb"):
        resolve_body(fw2, (0.0, 1.5))
    with pytest.raises(InputError, match="right limb"):
        resolve_body(fw2, (0.05, -0.95))
    with pytest.raises(InputError):
        resolve_body(fw2, (0.5,))
    with pytest.raises(ParameterError):
        plan(fw2, resolve_body(fw2, A_BODY), resolve_body(fw2, B_BODY), weight="fastest")


def test_same_cell_and_bad_inputs(fw2):
    a = resolve_body(fw2, A_BODY)
    p = plan(fw2, a, a + 1e-4)
    assert len(p.waypoints) >= 2 and p.min_d_star > 0
    with pytest.raises(InputError):
        plan(fw2, [0.0], a)
    with pytest.raises(InputError):
        plan(fw2, [np.nan, 0.0], a)


class Shifted:
    """A model whose chart is another's shifted by ``offset`` (rad): q' = q + offset."""

    def __init__(self, base, offset):
        self.base = base
        self.offset = np.asarray(offset, dtype=float)

    def __getattr__(self, name):
        return getattr(self.base, name)

    def _q(self, q):
        return np.asarray(q, dtype=float) - self.offset

    def body_position(self, q):
        return self.base.body_position(self._q(q))

    def reach(self, q):
        return self.base.reach(self._q(q))

    def joint_ok(self, q):
        return self.base.joint_ok(self._q(q))

    def rows(self, q):
        return self.base.rows(self._q(q))

    def lp_rows(self, q):
        return self.base.lp_rows(self._q(q))

    def contact_report(self, q, lam):
        return self.base.contact_report(self._q(q), lam)

    def reach_box(self, lo, hi):
        return self.base.reach_box(lo - self.offset, hi - self.offset)

    def joint_box(self, lo, hi):
        return self.base.joint_box(lo - self.offset, hi - self.offset)

    def geometry_binding(self, q):
        return self.base.geometry_binding(self._q(q))

    def geometry_box(self, lo, hi):
        return self.base.geometry_box(lo - self.offset, hi - self.offset)

    def rows_box(self, lo, hi):
        return self.base.rows_box(lo - self.offset, hi - self.offset)

    def ratio_box(self, lo, hi):
        return self.base.ratio_box(lo - self.offset, hi - self.offset)

    def ratio_gradient_box(self, lo, hi):
        return self.base.ratio_gradient_box(lo - self.offset, hi - self.offset)

    def ik_body(self, X, elbow="down"):
        q = self.base.ik_body(X, elbow) + self.offset
        return wrap_angle(q)


def test_path_across_the_seam_is_found_and_continuous(fw2):
    base = PlanarClimber(TABLE2_PAPER)
    shifted = Shifted(base, (np.pi, 0.0))  # the feasible region now straddles q1 = +-pi
    fw = build_force_workspace(shifted, depth=7)
    a, b = resolve_body(fw, A_BODY), resolve_body(fw, B_BODY)
    p = plan(fw, a, b, weight="distance")
    qs = p.qs
    wrapped = wrap_angle(qs[:, 0])
    assert np.any(np.abs(np.diff(wrapped)) > np.pi), "the path does not cross the seam"
    assert np.abs(np.diff(qs, axis=0)).max() <= p.stats["spacing"] + 1e-9  # continuous
    assert verify_path(shifted, qs) > 0 and margin.feasible(shifted, qs).all()
    assert p.waypoints[-1].body == pytest.approx(B_BODY)
    ref = plan(fw2, resolve_body(fw2, A_BODY), resolve_body(fw2, B_BODY), weight="distance")
    assert p.length_body == pytest.approx(ref.length_body, rel=0.2)


def test_plans_in_three_dimensions():
    model = BallModel(dim=3)
    fw = build_force_workspace(model, depth=4)
    start, goal = np.array([-1.2, 0.0, 0.0]), np.array([1.0, 1.2, 0.3])
    p = plan(fw, start, goal, spacing=0.1)
    assert np.allclose(p.qs[0], start) and np.allclose(p.qs[-1], goal)
    assert verify_path(model, p.qs) > 0
    assert p.waypoints[0].torques == ()
    assert (fw.label_at(p.qs) == FEASIBLE).all()
    with pytest.raises(PlanningError) as exc:
        plan(fw, start, model.centre)
    assert exc.value.reason == "goal_infeasible" and "obstacle" in str(exc.value)


# --------------------------------------------------------------------------- CLI contract
def _one_line_error(capsys):
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("fws plan: error: "), err
    return err[0]


def test_cli_plan_writes_the_contract_json_and_a_figure(tmp_path):
    from fws_planner.cli.parser import main

    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    rc = main(["plan", "--params", "table2", "--pose", "1", "--start-body", "0.62,0.6",
               "--goal-body", "0.75,-0.1", "--weight", "margin", "--alpha", "5", "--depth",
               "6", "--left-elbow", "down", "--set", "solid_walls=false", "--out", str(out),
               "--png", str(png)])
    assert rc == 0
    import json

    doc = json.loads(out.read_text())
    assert {"waypoints", "length_body", "min_d_star", "params", "pose", "stats"} <= set(doc)
    assert doc["pose"] == 1 and doc["params"]["h"] == 0.2 and doc["min_d_star"] > 0
    w = doc["waypoints"][0]
    assert set(w) == {"q", "body", "torques", "friction_ratio", "d_star"}
    assert len(w["q"]) == 2 and len(w["torques"]) == 3 and len(w["friction_ratio"]) == 2
    assert w["body"] == pytest.approx([0.62, 0.6])
    assert doc["waypoints"][-1]["body"] == pytest.approx([0.75, -0.1])
    assert png.stat().st_size > 10_000
    # the same plan given in joint space
    q_a = doc["waypoints"][0]["q"]
    q_b = doc["waypoints"][-1]["q"]
    out2 = tmp_path / "plan_q.json"
    assert main(["plan", "--params", "table2", "--start-q", f"{q_a[0]},{q_a[1]}", "--goal-q",
                 f"{q_b[0]},{q_b[1]}", "--weight", "margin", "--depth", "6",
                 "--set", "solid_walls=false", "--out", str(out2)]) == 0
    assert json.loads(out2.read_text())["length_body"] == pytest.approx(doc["length_body"])


@pytest.mark.parametrize("extra, needle", [
    (["--goal-body", "0.25,0.0"], "goal is infeasible: actuator_1 / friction_left"),
    (["--goal-body", "0.25,x"], "--goal-body"),
    (["--goal-body", "0.0,1.5"], "out of reach"),
    (["--goal-body", "0.75,-0.1", "--goal-q", "0,1"], "exactly one of"),
    (["--goal-body", "0.75,-0.1", "--weight", "fastest"], "weight"),
    (["--goal-body", "0.75,-0.1", "--alpha", "-1"], "alpha"),
    (["--goal-body", "0.75,-0.1", "--left-elbow", "sideways"], "left-elbow"),
    (["--goal-body", "0.75,-0.1", "--set", "W=-3"], "W"),
])
def test_cli_plan_bad_input_is_one_line_and_exit_2(tmp_path, capsys, extra, needle):
    from fws_planner.cli.parser import main

    rc = main(["plan", "--params", "table2", "--depth", "6", "--start-body", "0.62,0.6",
               "--out", str(tmp_path / "p.json"), *extra])
    assert rc == 2
    assert needle in _one_line_error(capsys)
    assert not (tmp_path / "p.json").exists()


def test_cli_plan_requires_out(capsys):
    from fws_planner.cli.parser import main

    assert main(["plan", "--start-body", "0.62,0.6", "--goal-body", "0.7,0.0"]) == 2
    assert "--out" in _one_line_error(capsys)


def test_cli_plan_refusal_in_a_subprocess_has_no_traceback(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "fws_planner", "plan", "--params", "table2", "--depth", "6",
         "--start-body", "0.62,0.6", "--goal-q", "3.0,3.0", "--out", str(tmp_path / "p.json")],
        capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines == [lines[-1]] and "goal is infeasible: kinematic" in lines[-1]


def test_paper_figures_10_to_13(tmp_path, fw2, paths):
    from fws_planner.viz.plan_figures import save_path_figure, save_profile_figure

    _, _, dist, marg = paths
    f10 = save_path_figure(fw2, dist, tmp_path / "fig10.png", others={"margin": marg})
    f13 = save_profile_figure(fw2, marg, tmp_path / "fig13.png")
    assert f10.stat().st_size > 20_000 and f13.stat().st_size > 20_000
