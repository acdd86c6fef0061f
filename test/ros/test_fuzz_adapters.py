"""Adapter fuzzing (issue 7, item 2): hypothesis-made messages for every input of the node.

A :class:`fws_planner.ros.node.PlannerNode` runs inside this process on a domain of its own;
its callbacks (``on_stance``, ``on_load``, ``on_joint_states``) and service handlers
(``srv_plan``, ``srv_plan_climb``, ``srv_get_map``) are called directly, so hypothesis can
afford ~100-200 examples per input. Each example starts from a valid message and gets
zero, one or two defects: NaN, +-inf, 1e300, empty and mismatched arrays, unknown names
and frames. Every input's tests are parametrised by the defect the examples are built
around (``None``: no defect), so that each kind of defect is drawn, whatever hypothesis'
luck.

For every example:

* nothing escapes the callback and nothing is a bug (no ``BUG in`` line, bug counter 0);
* a message with defects gets exactly one refusal line, naming one of its defects; the
  node's stance, load and joint state stay the last good ones; a plan request gets an
  empty plan;
* a message without defects is taken (the stance derived from its contacts, the load
  served or refused because nothing is feasible under it, the plan answered and correct:
  it starts at the start and ends at the goal, every waypoint feasible), or, for a plan,
  refused for a reason of the planner (out of reach, infeasible, not connected) - never a
  bug.

After each input's examples the node still plans correctly: the reference plan equals the
library's plan on a FW built here (and, after the plan requests, a climb is answered).
"""

from __future__ import annotations

import contextlib
import math
import re
from collections import Counter

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Vector3, Wrench, WrenchStamped
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument
from inproc import start_node, stop_node
from nav_msgs.srv import GetMap, GetPlan
from sensor_msgs.msg import JointState, MultiDOFJointState

from fws_planner.core import margin
from fws_planner.core.angles import wrap_into, wrapped_difference
from fws_planner.core.params import MAX_MAGNITUDE
from fws_planner.core.tree import build_force_workspace
from fws_planner.planning import planner
from fws_planner.planning.stance import LIMBS, Stance, parse_chart, q_from_reading, reading_of
from fws_planner.ros.harness import ROBOT, START_BODY, START_STANCE, model_of
from fws_planner.ros.inputs import MAX_HEIGHT, robot_joint_names
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.joints import joint_state_from_msg, joint_state_to_msg
from msg_adapters.load import load_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(600)]

FUZZ = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                      HealthCheck.data_too_large,
                                                      HealthCheck.filter_too_much])
#: Examples per parametrisation: built around one defect, and without any.
DEFECT_EXAMPLES, VALID_EXAMPLES = 15, 50
L = ROBOT.L
WALL_TOL = 0.005  # the node's wall_tolerance (default)
CHART = START_STANCE.chart
NONFINITE = st.sampled_from([math.nan, math.inf, -math.inf])
HUGE = st.sampled_from([1e300, -1e300, 1.7976931348623157e308, 1e16, -1e9])
FINITE = st.floats(allow_nan=False, allow_infinity=False)
#: Plan refusals of the planner itself (the request was well-formed).
PLANNER_REASONS = {re.escape(r) for r in ("out of reach", "_infeasible)", "(no_connection)",
                                          "unresolved cell", "do not close the loop",
                                          "other pose than")}
FEASIBLE_BODIES = [START_BODY, DEMO_GOAL, (0.22, 0.16), (0.12, 0.22)]


# ----------------------------------------------------------------- the node in this process
@pytest.fixture(scope="module")
def node(tmp_path_factory):
    n, ctx = start_node(tmp_path_factory.mktemp("fuzz") / "cache", build_timeout=5.0)
    try:
        reset(n)
        yield n
    finally:
        stop_node(n, ctx)


REF_FW = {}


def library_fw(h: float = 0.0):
    if h not in REF_FW:
        REF_FW[h] = build_force_workspace(model_of(Stance("limb1", "limb2", 0.0, h)), depth=6)
    return REF_FW[h]


def ref_joint_msg(body=START_BODY) -> JointState:
    fw = library_fw()
    return joint_state_to_msg(reading_of(START_STANCE, fw.model, planner.resolve_body(fw, body)))


def reset(node) -> None:
    """Back to the reference state: the mock's start stance, the weight, its joint state."""
    node.on_stance(contacts_to_msg(list(START_STANCE.contacts(L))))
    node.on_load(load_to_msg(ROBOT.force))
    node.on_joint_states(ref_joint_msg())
    active = node.wait_active(timeout=30)
    assert active.stance.same_as(START_STANCE) and active.job.load is None
    assert node._joint is not None and node._joint.names == START_STANCE.joint_names


def call(node, fn, *args):
    """``fn(*args)`` (a callback or handler); the status lines it caused. Fails on a bug."""
    k, bugs = len(node.rec), node.counters["bugs"]
    out = fn(*args)
    lines = node.rec.since(k)
    assert node.counters["bugs"] == bugs and not any("BUG" in s for s in lines), lines
    return out, lines


def refusals(lines: list[str]) -> list[str]:
    return [s for s in lines if " refused" in s]


def outcome(text: str) -> str:
    with contextlib.suppress(InvalidArgument):  # outside a hypothesis example
        event(text)  # shown by --hypothesis-show-statistics
    return text


def assert_refused(lines: list[str], reasons: set[str]) -> str:
    """Exactly one refusal, matching one of ``reasons`` (regexes); the outcome."""
    ref = refusals(lines)
    assert len(ref) == 1, (ref, reasons)
    hit = sorted(r for r in reasons if re.search(r, ref[0]))
    assert hit, (ref[0], reasons)
    return outcome(f"refused: {hit[0]}")


def fuzz(strategy, examples: int, check) -> Counter:
    """``check(case)`` for ``examples`` cases of ``strategy``; how often each outcome came."""
    seen: Counter = Counter()

    @settings(FUZZ, max_examples=examples)
    @given(case=strategy)
    def run(case):
        seen[check(case)] += 1
    run()
    return seen


def assert_still_plans_correctly(node) -> None:
    """The reference plan (mock start -> demo goal) equals the library's, pose by pose."""
    reset(node)
    s = node.settings
    fw = library_fw()
    start, goal = (planner.resolve_body(fw, p) for p in (START_BODY, DEMO_GOAL))
    want = planner.plan(fw, start, goal, weight=s.weight, alpha=s.alpha, spacing=s.spacing)
    req = plan_request_to_msg(PlanRequest(Endpoint("world", *START_BODY),
                                          Endpoint("world", *DEMO_GOAL)))
    resp, lines = call(node, node.srv_plan, req, GetPlan.Response())
    cp = chart_path_from_msg(resp.plan)
    assert not refusals(lines) and {p.chart for p in cp.points} == {CHART}
    got = np.array([p.q for p in cp.points])
    ref = np.array([w.q for w in want.waypoints])
    assert got.shape == ref.shape
    assert np.max(np.abs(wrapped_difference(got, ref))) < 1e-9
    mresp, lines = call(node, node.srv_get_map, GetMap.Request(), GetMap.Response())
    assert mresp.map.info.width > 0 and not refusals(lines)
    assert node.counters["bugs"] == 0


def is_valid(primary: str | None) -> bool:
    """``primary`` names no defect: None, or a kind of valid message ``valid:<kind>``."""
    return primary is None or primary.startswith("valid:")


def with_secondary(draw, primary: str | None, kinds) -> set[str]:
    """{primary}, sometimes with a second defect; {} for a valid message."""
    if is_valid(primary):
        return set()
    out = {primary}
    if draw(st.integers(0, 3)) == 3:
        out.add(draw(st.sampled_from(sorted(kinds))))
    return out


# ----------------------------------------------------------------- text that names nothing
def junk(exclude=()) -> st.SearchStrategy[str]:
    return st.text(max_size=12).filter(lambda s: s not in exclude)


def junk_frame() -> st.SearchStrategy[str]:
    return st.one_of(st.sampled_from(["map", "base_link", "World", "stance/", "stance/limb1",
                                      "/world", "world ", "stance/limb1-limb2-limb3"]),
                     junk()).filter(lambda f: f not in ("", "world") and parse_chart(f) is None)


def limb_junk() -> st.SearchStrategy[str]:
    """A name that is not a limb and can sit in a chart name (no '-', not empty)."""
    return st.text(min_size=1, max_size=8).filter(lambda s: "-" not in s and s not in LIMBS)


# ================================================================= stance
STANCE_DEFECTS = {
    "frame": r"stance in frame .*must be in 'world'",
    "few": r"stance needs at least two contacts, got [01]",
    "unknown_limb": r"unknown limb .* in stance; known limbs",
    "twice": r"appears twice in stance",
    "nonfinite_point": r"contact of .* has a non-finite number",
    "nonfinite_force": r"contact force of .* has a non-finite number",
    "off_wall": r"is on neither wall",
    "off_plane": r"is off the climbing plane",
    "one_wall": r"all contacts are on the (left|right) wall",
    "transforms": r"stance names \d+ limbs but gives \d+ contact points",
    "wrenches": r"stance gives \d+ wrenches for \d+ limbs",
    "too_high": r"more than 1e\+06 m from the origin",
    "too_far": r"apart; the pair spans at most",
}


def off_wall_x() -> st.SearchStrategy[float]:
    return st.one_of(HUGE, st.floats(2 * WALL_TOL, L - 2 * WALL_TOL),
                     st.floats(L + 2 * WALL_TOL, 1e3), st.floats(-1e3, -2 * WALL_TOL))


def spoil_contact_values(draw, contacts: list, defects: set[str], i: int, yl: float) -> None:
    """The value and name defects of ``defects``, made in ``contacts`` (in place); ``i``
    is the contact spoilt where one contact is."""
    if "too_high" in defects:
        contacts[draw(st.integers(0, 1))][1][1] = draw(st.one_of(
            HUGE.filter(lambda v: abs(v) > MAX_HEIGHT), st.floats(1.01e6, 1e12)))
    if "too_far" in defects:
        contacts[1][1][1] = yl + draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(0.6, 1e5))
    if "nonfinite_point" in defects:
        contacts[i][1][draw(st.integers(0, 2))] = draw(NONFINITE)
    if "nonfinite_force" in defects:
        contacts[i][2][draw(st.integers(0, 2))] = draw(NONFINITE)
    if "off_wall" in defects:
        contacts[i][1][0] = draw(off_wall_x())
    if "off_plane" in defects:
        contacts[i][1][2] = draw(st.one_of(HUGE, st.floats(2 * WALL_TOL, 1e3))) \
            * draw(st.sampled_from([-1.0, 1.0]))
    if "one_wall" in defects:
        x = draw(st.sampled_from([0.0, L]))
        for c in contacts:
            c[1][0] = x
    if "unknown_limb" in defects:
        contacts[i][0] = draw(junk(LIMBS))
    if "twice" in defects:
        contacts[(i + 1) % len(contacts)][0] = contacts[i][0]


def spoil_structure(draw, contacts: list, defects: set[str], frame: str):
    """The structural defects of ``defects``: (contacts, number of transforms and of
    wrenches to give (None: as many as contacts), frame)."""
    n_transforms = n_wrenches = None
    if "few" in defects:
        contacts = contacts[:draw(st.integers(0, 1))]
    if "transforms" in defects:
        n_transforms = draw(st.integers(0, 5).filter(lambda n: n != len(contacts)))
    if "wrenches" in defects:
        n_wrenches = draw(st.integers(1, 5).filter(lambda n: n != len(contacts)))
    if "frame" in defects:
        frame = draw(junk_frame())
    return contacts, n_transforms, n_wrenches, frame


def stance_message_of(contacts: list, frame: str, n_transforms: int | None,
                      n_wrenches: int | None) -> MultiDOFJointState:
    """The stance message of ``contacts``, with ``n_transforms`` points and ``n_wrenches``
    forces if given (padded or cut)."""
    msg = MultiDOFJointState()
    msg.header.frame_id = frame
    msg.joint_names = [c[0] for c in contacts]
    points = [c[1] for c in contacts]
    if n_transforms is not None:
        points = (points + [[0.0, 0.0, 0.0]] * 5)[:n_transforms]
    for p in points:
        msg.transforms.append(Transform(translation=Vector3(x=p[0], y=p[1], z=p[2])))
    forces = [c[2] for c in contacts] if contacts and contacts[0][2] is not None else []
    if n_wrenches is not None:
        forces = (forces + [[1.0, 0.0, 0.0]] * 5)[:n_wrenches]
    for f in forces:
        msg.wrench.append(Wrench(force=Vector3(x=f[0], y=f[1], z=f[2])))
    return msg


@st.composite
def stance_cases(draw, primary: str | None):
    """(message, defects, contacts) - contacts as [limb, [x, y, z], force or None]."""
    left, right, third = draw(st.permutations(LIMBS))
    yl = draw(st.sampled_from([0.0, 0.25, -0.1]))
    h = draw(st.sampled_from([0.0, 0.03, -0.05]))
    jitter = st.floats(-WALL_TOL / 2, WALL_TOL / 2)
    contacts = [[left, [draw(jitter), yl, 0.0], None],
                [right, [L + draw(jitter), yl + h, draw(jitter)], None]]
    defects = with_secondary(draw, primary, STANCE_DEFECTS)
    if draw(st.booleans()) and not defects & {"too_high", "too_far"}:
        # a limb being placed, on either wall (which one is loaded: forces, previous, lower)
        contacts.append([third, [draw(st.sampled_from([0.0, L])),
                                 yl + draw(st.sampled_from([-0.05, 0.05])), 0.0], None])
    if draw(st.booleans()) or "nonfinite_force" in defects:
        for c in contacts:
            c[2] = [draw(st.floats(-100, 100)) for _ in range(3)]
    frame = draw(st.sampled_from(["world", ""]))
    # value defects first, structural ones after (each leaves at least one defect standing)
    i = draw(st.integers(0, len(contacts) - 1))
    spoil_contact_values(draw, contacts, defects, i, yl)
    contacts, n_transforms, n_wrenches, frame = spoil_structure(draw, contacts, defects, frame)
    return stance_message_of(contacts, frame, n_transforms, n_wrenches), defects, contacts


def check_stance(node, case) -> str:
    msg, defects, contacts = case
    before, gen = node._stance, node._generation
    out, lines = call(node, node.on_stance, msg)
    assert out is None
    if defects:
        result = assert_refused(lines, {STANCE_DEFECTS[d] for d in defects})
        assert node._stance is before and node._generation == gen  # the last good stance
    else:
        result = outcome("taken")
        assert not refusals(lines)
        st_ = node._stance
        by_limb = {c[0]: c[1] for c in contacts}
        assert abs(by_limb[st_.left][0]) <= WALL_TOL and abs(by_limb[st_.right][0] - L) <= WALL_TOL
        assert (st_.y_left, st_.y_right) == (by_limb[st_.left][1], by_limb[st_.right][1])
    # ~/get_force_workspace serves the FW of the stance the node holds, whatever came in
    resp, lines = call(node, node.srv_get_map, GetMap.Request(), GetMap.Response())
    assert not refusals(lines)
    active = node.wait_active()
    assert active.stance is node._stance
    assert resp.map.info.width == active.grid.data.shape[1] > 0
    assert resp.map.info.origin.position.y == pytest.approx(active.grid.origin[1])
    return result


@pytest.mark.parametrize("primary", [None, *sorted(STANCE_DEFECTS)])
def test_stance_messages(node, primary):
    n = VALID_EXAMPLES if primary is None else DEFECT_EXAMPLES
    seen = fuzz(stance_cases(primary), n, lambda case: check_stance(node, case))
    if primary is None:
        assert set(seen) == {"taken"}, seen
    else:
        assert f"refused: {STANCE_DEFECTS[primary]}" in seen, seen


def test_stance_fuzz_leaves_a_node_that_plans_correctly(node):
    assert_still_plans_correctly(node)


# ================================================================= load
LOAD_DEFECTS = {"nonfinite": r"load has a non-finite component",
                "frame": r"load in frame .*must be in 'world'"}
NOTHING_FEASIBLE = r"load refused: load .* makes every configuration of .* infeasible; keeping"
#: A load with a component beyond the robot model's limit (1e9 SI) is refused at once.
BEYOND_MODEL = r"load refused: load .* is beyond the robot model: magnitude above the limit"
#: Valid loads (N, N, N m): the weight, lighter, sideways with a moment, none; and absurd
#: ones under which nothing is feasible (refused once their FW shows it, or at once when
#: beyond the robot model's limit).
FEASIBLE_LOADS = [(0.0, -ROBOT.W, 0.0), (0.0, -20.0, 0.0), (3.0, -30.0, 0.2), (0.0, -0.0, -0.0)]
ABSURD_LOADS = [(0.0, -1e5, 0.0), (1e300, 0.0, 0.0), (0.0, -1e300, 0.0), (0.0, 0.0, 1e300)]


@st.composite
def load_cases(draw, primary: str | None):
    fx, fy, mz = draw(st.sampled_from(ABSURD_LOADS if primary == "valid:absurd" else
                                      FEASIBLE_LOADS if primary == "valid:feasible" else
                                      FEASIBLE_LOADS + ABSURD_LOADS))
    comps = [fx, fy, draw(st.one_of(st.just(0.0), FINITE)),  # out of plane: ignored
             draw(st.one_of(st.just(0.0), FINITE)), draw(st.one_of(st.just(0.0), FINITE)), mz]
    defects = with_secondary(draw, primary, LOAD_DEFECTS)
    frame = draw(st.sampled_from(["world", ""]))
    if "nonfinite" in defects:
        for k in draw(st.sets(st.integers(0, 5), min_size=1)):
            comps[k] = draw(NONFINITE)
    if "frame" in defects:
        frame = draw(junk_frame())
    msg = WrenchStamped()
    msg.header.frame_id = frame
    msg.wrench.force = Vector3(x=comps[0], y=comps[1], z=comps[2])
    msg.wrench.torque = Vector3(x=comps[3], y=comps[4], z=comps[5])
    return msg, defects, (fx, fy, mz)


def check_load(node, case) -> str:
    msg, defects, load = case
    reset(node)
    before, good = node._load, node._good_load
    k = len(node.rec)
    out, lines = call(node, node.on_load, msg)
    assert out is None
    if defects:
        assert node._load == before
        return assert_refused(lines, {LOAD_DEFECTS[d] for d in defects})
    if max(abs(v) for v in load) > MAX_MAGNITUDE:  # no FW is built for it
        assert node._load == before and node.wait_active().job.load == before
        return assert_refused(lines, {BEYOND_MODEL})
    assert not refusals(lines)
    active = node.wait_active(timeout=30)  # the load's FW, or the last good load's again
    lines = node.rec.since(k)
    assert node.counters["bugs"] == 0 and not any("BUG" in s for s in lines)
    assert active.feasible > 0  # never a FW without a feasible cell because of a load
    weight = load[0] == 0 and load[2] == 0 and load[1] == -ROBOT.W
    if active.job.load == (None if weight else tuple(map(float, load))):
        assert not refusals(lines)
        return outcome("taken")
    # nothing feasible under it: refused, the last good load kept
    assert active.job.load == good == node._load
    return assert_refused(lines, {NOTHING_FEASIBLE})


@pytest.mark.parametrize("primary", ["valid:feasible", "valid:absurd", *sorted(LOAD_DEFECTS)])
def test_load_messages(node, primary):
    n = VALID_EXAMPLES if is_valid(primary) else 2 * DEFECT_EXAMPLES
    seen = fuzz(load_cases(primary), n, lambda case: check_load(node, case))
    if primary == "valid:feasible":
        assert set(seen) == {"taken"}, seen
    elif primary == "valid:absurd":
        assert f"refused: {NOTHING_FEASIBLE}" in seen, seen
        assert set(seen) <= {f"refused: {NOTHING_FEASIBLE}", f"refused: {BEYOND_MODEL}"}, seen
    else:
        assert f"refused: {LOAD_DEFECTS[primary]}" in seen, seen


def test_load_fuzz_leaves_a_node_that_plans_correctly(node):
    assert_still_plans_correctly(node)


# ================================================================= joint_states
JOINT_DEFECTS = {
    "nonfinite": r"joint state has a non-finite position",
    "mismatched": r"joint state names \d+ joints but gives \d+ positions",
    "twice": r"joint state names a joint twice",
    "unknown_names": r"joint state names no joint of the robot",
    "q_frame": r"joint state gives q1, q2 in frame .*not a stance chart",
}
KNOWN_JOINTS = robot_joint_names(LIMBS)
#: The library refuses the reading (loop not closed, other pose): so must the node.
LIBRARY_REFUSES = "refused: as the library refuses the reading"


@st.composite
def joint_cases(draw, primary: str | None):
    """(message, defects) for the reference stance."""
    kind = primary[len("valid:"):] if is_valid(primary) else draw(
        st.sampled_from(["angles", "chart_q", "inconsistent"]))
    fw = library_fw()
    if kind == "angles":  # the mock's kind: the pair's three joint angles
        r = reading_of(START_STANCE, fw.model,
                       planner.resolve_body(fw, draw(st.sampled_from(FEASIBLE_BODIES))))
        names, pos, frame = list(r.names), list(r.positions), ""
    elif kind == "chart_q":
        names, frame = ["q1", "q2"], CHART
        pos = [draw(st.one_of(st.floats(-4, 4), FINITE)) for _ in range(2)]
    else:  # well-formed, but the angles need not close the loop
        names, frame = list(START_STANCE.joint_names), ""
        pos = [draw(st.one_of(st.floats(-4, 4), HUGE)) for _ in range(3)]
    if draw(st.booleans()):  # other joints on the topic (a gripper's): ignored
        extra = draw(st.lists(junk(KNOWN_JOINTS | set(names)), max_size=3, unique=True))
        names += extra
        pos += [draw(FINITE) for _ in extra]
    perm = draw(st.permutations(range(len(names))))
    names, pos = [names[i] for i in perm], [pos[i] for i in perm]
    defects = with_secondary(draw, primary, JOINT_DEFECTS)
    if "unknown_names" in defects:
        names = draw(st.lists(junk(KNOWN_JOINTS), max_size=4, unique=True))
        pos = [draw(FINITE) for _ in names]
        defects.discard("q_frame")
    if "q_frame" in defects:
        names, pos, frame = ["q1", "q2"], [0.1, 0.2], draw(st.one_of(
            junk_frame(), st.builds(lambda a, b: f"stance/{a}-{b}", limb_junk(), limb_junk())))
    if "nonfinite" in defects:
        if pos:
            pos[draw(st.integers(0, len(pos) - 1))] = draw(NONFINITE)
        else:
            defects.discard("nonfinite")
    if "twice" in defects:
        if names:
            names.append(names[0])
            pos.append(0.0)
        else:
            defects.discard("twice")
    if "mismatched" in defects:
        pos = (pos + [0.0] * 6)[:draw(st.integers(0, 6).filter(lambda n: n != len(names)))]
    if not is_valid(primary) and not defects:  # nothing left to break: no names at all
        names, pos = [], []
        defects.add("unknown_names")
    msg = JointState()
    msg.header.frame_id = frame
    msg.name = names
    msg.position = pos
    msg.velocity = draw(st.lists(st.one_of(FINITE, NONFINITE), max_size=4))  # not used
    msg.effort = draw(st.lists(st.one_of(FINITE, NONFINITE), max_size=4))
    return msg, defects


def check_joint_state(node, case) -> str:
    msg, defects = case
    reset(node)
    before = node._joint
    out, lines = call(node, node.on_joint_states, msg)
    assert out is None
    if defects:
        assert node._joint is before  # the last good joint state
        return assert_refused(lines, {JOINT_DEFECTS[d] for d in defects})
    assert not refusals(lines)
    reading = node._joint
    assert reading == joint_state_from_msg(msg)
    # a plan from the current joint state starts exactly there, or is refused with the reason
    active = node.wait_active()
    req = plan_request_to_msg(PlanRequest(None, Endpoint("world", *DEMO_GOAL)))
    resp, lines = call(node, node.srv_plan, req, GetPlan.Response())
    try:
        q0 = q_from_reading(reading, active.stance, active.model, node.settings.loop_tolerance)
    except Exception as exc:
        assert len(resp.plan.poses) == 0
        assert_refused(lines, {re.escape(str(exc))})
        return outcome(LIBRARY_REFUSES)
    cp = chart_path_from_msg(resp.plan)
    if not cp.points:
        return assert_refused(lines, PLANNER_REASONS)
    qs = np.array([p.q for p in cp.points])
    assert np.max(np.abs(wrapped_difference(qs[0], wrap_into(active.model, q0)))) < 1e-9
    assert margin.feasible(active.model, qs).all()
    return outcome("taken, and a plan from it answered")


@pytest.mark.parametrize("primary", ["valid:angles", "valid:chart_q", "valid:inconsistent",
                                     *sorted(JOINT_DEFECTS)])
def test_joint_state_messages(node, primary):
    n = VALID_EXAMPLES if is_valid(primary) else DEFECT_EXAMPLES
    seen = fuzz(joint_cases(primary), n, lambda case: check_joint_state(node, case))
    if primary == "valid:angles":  # the mock's kind, at feasible configurations
        assert set(seen) == {"taken, and a plan from it answered"}, seen
    elif primary == "valid:inconsistent":  # random angles seldom close the loop
        assert LIBRARY_REFUSES in seen, seen
    elif primary == "valid:chart_q":  # random q: mostly infeasible starts
        assert seen, seen
    else:
        assert f"refused: {JOINT_DEFECTS[primary]}" in seen, seen


def test_joint_state_fuzz_leaves_a_node_that_plans_correctly(node):
    assert_still_plans_correctly(node)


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
                                                 "tolerance")}, **CLIMB_ONLY}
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
    ``answerable``: a feasible body position of the mock's component, or its q."""
    z = draw(st.one_of(st.just(0.0), FINITE))  # z is not used (it must be finite)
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
    for ps, (frame, x, y, z) in ((req.goal, goal), (req.start, start)):
        ps.header.frame_id = frame
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = x, y, z
    req.tolerance = tol
    return req, defects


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
        assert model.body_position(qs[0]) == pytest.approx(
            [s.pose.position.x, s.pose.position.y], abs=1e-6)
    else:
        q0 = wrap_into(model, np.array([s.pose.position.x, s.pose.position.y]))
        assert np.max(np.abs(wrapped_difference(qs[0], q0))) < 1e-9
    if g.header.frame_id == "world":
        goal_body = np.array([g.pose.position.x, g.pose.position.y])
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
