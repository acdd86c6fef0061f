"""Adapter fuzzing (issue 7, item 2) of the node's services: ~/plan, ~/plan_climb,
~/get_force_workspace, and requests before any stance.

See test/ros/fuzzkit.py for what every example checks.
"""

from __future__ import annotations

import numpy as np
import pytest
from fuzzkit import (
    CHART,
    DEFECT_EXAMPLES,
    FEASIBLE_BODIES,
    FINITE,
    HUGE,
    NONFINITE,
    PLANNER_REASONS,
    VALID_EXAMPLES,
    L,
    assert_refused,
    assert_still_plans_correctly,
    call,
    fuzz,
    fuzz_node,
    is_valid,
    junk_frame,
    library_fw,
    outcome,
    ref_joint_msg,
    refusals,
    reset,
    with_secondary,
)
from hypothesis import strategies as st
from inproc import start_node, stop_node
from nav_msgs.srv import GetMap, GetPlan

from fws_planner.core import margin
from fws_planner.core.angles import wrap_into, wrapped_difference
from fws_planner.planning import planner
from fws_planner.planning.stance import (
    LIMBS,
    q_from_reading,
)
from fws_planner.ros.harness import START_BODY, START_STANCE
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(600)]


@pytest.fixture(scope="module")
def node(tmp_path_factory):
    """A node in this process for the module's examples (:func:`fuzzkit.fuzz_node`)."""
    yield from fuzz_node(tmp_path_factory)

# ================================================================= GetPlan requests
PLAN_DEFECTS = {
    "goal_nonfinite": r"goal has a non-finite coordinate",
    "goal_frame": r"goal in unknown frame",
    "start_nonfinite": r"start has a non-finite coordinate",
    "start_frame": r"start in unknown frame",
    "tolerance": r"tolerance .* must be a finite number >= 0",
    "goal_unknown_limbs": r"goal frame .* names unknown limbs",
    "start_unknown_limbs": r"start frame .* names unknown limbs",
    "goal_other_stance": r"goal is in chart .* but the current stance is",
    "start_other_stance": r"start is in chart .* but the current stance is",
    "goal_off_plane": r"goal at y=.* m is off the climbing plane, world's x-z plane",
    "start_off_plane": r"start at y=.* m is off the climbing plane, world's x-z plane",
}
#: Defects the node finds after the adapter, once it resolves the start (so an unreachable
#: start body position can be what it reports).
NODE_CHECKED = {"goal_unknown_limbs", "start_unknown_limbs", "goal_other_stance",
                "start_other_stance"}
CLIMB_ONLY = {"climb_chart_goal": r"plan_climb needs a goal in 'world'",
              "climb_not_up": r"plan_climb goes up",
              "climb_too_high": r"one request climbs at most climb.max_rise"}
#: A climb starts from the current joint state; a goal in any chart is refused as such.
CLIMB_DEFECTS = {**{k: PLAN_DEFECTS[k] for k in ("goal_nonfinite", "goal_frame", "start_frame",
                                                 "tolerance", "goal_off_plane")}, **CLIMB_ONLY}
OTHER_CHARTS = [f"stance/{a}-{b}" for a in LIMBS for b in LIMBS if a != b and
                f"stance/{a}-{b}" != CHART]
UNKNOWN_LIMB_CHARTS = ["stance/limb9-limb2", "stance/x-limb2", "stance/LIMB1-limb2",
                       "stance/limb1 -limb2", "stance/limb1-limb4"]


def chart_q() -> st.SearchStrategy[float]:
    return st.one_of(st.floats(-4, 4), st.floats(-40, 40), HUGE)


def body_xy(draw) -> tuple[float, float]:
    return draw(st.one_of(
        st.sampled_from(FEASIBLE_BODIES),
        st.tuples(st.floats(-0.05, 0.35), st.floats(-0.1, 0.45)),
        st.tuples(st.one_of(HUGE, FINITE), st.one_of(HUGE, FINITE))))


@st.composite
def endpoint(draw, what: str, defects: set[str], climb: bool, answerable: bool = False):
    """(frame, x, y, z) of a start or goal, with the defects of ``defects`` that are its;
    ``answerable``: a feasible body position of the mock's component, or its q. In a chart
    z is not used (it must be finite); in ``world`` (x, y) is the planar body position and
    z its distance from the plane (world's y; :func:`placed`)."""
    z = draw(st.one_of(st.just(0.0), FINITE))
    if answerable:
        body = draw(st.sampled_from(FEASIBLE_BODIES))
        kind = draw(st.sampled_from(["current", "world", "chart"] if what == "start" else
                                    ["world", "chart"]))
        if kind == "current":
            return "", 0.0, 0.0, z
        if kind == "world":
            return "world", body[0], body[1], z
        q = planner.resolve_body(library_fw(), body)
        return CHART, float(q[0]), float(q[1]), z
    if f"{what}_frame" in defects:
        frame, x, y = draw(junk_frame()), draw(chart_q()), draw(chart_q())
    elif f"{what}_unknown_limbs" in defects:
        frame, x, y = draw(st.sampled_from(UNKNOWN_LIMB_CHARTS)), draw(chart_q()), draw(chart_q())
    elif f"{what}_other_stance" in defects:
        frame, x, y = draw(st.sampled_from(OTHER_CHARTS)), draw(chart_q()), draw(chart_q())
    elif what == "goal" and "climb_chart_goal" in defects:
        frame, x, y = CHART, draw(chart_q()), draw(chart_q())
    elif what == "goal" and climb:  # world, below the body or higher than climb.max_rise
        body_y = START_BODY[1]
        frame, x = "world", draw(st.one_of(st.floats(-0.05, 0.35), HUGE, FINITE))
        if "climb_too_high" in defects:
            y = draw(st.one_of(st.floats(body_y + 5.001, 1e300), st.sampled_from([1e300, 1e16])))
        else:
            defects.add("climb_not_up")
            y = draw(st.one_of(st.floats(-1e3, body_y), st.just(body_y), st.just(-1e300)))
    elif what == "start" and (climb or draw(st.integers(0, 2)) == 0):
        frame, x, y = "", draw(st.one_of(FINITE, NONFINITE)), draw(FINITE)  # the current state
        if f"{what}_nonfinite" in defects:  # ignored with an empty frame: not a defect then
            frame = "world"
    elif draw(st.booleans()):
        frame, (x, y) = "world", body_xy(draw)
    else:
        frame = CHART
        if draw(st.booleans()):
            x, y = (float(v) for v in planner.resolve_body(library_fw(), draw(
                st.sampled_from(FEASIBLE_BODIES))))
        else:
            x, y = draw(chart_q()), draw(chart_q())
    if f"{what}_nonfinite" in defects:
        coords = [x, y, z]
        coords[draw(st.integers(0, 2))] = draw(NONFINITE)
        x, y, z = coords
    return frame, x, y, z


@st.composite
def plan_cases(draw, primary: str | None, climb: bool = False):
    kinds = CLIMB_DEFECTS if climb else PLAN_DEFECTS
    defects = with_secondary(draw, primary, kinds)
    if climb and "climb_chart_goal" in defects:
        defects -= {"climb_too_high", "goal_frame"}
    if climb and "goal_frame" in defects:
        defects.discard("climb_too_high")
    answerable = primary == "valid:answerable"
    goal = draw(endpoint("goal", defects, climb, answerable))
    start = draw(endpoint("start", defects, climb, answerable))
    if "tolerance" in defects:
        tol = draw(st.one_of(st.floats(-1024, -2.0**-20, width=32), NONFINITE))
    else:
        tol = draw(st.one_of(st.just(0.0), st.floats(0, 0.125, width=32)))
    req = GetPlan.Request()
    for what, ps, (frame, x, y, z) in (("goal", req.goal, goal), ("start", req.start, start)):
        if f"{what}_off_plane" in defects:  # a body position in world, off its x-z plane
            (x, y), sign = body_xy(draw), draw(st.sampled_from([-1.0, 1.0]))
            frame = "world"
            z = sign * draw(st.one_of(st.floats(0.006, 1e3), HUGE.filter(lambda v: abs(v) > 1)))
        ps.header.frame_id = frame
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = placed(
            draw, frame, x, y, z, f"{what}_off_plane" in defects)
    req.tolerance = tol
    return req, defects


def placed(draw, frame: str, x: float, y: float, z: float, off_plane: bool
           ) -> tuple[float, float, float]:
    """The position of an endpoint: in REP-103 ``world`` the planar (x, y) is (x, ., y),
    world's y its distance from the plane: ``z`` if it is a defect (off the plane, or not
    finite), else within the plane tolerance; in a chart (q1, q2, z)."""
    if frame != "world":
        return x, y, z
    if off_plane or not np.isfinite(z):
        return x, z, y
    return x, draw(st.floats(-0.004, 0.004)), y


def body_of(ps) -> list[float]:
    """The planar body position of a ``world`` endpoint: world's (x, z)."""
    return [ps.pose.position.x, ps.pose.position.z]


def check_valid_plan(node, req: GetPlan.Request, resp, lines) -> str:
    """A well-formed ~/plan request: a correct plan, or a refusal of the planner."""
    cp = chart_path_from_msg(resp.plan)
    if not cp.points:
        return assert_refused(lines, PLANNER_REASONS)
    assert not refusals(lines)
    active = node.wait_active()
    model = active.model
    qs = np.array([p.q for p in cp.points])
    t = np.array([p.t for p in cp.points])
    assert {p.chart for p in cp.points} == {CHART} and t[0] == 0 and np.all(np.diff(t) > 0)
    assert margin.feasible(model, qs).all()
    s, g = req.start, req.goal
    if s.header.frame_id == "":
        q0 = q_from_reading(node._joint, active.stance, model)
        assert np.max(np.abs(wrapped_difference(qs[0], q0))) < 1e-9
    elif s.header.frame_id == "world":
        assert model.body_position(qs[0]) == pytest.approx(body_of(s), abs=1e-6)
    else:
        q0 = wrap_into(model, np.array([s.pose.position.x, s.pose.position.y]))
        assert np.max(np.abs(wrapped_difference(qs[0], q0))) < 1e-9
    if g.header.frame_id == "world":
        goal_body = np.array(body_of(g))
    else:
        goal_q = wrap_into(model, np.array([g.pose.position.x, g.pose.position.y]))
        goal_body = model.body_position(goal_q)
        if req.tolerance == 0:
            assert np.max(np.abs(wrapped_difference(qs[-1], goal_q))) < 1e-9
    off = float(np.hypot(*(model.body_position(qs[-1]) - goal_body)))
    assert off <= float(req.tolerance) + 1e-6
    return outcome("plan answered")


def check_plan(node, case) -> str:
    req, defects = case
    reset(node)
    out, lines = call(node, node.srv_plan, req, GetPlan.Response())
    assert isinstance(out, GetPlan.Response)
    if not defects:
        return check_valid_plan(node, req, out, lines)
    assert len(out.plan.poses) == 0
    reasons = {PLAN_DEFECTS[d] for d in defects}
    if defects <= NODE_CHECKED and req.start.header.frame_id == "world":
        reasons.add(r"body position .* is out of reach")  # the start is resolved first
    return assert_refused(lines, reasons)


@pytest.mark.parametrize("primary", ["valid:answerable", "valid:any", *sorted(PLAN_DEFECTS)])
def test_plan_requests(node, primary):
    n = VALID_EXAMPLES if is_valid(primary) else DEFECT_EXAMPLES
    seen = fuzz(plan_cases(primary), n, lambda case: check_plan(node, case))
    if primary == "valid:answerable":  # feasible, connected start and goal: always a plan
        assert set(seen) == {"plan answered"}, seen
    elif primary == "valid:any":  # anything well-formed: a plan or a planner's refusal
        assert seen, seen
    else:
        assert f"refused: {PLAN_DEFECTS[primary]}" in seen, seen


def check_climb(node, case) -> str:
    """Every climb request drawn here is refused: malformed, a goal in a chart, below the
    body, or higher than climb.max_rise (a goal at 1e300 m once kept a service thread
    climbing for ever). A climb that succeeds is at the end, and in test_node_integration."""
    req, defects = case
    reset(node)
    out, lines = call(node, node.srv_plan_climb, req, GetPlan.Response())
    assert isinstance(out, GetPlan.Response) and len(out.plan.poses) == 0 and defects
    return assert_refused(lines, {CLIMB_DEFECTS[d] for d in defects})


@pytest.mark.parametrize("primary", sorted(CLIMB_DEFECTS))
def test_plan_climb_requests(node, primary):
    seen = fuzz(plan_cases(primary, climb=True), DEFECT_EXAMPLES,
                lambda case: check_climb(node, case))
    assert f"refused: {CLIMB_DEFECTS[primary]}" in seen, seen


def test_plan_fuzz_leaves_a_node_that_plans_and_climbs_correctly(node):
    assert_still_plans_correctly(node)
    req = plan_request_to_msg(PlanRequest(None, Endpoint("world", 0.15, 0.30)))
    resp, lines = call(node, node.srv_plan_climb, req, GetPlan.Response())
    cp = chart_path_from_msg(resp.plan)
    assert len(cp.transfers()) >= 1 and cp.charts[0] == CHART and not refusals(lines)


# ================================================================= GetMap, and before a stance
def test_requests_before_any_stance_get_an_empty_answer_with_the_reason(tmp_path):
    """GetMap.Request has no fields: what varies is the node's state. With no stance yet,
    ~/get_force_workspace and ~/plan answer empty after build_timeout, saying why."""
    n, ctx = start_node(tmp_path / "cache", build_timeout=0.2)
    try:
        resp, lines = call(n, n.srv_get_map, GetMap.Request(), GetMap.Response())
        assert resp.map.info.width == 0 and len(resp.map.data) == 0
        assert_refused(lines, {r"get_force_workspace refused \(no_stance\): no stance received"})
        req = plan_request_to_msg(PlanRequest(None, Endpoint("world", *DEMO_GOAL)))
        resp, lines = call(n, n.srv_plan, req, GetPlan.Response())
        assert len(resp.plan.poses) == 0
        assert_refused(lines, {r"plan refused \(no_stance\)"})
        out, lines = call(n, n.on_joint_states, ref_joint_msg())  # kept for the first stance
        assert out is None and not refusals(lines)
        n.on_stance(contacts_to_msg(list(START_STANCE.contacts(L))))
        assert n.wait_active(timeout=30).stance.same_as(START_STANCE)
        resp, lines = call(n, n.srv_get_map, GetMap.Request(), GetMap.Response())
        assert resp.map.info.width > 0 and not refusals(lines)
        resp, lines = call(n, n.srv_plan, req, GetPlan.Response())
        assert len(resp.plan.poses) >= 2 and not refusals(lines)
    finally:
        stop_node(n, ctx)
