"""Adapter fuzzing (issue 7, item 2) of the node's inputs: stance, load, joint_states.

See test/ros/fuzzkit.py for what every example checks.
"""

from __future__ import annotations

import re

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
    WALL_TOL,
    L,
    assert_refused,
    assert_still_plans_correctly,
    call,
    fuzz,
    fuzz_node,
    is_valid,
    junk,
    junk_frame,
    library_fw,
    limb_junk,
    outcome,
    refusals,
    reset,
    with_secondary,
)
from geometry_msgs.msg import Transform, Vector3, Wrench, WrenchStamped
from hypothesis import strategies as st
from nav_msgs.srv import GetMap, GetPlan
from sensor_msgs.msg import JointState, MultiDOFJointState

from fws_planner.core import margin
from fws_planner.core.angles import wrap_into, wrapped_difference
from fws_planner.core.params import MAX_MAGNITUDE
from fws_planner.exceptions import InputError
from fws_planner.planning import planner
from fws_planner.planning.stance import (
    LIMBS,
    q_from_joint_angles,
    q_from_reading,
    reading_of,
)
from fws_planner.ros.harness import ROBOT, START_STANCE, model_of
from fws_planner.ros.inputs import MAX_HEIGHT, robot_joint_names
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.joints import joint_state_from_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(600)]


@pytest.fixture(scope="module")
def node(tmp_path_factory):
    """A node in this process for the module's examples (:func:`fuzzkit.fuzz_node`)."""
    yield from fuzz_node(tmp_path_factory)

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
    forces if given (padded or cut). Points and forces are planar, [x, height, off the
    plane]; the message carries them in REP-103 world, (x, off the plane, height)."""
    msg = MultiDOFJointState()
    msg.header.frame_id = frame
    msg.joint_names = [c[0] for c in contacts]
    points = [c[1] for c in contacts]
    if n_transforms is not None:
        points = (points + [[0.0, 0.0, 0.0]] * 5)[:n_transforms]
    for p in points:
        msg.transforms.append(Transform(translation=Vector3(x=p[0], y=p[2], z=p[1])))
    forces = [c[2] for c in contacts] if contacts and contacts[0][2] is not None else []
    if n_wrenches is not None:
        forces = (forces + [[1.0, 0.0, 0.0]] * 5)[:n_wrenches]
    for f in forces:
        msg.wrench.append(Wrench(force=Vector3(x=f[0], y=f[2], z=f[1])))
    return msg


@st.composite
def stance_cases(draw, primary: str | None):
    """(message, defects, contacts) - contacts as [limb, [x, height, off the plane], force
    or None]."""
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
    assert resp.map.info.origin.position.z == pytest.approx(active.grid.origin[1])  # upright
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
                "frame": r"load in frame .*must be in 'world'",
                "off_plane": r"load (force y|torque about x, z) .* is off the climbing plane"}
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
    # REP-103 world: force (fx, 0, fy), torque (0, -mz, 0); force y and torque x, z leave
    # the climber's x-z plane (refused beyond the adapter's tolerances, 0 here)
    comps = [fx, draw(st.sampled_from([0.0, -0.0])), fy, 0.0, 0.0 - mz, 0.0]
    defects = with_secondary(draw, primary, LOAD_DEFECTS)
    frame = draw(st.sampled_from(["world", ""]))
    if "off_plane" in defects:  # force y, or (for a load of < 100 N) torque about x or z
        k = draw(st.sampled_from([1, 3, 5] if max(abs(fx), abs(fy)) < 100 else [1]))
        comps[k] = draw(st.one_of(st.floats(1.0, 1e6), HUGE.filter(lambda v: abs(v) > 1))) \
            * draw(st.sampled_from([-1.0, 1.0]))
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


#: A well-formed reading of the stance's joints whose angles close no loop: refused.
OPEN_LOOP = r"joint_states refused: joint angles .* (do not close the loop|fit neither pose)"


def opens_the_loop(reading) -> bool:
    """The library closes the loop of these angles in neither pose of the right limb."""
    if not all(n in reading.names for n in START_STANCE.joint_names):
        return False
    th = [reading.value(n) for n in START_STANCE.joint_names]
    for pose in (1, 2):
        try:
            q_from_joint_angles(model_of(START_STANCE, pose), th, 0.002)
            return False
        except InputError:
            pass
    return True


def check_joint_state(node, case) -> str:
    msg, defects = case
    reset(node)
    before = node._joint
    out, lines = call(node, node.on_joint_states, msg)
    assert out is None
    if defects:
        assert node._joint is before  # the last good joint state
        return assert_refused(lines, {JOINT_DEFECTS[d] for d in defects})
    if opens_the_loop(joint_state_from_msg(msg)):  # refused since issue 14, item 6
        assert node._joint is before
        return assert_refused(lines, {OPEN_LOOP})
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
    elif primary == "valid:inconsistent":  # random angles seldom close the loop: refused
        assert f"refused: {OPEN_LOOP}" in seen, seen
    elif primary == "valid:chart_q":  # random q: mostly infeasible starts
        assert seen, seen
    else:
        assert f"refused: {JOINT_DEFECTS[primary]}" in seen, seen


def test_joint_state_fuzz_leaves_a_node_that_plans_correctly(node):
    assert_still_plans_correctly(node)
