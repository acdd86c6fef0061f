"""Shared parts of the adapter fuzz tests (test_fuzz_inputs.py, test_fuzz_requests.py):
the node inside the test process, the reference state, strategies and checks.

Adapter fuzzing (issue 7, item 2): hypothesis-made messages for every input of the node.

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
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument
from inproc import start_node, stop_node
from nav_msgs.srv import GetMap, GetPlan
from sensor_msgs.msg import JointState

from fws_planner.core.angles import wrapped_difference
from fws_planner.core.tree import build_force_workspace
from fws_planner.planning import planner
from fws_planner.planning.stance import (
    LIMBS,
    Stance,
    parse_chart,
    reading_of,
)
from fws_planner.ros.harness import NODE_DEPTH, ROBOT, START_BODY, START_STANCE, model_of
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.joints import joint_state_to_msg
from msg_adapters.load import load_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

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
def fuzz_node(tmp_path_factory):
    """The node of a fuzz module (a generator for its module-scoped ``node`` fixture)."""
    # exact stances and loads (no tolerance): every valid message is taken as it is
    # (the tolerances are test_node_reliability.py's)
    n, ctx = start_node(tmp_path_factory.mktemp("fuzz") / "cache", build_timeout=5.0,
                        stance_tolerance=0.0, stance_hysteresis=0.0,
                        load_tolerance_force=0.0, load_tolerance_moment=0.0)
    try:
        reset(n)
        yield n
    finally:
        stop_node(n, ctx)


REF_FW = {}


def library_fw(h: float = 0.0):
    if h not in REF_FW:
        model = model_of(Stance("limb1", "limb2", 0.0, h))
        REF_FW[h] = build_force_workspace(model, depth=NODE_DEPTH)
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


