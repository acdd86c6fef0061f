"""Issue 14 ("Reliability, second round"), the node's side, on a node inside the test process.

Every test injects what it needs (a stance change inside the planner call, a barrier inside
a counter, a tampered climb, a crafted cache file) instead of relying on timing:

* item 1: a plan whose stance changed while it was planned is planned again on the new FW,
  or answered empty with ``(stance_changed)``; the same for climbs;
* item 2: contact jitter below ``stance_tolerance`` (with ``stance_hysteresis``) and load
  noise below ``load_tolerance_*`` are the same stance and load; the disk cache bounds are
  node parameters and /diagnostics says how full it is;
* item 3: size-like parameters have lower bounds, the config file loader refuses huge and
  duplicate-key files, a cache file that would decompress past ``cache.max_file_bytes`` is
  ignored and the FW rebuilt;
* item 6: a joint state that does not close the loop is refused; a plan interrupted by the
  node's shutdown is no bug;
* item 7: counters are updated under a lock;
* item 8: a climb failing re-verification in a segment or at a transfer is not sent, and
  the LP route catches it even when the closed-form check is fooled.
"""

from __future__ import annotations

import dataclasses
import threading
import types
import zipfile

import numpy as np
import pytest
from inproc import start_node, stop_node
from nav_msgs.srv import GetPlan
from rclpy.parameter import Parameter

import fws_planner.ros.services as services_mod
from fws_planner.exceptions import InputError, ParameterError
from fws_planner.planning import planner
from fws_planner.planning.chart_path import ChartPath
from fws_planner.planning.stance import Contact
from fws_planner.planning.verify import verify_path
from fws_planner.ros.harness import ROBOT, START_BODY, load_msg
from fws_planner.ros.node_demo import DEMO_GOAL
from fws_planner.ros.settings import config_defaults, default_values, settings_from
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.joints import joint_state_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

L = ROBOT.L


@pytest.fixture
def node(tmp_path):
    n, ctx = start_node(tmp_path / "cache")
    yield n
    stop_node(n, ctx)


def stance_message(y_right: float = 0.0, y_left: float = 0.0):
    return contacts_to_msg([Contact("limb1", (0.0, y_left, 0.0)),
                            Contact("limb2", (L, y_right, 0.0))])


def world_request(start=START_BODY, goal=DEMO_GOAL):
    return plan_request_to_msg(PlanRequest(Endpoint("world", *start), Endpoint("world", *goal)))


def fake_planner(**overrides):
    """The planner module with some functions replaced."""
    fake = types.SimpleNamespace(**{k: getattr(planner, k) for k in dir(planner)
                                    if not k.startswith("__")})
    for k, v in overrides.items():
        setattr(fake, k, v)
    return fake


def published(node, monkeypatch) -> list[ChartPath]:
    """The plans the node publishes from now on."""
    sent: list[ChartPath] = []
    monkeypatch.setattr(node, "_publish_plan", lambda cp, holds_used=None: sent.append(cp))
    return sent


# ================================================================= item 1
def test_a_stance_change_during_planning_is_planned_again_on_the_new_fw(node, monkeypatch):
    node.on_stance(stance_message(0.0))
    node.wait_active()
    sent = published(node, monkeypatch)
    fws = []

    def plan_then_move(fw, *a, **k):
        fws.append(fw)
        path = planner.plan(fw, *a, **k)
        if len(fws) == 1:  # the robot's stance changes while the first plan is made
            node.on_stance(stance_message(0.03))
        return path
    monkeypatch.setattr(services_mod, "planner", fake_planner(plan=plan_then_move))
    resp = node.srv_plan(world_request(), GetPlan.Response())
    assert len(fws) == 2 and fws[0].model.params.h == 0.0
    assert fws[1].model.params.h == pytest.approx(0.03)
    assert len(resp.plan.poses) >= 2 and len(sent) == 1
    cp = chart_path_from_msg(resp.plan)
    model = node.wait_active().model  # the stance that holds now
    assert model.params.h == pytest.approx(0.03)
    assert verify_path(model, np.unwrap(np.array([p.q for p in cp.points]), axis=0), 16) > 0
    assert any("changed while planning" in s for s in node.rec.lines)


def test_a_stance_changing_during_every_plan_is_answered_empty_with_the_reason(node,
                                                                               monkeypatch):
    node.on_stance(stance_message(0.0))
    node.wait_active()
    sent = published(node, monkeypatch)
    heights = iter([0.01, 0.02, 0.03, 0.04, 0.05])

    def plan_then_move(fw, *a, **k):
        path = planner.plan(fw, *a, **k)
        node.on_stance(stance_message(next(heights)))
        return path
    monkeypatch.setattr(services_mod, "planner", fake_planner(plan=plan_then_move))
    resp = node.srv_plan(world_request(), GetPlan.Response())
    assert len(resp.plan.poses) == 0 and not sent
    assert any("(stance_changed)" in s for s in node.rec.lines)
    assert node.counts()["bugs"] == 0


def test_a_climb_whose_stance_changes_while_planned_is_not_sent_for_the_old_one(node,
                                                                                monkeypatch):
    node.on_stance(stance_message(0.0))
    node.wait_active()
    sent = published(node, monkeypatch)
    starts = []
    real = services_mod.climb_path

    def climb_then_move(model, stance, *a, **k):
        starts.append(stance.h)
        out = real(model, stance, *a, **k)
        if len(starts) == 1:
            node.on_load(load_msg(0.0, -30.0))  # a new load while the climb was planned
        return out
    monkeypatch.setattr(services_mod, "climb_path", climb_then_move)
    req = plan_request_to_msg(PlanRequest(Endpoint("world", *START_BODY),
                                          Endpoint("world", 0.15, 0.30)))
    resp = node.srv_plan_climb(req, GetPlan.Response())
    assert len(starts) == 2
    assert len(sent) <= 1 and len(resp.plan.poses) == sum(len(c) for c in sent)
    assert node.wait_active().job.load == (0.0, -30.0, 0.0)


# ================================================================= item 2
def test_contact_jitter_below_the_tolerance_is_one_stance(node):
    rng = np.random.default_rng(3)
    node.on_stance(stance_message(0.0))
    first = node.wait_active()
    generation = node._generation
    for _ in range(300):  # 20 um of sensor noise on both contacts
        dl, dr = rng.uniform(-20e-6, 20e-6, 2)
        node.on_stance(stance_message(dr, dl))
    assert node._generation == generation and node.wait_active() is first
    assert node.counts()["builds"] == 1
    assert len(list((node._cache.directory).glob("*.npz"))) <= 1


def test_stance_hysteresis_leaves_late_and_returns_to_a_held_stance(node):
    node.on_stance(stance_message(0.0))
    a = node._stance
    node.on_stance(stance_message(0.0012))  # past the tolerance, within + hysteresis: held
    assert node._stance is a
    node.on_stance(stance_message(0.002))  # past both: a new stance
    b = node._stance
    assert b is not a and b.y_right == pytest.approx(0.002)
    node.on_stance(stance_message(0.0012))  # within tolerance + hysteresis of b: b stays
    assert node._stance is b
    node.on_stance(stance_message(0.004))  # a third stance
    node.on_stance(stance_message(0.0005))  # within the tolerance of a: back to a itself
    assert node._stance is a


def test_load_noise_below_the_tolerance_is_one_load(node):
    node.on_stance(stance_message(0.0))
    node.wait_active()
    generation = node._generation
    rng = np.random.default_rng(5)
    for _ in range(200):
        fx, fy = rng.uniform(-0.3, 0.3, 2)
        node.on_load(load_msg(fx, -ROBOT.W + fy, rng.uniform(-0.03, 0.03)))
    assert node._generation == generation and node._load is None
    node.on_load(load_msg(0.0, -20.0))
    assert node._generation == generation + 1


def test_disk_cache_bounds_are_parameters_and_diagnostics_say_how_full(tmp_path):
    n, ctx = start_node(tmp_path / "cache", **{"cache.max_files": 2,
                                              "cache.max_bytes": 64 << 20})
    try:
        assert (n._cache.max_disk_files, n._cache.max_disk_bytes) == (2, 64 << 20)
        for h in (0.0, 0.01, 0.02):
            n.on_stance(stance_message(h))
            n.wait_active()
        values = n.diagnostics()[0].values
        assert values["fw_cache.disk_files"] == "2" and values["fw_cache.disk_max_files"] == "2"
        assert float(values["fw_cache.disk_fraction"]) == pytest.approx(1.0)
        assert int(values["fw_cache.disk_evicted"]) >= 1
        assert n.set_parameters([Parameter("cache.max_files", value=5)])[0].successful
        assert n._cache.max_disk_files == 5
        assert not n.set_parameters([Parameter("cache.max_files", value=0)])[0].successful
    finally:
        stop_node(n, ctx)


# ================================================================= item 3
@pytest.mark.parametrize("name,value,limit", [
    ("spacing", 1e-9, "MIN_VALUES['spacing']"),
    ("map_resolution", 1e-7, "MIN_VALUES['map_resolution']"),
    ("climb.resolution", 1e-6, "MIN_VALUES['climb.resolution']"),
    ("climb.foothold_spacing", 1e-9, "MIN_VALUES['climb.foothold_spacing']"),
    ("climb.foothold_spacing", 0.002, "MAX_FOOTHOLDS"),
    ("stance_tolerance", 1.0, "MAX_TOLERANCES['stance_tolerance']"),
])
def test_size_like_parameters_are_bounded(name, value, limit):
    with pytest.raises(ParameterError, match=r"^parameter .*refused: .*" + limit.replace(
            "[", r"\[").replace("]", r"\]")) as info:
        settings_from({**default_values(), name: value})
    assert "\n" not in str(info.value)


def test_a_node_refuses_a_tiny_spacing_at_once(node):
    r = node.set_parameters([Parameter("spacing", value=1e-9)])[0]
    assert not r.successful and "at least 0.001" in r.reason
    assert node.settings.spacing == planner.DEFAULT_SPACING


@pytest.mark.parametrize("text,why", [("fws_planner:\n  ros__parameters:\n    depth: 6\n"
                                       "    depth: 7\n", "given twice"),
                                      ("# " + "9" * (2 << 20) + "\n", "larger than|bytes")])
def test_the_config_file_loader_refuses_duplicate_keys_and_huge_files(tmp_path, text, why):
    f = tmp_path / "p.yaml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=why) as info:
        config_defaults("fws_planner", f)
    assert "\n" not in str(info.value)


def test_a_cache_file_that_would_decompress_too_far_is_ignored_and_rebuilt(tmp_path):
    first, ctx = start_node(tmp_path / "cache")
    try:
        first.on_stance(stance_message(0.0))
        good = first.wait_active()
        (path,) = first._cache.directory.glob("fw-*.npz")
    finally:
        stop_node(first, ctx)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:  # 2 MB of zeros, ~2 kB
        z.writestr("d_star.npy", b"\0" * (2 << 20))
    n, ctx = start_node(tmp_path / "cache", **{"cache.max_file_bytes": 1 << 20})
    try:
        n.on_stance(stance_message(0.0))
        active = n.wait_active()
        assert not active.hit and active.feasible == good.feasible
    finally:
        stop_node(n, ctx)


# ================================================================= item 6
def test_a_joint_state_that_does_not_close_the_loop_is_refused(node):
    node.on_stance(stance_message(0.0))
    active = node.wait_active()
    from fws_planner.planning.stance import reading_of

    q = planner.resolve_body(active.fw, START_BODY)
    good = reading_of(active.stance, active.model, q)
    node.on_joint_states(joint_state_to_msg(good))
    kept = node._joint
    bad = type(good)(good.names, tuple(v + 0.2 for v in good.positions), good.frame)
    node.on_joint_states(joint_state_to_msg(bad))
    assert node._joint is kept
    lines = [s for s in node.rec.lines if "joint_states refused" in s]
    assert len(lines) == 1 and "do not close the loop" in lines[0]


def test_a_plan_cut_short_by_shutdown_is_no_bug(node, monkeypatch):
    node.on_stance(stance_message(0.0))
    node.wait_active()

    def interrupted(*a, **k):
        node.close()  # SIGINT arrives while planning
        raise RuntimeError("executor shut down")
    monkeypatch.setattr(services_mod, "planner", fake_planner(plan=interrupted))
    resp = node.srv_plan(world_request(), GetPlan.Response())
    assert len(resp.plan.poses) == 0
    assert not any(s.startswith("BUG") for s in node.rec.lines)
    assert node.counts()["bugs"] == 0


# ================================================================= item 7
class RacyCounters(dict):
    """Counters whose read waits (up to 1 s) for a second reader: two unlocked ``+=`` then
    both read the same value and one update is lost."""

    def __init__(self, *a):
        super().__init__(*a)
        self.barrier = threading.Barrier(2, timeout=1.0)

    def __getitem__(self, key):
        value = super().__getitem__(key)
        try:
            self.barrier.wait()
        except threading.BrokenBarrierError:
            pass
        return value


def test_counters_updated_from_two_threads_lose_no_count(node):
    node.counters = RacyCounters(node.counters)
    threads = [threading.Thread(target=node.refuse, args=("plan", InputError("x")))
               for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert dict.__getitem__(node.counters, "plans_refused") == 2


# ================================================================= item 8
def climb_request():
    return plan_request_to_msg(PlanRequest(Endpoint("world", *START_BODY),
                                           Endpoint("world", 0.15, 0.30)))


def spoil(cp: ChartPath, index: int) -> ChartPath:
    """``cp`` with waypoint ``index`` moved to an infeasible configuration of its chart."""
    points = list(cp.points)
    points[index] = dataclasses.replace(points[index], q=(3.0, 3.0))
    return ChartPath(tuple(points), cp.joint_names)


@pytest.mark.parametrize("where", ["segment", "transfer"])
@pytest.mark.parametrize("fooled", [False, True])
def test_a_climb_failing_reverification_is_not_sent(node, monkeypatch, where, fooled):
    node.on_stance(stance_message(0.0))
    node.wait_active()
    sent = published(node, monkeypatch)
    real = services_mod.climb_path

    def tampered(*a, **k):
        cp, parts = real(*a, **k)
        transfers = cp.transfers()
        assert transfers, "the climb needs a transfer"
        i = transfers[0] if where == "transfer" else max(1, transfers[0] // 2)
        return spoil(cp, i), parts
    monkeypatch.setattr(services_mod, "climb_path", tampered)
    if fooled:  # the closed-form check says yes to everything: the LP route must catch it
        monkeypatch.setattr(services_mod, "planner", fake_planner(verify_path=lambda *a, **k: 1.0))
    resp = node.srv_plan_climb(climb_request(), GetPlan.Response())
    assert len(resp.plan.poses) == 0 and not sent
    bug = [s for s in node.rec.lines if s.startswith("BUG in plan_climb")]
    assert len(bug) == 1 and "re-verification" in bug[0]
    if fooled:
        assert "LP route" in bug[0]


# ================================================================= issue 12: certified only
def test_a_plan_that_is_not_certified_is_not_sent(node, monkeypatch):
    import dataclasses

    node.on_stance(stance_message(0.0))
    node.wait_active()
    sent = published(node, monkeypatch)

    def uncertified(fw, *a, **k):
        return dataclasses.replace(planner.plan(fw, *a, **k), certified=False)
    monkeypatch.setattr(services_mod, "planner", fake_planner(plan=uncertified))
    resp = node.srv_plan(world_request(), GetPlan.Response())
    assert len(resp.plan.poses) == 0 and not sent
    assert any("not certified" in s for s in node.rec.lines)
    assert node.counts()["bugs"] == 0
    monkeypatch.setattr(services_mod, "planner", planner)
    assert len(node.srv_plan(world_request(), GetPlan.Response()).plan.poses) >= 2
