"""The planner node inside the test process (callbacks called directly, on a domain apart
from the session's), for what needs control over timing: stale builds, requests waiting
for a build, the build timeout, a plan failing re-verification, an exception inside a
callback, parameter validation, the right limb's pose; and the shipped configuration.

Builds are held by a :class:`GatedCache` (events, not sleeps: issue 14, item 9), so no
test depends on how long a build takes. (Split out of test_node_integration.py.)
"""

from __future__ import annotations

import os
import threading
import types

import pytest
import yaml
from inproc import start_node, stop_node
from nav_msgs.srv import GetPlan
from rclpy.parameter import Parameter

import fws_planner.ros.node as node_mod
import fws_planner.ros.services as services_mod
import fws_planner.ros.settings as settings_mod
from fws_planner.core.params import config_dir
from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import build_force_workspace
from fws_planner.planning import planner
from fws_planner.planning.stance import Contact, reading_of
from fws_planner.ros.harness import (
    NODE_DEPTH,
    ROBOT,
    START_BODY,
    START_STANCE,
    fw_of,
    load_msg,
    model_of,
)
from fws_planner.ros.mock_climber import MOCK_DEFAULTS
from fws_planner.ros.node_demo import DEMO_GOAL
from fws_planner.ros.settings import NODE_DEFAULTS, ROBOT_DEFAULTS, default_values
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.diagnostics import ERROR, OK
from msg_adapters.joints import joint_state_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, plan_request_to_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

L = ROBOT.L
#: Longest a test waits for an event it injected (s): a bound on a hang, not a timing.
HANG = 60.0


def library_fw(stance, pose: int = 1, depth: int = NODE_DEPTH):
    return fw_of(stance, pose, depth)


class GatedCache:
    """A FwCache whose builds wait for :meth:`release` (``started`` is set when one waits).

    Parameters
    ----------
    inner : FwCache
        The node's cache, which builds once released.
    """

    def __init__(self, inner) -> None:
        self.inner, self.calls = inner, 0
        self.started = threading.Event()
        self._gate = threading.Event()

    def get_or_build(self, model, depth, test="default"):
        self.calls += 1
        self.started.set()
        assert self._gate.wait(HANG), "the test never released the build"
        return self.inner.get_or_build(model, depth, test)

    def release(self) -> None:
        """Let every build waiting, and every later one, go on."""
        self._gate.set()

    def invalidate(self):
        return self.inner.invalidate()

    def disk_usage(self):
        return self.inner.disk_usage()

    @property
    def stats(self):
        return self.inner.stats


@pytest.fixture
def inproc(tmp_path):
    node, ctx = start_node(tmp_path / "cache")  # never on the domain of part 1
    node.lines = node.rec.lines
    yield node
    stop_node(node, ctx)


def stance_message(y_right: float = 0.0):
    return contacts_to_msg([Contact("limb1", (0.0, 0.0, 0.0)),
                            Contact("limb2", (L, y_right, 0.0))])


def world_request(start=START_BODY, goal=DEMO_GOAL):
    return plan_request_to_msg(PlanRequest(Endpoint("world", *start), Endpoint("world", *goal)))


def test_a_stale_build_is_dropped_never_served(inproc):
    gate = inproc._cache = GatedCache(inproc._cache)
    inproc.on_stance(stance_message(0.0))
    assert gate.started.wait(HANG)  # the first build is running
    with pytest.raises(Exception, match="still being built"):
        inproc.wait_active(timeout=0.0)
    inproc.on_stance(stance_message(0.02))
    gate.release()
    active = inproc.wait_active(timeout=HANG)
    assert active.stance.h == pytest.approx(0.02)
    assert inproc.counters["stale_dropped"] == 1
    assert any("stale FW build" in s for s in inproc.lines)
    assert active.fw.model.params.h == pytest.approx(0.02)


def test_a_plan_request_waits_for_the_build(inproc):
    gate = inproc._cache = GatedCache(inproc._cache)
    inproc.on_stance(stance_message(0.0))
    assert gate.started.wait(HANG) and inproc._active is None  # building
    waiting = threading.Event()
    wait = inproc._cv.wait

    def wait_then_release(*a, **k):  # the request waits for the build: let it finish
        waiting.set()
        gate.release()
        return wait(*a, **k)
    inproc._cv.wait = wait_then_release
    resp = inproc.srv_plan(world_request(), GetPlan.Response())
    assert waiting.is_set()
    assert len(resp.plan.poses) >= 2


def test_the_build_timeout_gives_an_empty_plan_with_the_reason(inproc):
    assert inproc.set_parameters([Parameter("build_timeout", value=0.1)])[0].successful
    gate = inproc._cache = GatedCache(inproc._cache)  # never released during the request
    inproc.on_stance(stance_message(0.0))
    resp = inproc.srv_plan(world_request(), GetPlan.Response())
    gate.release()
    assert len(resp.plan.poses) == 0
    assert any("(build_timeout)" in s and "still being built" in s for s in inproc.lines)


def test_a_plan_failing_reverification_is_not_sent_and_is_a_bug(inproc, monkeypatch):
    sent = []
    monkeypatch.setattr(inproc.pub_trajectory, "publish", sent.append)
    fake = types.SimpleNamespace(**{k: getattr(planner, k) for k in dir(planner)
                                    if not k.startswith("__")})
    fake.verify_path = lambda *a, **k: -1.0
    monkeypatch.setattr(services_mod, "planner", fake)
    inproc.on_stance(stance_message(0.0))
    resp = inproc.srv_plan(world_request(), GetPlan.Response())
    assert len(resp.plan.poses) == 0 and not sent
    assert any(s.startswith("BUG in plan") and "re-verification" in s for s in inproc.lines)
    monkeypatch.setattr(services_mod, "planner", planner)
    resp = inproc.srv_plan(world_request(), GetPlan.Response())
    assert len(resp.plan.poses) >= 2 and len(sent) == 1


def test_an_exception_inside_a_callback_does_not_escape(inproc, monkeypatch):
    inproc.on_stance(stance_message(0.0))
    inproc.wait_active()

    def boom(*a, **k):
        raise RuntimeError("boom")
    monkeypatch.setattr(node_mod, "derive_stance", boom)
    assert inproc.on_stance(stance_message(0.05)) is None
    assert any(s.startswith("BUG in stance") and "boom" in s for s in inproc.lines)
    monkeypatch.setattr(services_mod.planner, "plan", boom)
    resp = inproc.srv_plan(world_request(), GetPlan.Response())
    assert len(resp.plan.poses) == 0
    (d,) = inproc.diagnostics()  # the bug is the latest news: ERROR, named by full name
    assert d.level == ERROR and "BUG" in d.message and d.name == "/fws_planner: force workspace"
    monkeypatch.undo()
    assert inproc.wait_active().stance.h == 0.0  # the last good stance
    assert len(inproc.srv_plan(world_request(), GetPlan.Response()).plan.poses) >= 2
    (d,) = inproc.diagnostics()  # the fault is gone: back to OK
    assert d.level == OK and d.message == "ready"


def test_parameters_refused_with_a_reason_and_robot_changes_rebuild(inproc):
    inproc.on_stance(stance_message(0.0))
    first = inproc.wait_active()
    for name, value in (("robot.W", -1.0), ("robot.a", float("nan")), ("robot.mu_left", -0.1),
                        ("robot.tau_min", [9.0, 9.0, 9.0]), ("limbs", ["limb1"]),
                        ("left_elbow", "sideways"), ("test", "guess"),
                        ("robot.tau_max", [1.0, 2.0])):
        r = inproc.set_parameters([Parameter(name, value=value)])[0]
        assert not r.successful and r.reason, name
    assert inproc.settings.robot == ROBOT
    assert inproc.set_parameters([Parameter("robot.mu_left", value=0.6)])[0].successful
    assert any("FW cache invalidated" in s for s in inproc.lines)
    second = inproc.wait_active()
    assert second.fw.model.params.mu_left == 0.6 and second is not first
    assert not second.hit


def test_a_load_that_leaves_nothing_feasible_is_refused_and_the_last_good_load_kept(inproc):
    inproc.on_stance(stance_message(0.0))
    good = inproc.wait_active()
    inproc.on_load(load_msg(0.0, -1e5))
    with inproc._cv:  # until the bad load's build is done and the good load restored
        assert inproc._cv.wait_for(lambda: inproc._load is None and inproc._active is not None
                                   and inproc._active.job.load is None, HANG)
    active = inproc.wait_active(timeout=20)
    assert active.job.load is None and active.feasible == good.feasible
    assert any(s.startswith("load refused") and "makes every configuration" in s
               for s in inproc.lines)
    assert inproc.counters["inputs_refused"] == 1
    assert len(inproc.srv_plan(world_request(), GetPlan.Response()).plan.poses) >= 2
    inproc.on_load(load_msg(0.0, -20.0))  # a lighter load is a new, good FW
    lighter = inproc.wait_active(timeout=20)
    assert lighter.job.load == (0.0, -20.0, 0.0) and lighter.feasible > 0


def test_joint_states_showing_the_other_pose_rebuild_the_fw(inproc):
    inproc.on_stance(stance_message(0.0))
    assert inproc.wait_active().model.pose == 1
    m2 = model_of(START_STANCE, 2)
    q = planner.resolve_body(build_force_workspace(m2, depth=4), (0.15, 0.10))
    inproc.on_joint_states(joint_state_to_msg(reading_of(START_STANCE, m2, q)))
    assert inproc.wait_active().model.pose == 2
    assert any("pose P=2" in s for s in inproc.lines)


# ================================================================= config and defaults
def test_the_shipped_config_matches_the_built_in_defaults():
    doc = yaml.safe_load((config_dir() / "fws_planner.yaml").read_text())
    shared = doc["/**"]["ros__parameters"]
    assert {f"robot.{k}": v for k, v in shared["robot"].items()} == {
        f"robot.{k}": v for k, v in ROBOT_DEFAULTS.items() if k in shared["robot"]}
    flat = settings_mod._flatten  # nested sections as dotted names
    node = flat(doc["fws_planner"]["ros__parameters"])
    values = default_values()
    for k, v in node.items():
        assert k in NODE_DEFAULTS, k
        expected = os.path.expanduser(values[k]) if k == "cache.directory" else values[k]
        assert (os.path.expanduser(v) if k == "cache.directory" else v) == expected, k
    mock = flat(doc["fws_mock_climber"]["ros__parameters"])
    for k, v in mock.items():
        assert k in MOCK_DEFAULTS and MOCK_DEFAULTS[k][0] == v, k
    for k in ("limbs", "pose", "left_elbow"):
        assert shared[k] == NODE_DEFAULTS[k][0] == MOCK_DEFAULTS[k][0]


def test_the_mock_defaults_are_a_stance_where_planning_succeeds():
    fw = library_fw(START_STANCE)
    start = planner.resolve_body(fw, START_BODY)
    assert fw.label_at(start[None])[0] == FEASIBLE
    path = planner.plan(fw, start, planner.resolve_body(fw, DEMO_GOAL), weight="margin")
    assert path.min_d_star > 0


def test_shipped_values_are_defaults_that_command_line_parameters_override(tmp_path):
    shipped = settings_mod.config_defaults("fws_planner")
    assert shipped["robot.W"] == ROBOT_DEFAULTS["W"] and shipped["depth"] == NODE_DEPTH
    assert settings_mod.config_defaults("fws_mock_climber")["stance.left_limb"] == "limb1"
    assert settings_mod.config_defaults("fws_planner", tmp_path / "missing.yaml") == {}
    typed = settings_mod.typed_like(0, 0.5)
    assert typed == 0.0 and isinstance(typed, float)
    node, ctx = start_node(args=["prog", "--ros-args", "-p", "depth:=5", "-p",
                                 f"cache.directory:={tmp_path}"])
    try:
        assert node.settings.depth == 5 and node.settings.cache_directory == str(tmp_path)
        assert node.settings.weight == "margin"
    finally:
        stop_node(node, ctx)
