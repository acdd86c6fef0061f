"""Faults (issue 7, item 4), each over real DDS with the node as a ``python -m`` process, each
asserting what survived.

(a) The mock climber SIGKILLed mid-trajectory and restarted (in another stance): while it is
    dead the node keeps its last good stance, FW and joint state and keeps answering; when
    the new robot's state arrives it builds that stance's FW and plans from the new joint
    state, and the new mock executes the plan.
(b) A FW build interrupted by a stance change: the stale build is dropped, never served -
    not to requests waiting for it, not on the latched ~/force_workspace; every answer is
    the new stance's. The node is gated_node.py: its build is held at a gate until the
    test has published the new stance and its requests wait, so the build is interrupted
    because the test says so, not because a deep build is slow. (The in-process
    test_node_inproc.py::test_a_stale_build_is_dropped_never_served drives the same logic
    with a gated cache; this one has real builds, a real process and real messages.)
(c) Truncated, foreign, corrupted and wrong-version files in the node's cache directory:
    each detected (the log says why), rebuilt, not loaded (the map served equals the
    library's), and replaced by a sound file; a sound file next to them is a disk hit.
(d) SIGINT to the node during a build (held at the gate before it starts, or computing
    inside the tree build, again by gated_node.py) and right after one finished: exit
    status 0 within a generous hang bound (the 2 s target is measured in
    benchmarks/bench_node.py), no process left, and every file in the cache directory
    loads (or there is none: a held build has written nothing), no temporary file left.

No fixed sleeps: every wait is for something (a status line, a gate file, a diagnostics
message of the node's own timer), with a timeout only as a hang bound.
"""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest
from gated_node import start_gated
from nav_msgs.srv import GetMap

from fws_planner.core import margin
from fws_planner.core.angles import wrapped_difference
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import FwsError
from fws_planner.planning import planner
from fws_planner.planning.cache import FORMAT_VERSION, FwCache, _checksum, cache_key
from fws_planner.planning.stance import Stance, pose_from_joint_angles, q_from_joint_angles
from fws_planner.ros.client import joint_error
from fws_planner.ros.harness import (
    NODE_DEPTH,
    START_BODY,
    START_STANCE,
    Pair,
    model_of,
    stance_of,
    start_alone,
    start_pair,
)
from fws_planner.ros.node_demo import DEMO_GOAL
from fws_planner.ros.processes import leftover_processes, ros_arguments, ros_env, start_process
from fws_planner.ros.settings import NODE_DEFAULTS
from fws_planner.ros.worker import sheet_grids
from msg_adapters.diagnostics import diagnostics_from_msg
from msg_adapters.grid import SHEET_OF_ELBOW, occupancy_from_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

CHART = START_STANCE.chart


# ----------------------------------------------------------------- the node alone + a client
@pytest.fixture
def alone_factory(tmp_path, launched):
    """start(params) -> a Pair without a mock (the test's client plays the robot); everything
    started is stopped, even on failure."""

    def start(params: dict[str, object], logs: Path | None = None) -> Pair:
        logs = logs or tmp_path
        logs.mkdir(parents=True, exist_ok=True)
        return launched(start_alone, logs, params, client_name="fws_fault_client")
    return start


@pytest.fixture
def gated_factory(tmp_path, launched):
    """start(mode, params) -> a Pair of gated_node.py alone (``pair.gate`` opens its builds)
    and a client; everything started is stopped, even on failure."""

    def start(mode: str, params: dict[str, object]) -> Pair:
        return launched(start_gated, tmp_path, mode, params, client_name="fws_fault_client")
    return start


def library_raster(stance: Stance, depth: int = NODE_DEPTH, pose: int = 1):
    """The library's FW of ``stance`` and the raster ~/get_force_workspace serves of it
    (the sheet of the node's default left elbow, at its default map resolution)."""
    fw = build_force_workspace(model_of(stance, pose), depth=depth)
    grids = sheet_grids(fw, float(NODE_DEFAULTS["map_resolution"][0]), y_offset=stance.y_left)
    return fw, grids[SHEET_OF_ELBOW[NODE_DEFAULTS["left_elbow"][0]]]


def same_raster(msg, want) -> bool:
    got = occupancy_from_msg(msg)
    return (got.data.shape == want.data.shape and np.array_equal(got.data, want.data)
            and got.origin == pytest.approx(want.origin))


# ================================================================= (a) the mock killed
@pytest.fixture
def pair(tmp_path, launched):
    return launched(start_pair, tmp_path, {"body_speed": 0.02, "diagnostics_period": 0.5})


def mock_q(client, stance: Stance) -> np.ndarray:
    """The mock's configuration in ``stance`` from its joint states (NaN if they are of
    another stance)."""
    js = client.snapshot("joint_states")
    try:
        th = [dict(zip(js.name, js.position))[n] for n in stance.joint_names]
        model = model_of(stance, pose_from_joint_angles(model_of(stance), th) or 1)
        return q_from_joint_angles(model, th, 2e-3)
    except (KeyError, FwsError):
        return np.full(2, np.nan)


def plan_from_here_agrees(client) -> tuple[float, float] | None:
    """The mock's last configuration the client has (rad), if a plan from the node's current
    joint state starts there (1e-6 rad), else None."""
    q = mock_q(client, START_STANCE)
    cp = chart_path_from_msg(client.plan(PlanRequest(None, Endpoint("world", *START_BODY))).plan)
    ok = cp.points and np.max(np.abs(wrapped_difference(cp.points[0].q, q))) < 1e-6
    return (float(q[0]), float(q[1])) if ok and np.isfinite(q).all() else None


def next_diagnostics(client, after, timeout: float = 10.0):
    """The first /diagnostics message the client gets after the message ``after``."""
    msg = client.wait_for(lambda: (m := client.snapshot("diagnostics")) is not after and m,
                          timeout)
    assert msg is not None and msg is not after, "no diagnostics from the node"
    return msg


def test_mock_killed_mid_trajectory_and_restarted(pair, tmp_path):
    c = pair.client
    fw0 = build_force_workspace(model_of(START_STANCE), depth=NODE_DEPTH)
    map0 = occupancy_from_msg(c.get_map().map)
    resp = c.plan(PlanRequest(None, Endpoint("world", *DEMO_GOAL)))
    cp = chart_path_from_msg(resp.plan)
    assert cp.duration > 2.0, "test premise: a trajectory long enough to be interrupted"
    start_err = joint_error(c)
    assert c.wait_for(lambda: joint_error(c) < 0.5 * start_err, cp.duration, 0.02)

    # (1) SIGKILL mid-trajectory
    pair.mock.send(signal.SIGKILL)
    pair.mock.popen.wait(10)
    assert joint_error(c) > 1e-3, "killed before it reached the goal"
    k = len(c.snapshot("status"))
    # the last joint states still in flight: until the node plans from the one the client
    # has last (the mock is dead: no newer one comes), instead of sleeping for them
    agreed = c.wait_for(lambda: plan_from_here_agrees(c), 20, 0.1)
    assert agreed, pair.logs_text()
    q_dead = np.array(agreed)
    # four of the node's diagnostics (every 0.5 s) with the mock dead: longer than its
    # stance period (1 s), on the node's own clock; each one has the old stance, no build
    seen = c.snapshot("diagnostics")
    for _ in range(4):
        seen = next_diagnostics(c, seen)
        d = dict(diagnostics_from_msg(seen)[0].values)
        assert d["stance"] == CHART and d["building"] == "False" and d["bugs"] == "0", d

    # ... the node keeps its last good stance, FW and joint state, and keeps answering
    assert pair.planner.alive()
    assert same_raster(c.get_map().map, map0)
    resp = c.plan(PlanRequest(None, Endpoint("world", *START_BODY)))  # from where it died
    cp = chart_path_from_msg(resp.plan)
    assert cp.points and np.max(np.abs(wrapped_difference(cp.points[0].q, q_dead))) < 1e-6
    assert margin.feasible(fw0.model, np.array([p.q for p in cp.points])).all()
    assert not [s for s in c.snapshot("status")[k:] if "refused" in s or "BUG" in s]

    # (2) a new mock, in another stance: the node takes it, builds its FW, plans from it
    new_stance, new_body = Stance("limb1", "limb2", 0.02, 0.05), (0.20, 0.17)
    k = len(c.snapshot("status"))
    pair.mock = start_process("fws_planner.mock_climber", ros_arguments({
        "stance.y_left": new_stance.y_left, "stance.y_right": new_stance.y_right,
        "start_body": list(new_body)}), ros_env(), tmp_path / "mock2.log", "mock")
    pair.pids.add(pair.mock.pid)
    assert c.status_after(k, f"FW ready for {CHART}", 60), pair.logs_text()
    assert c.wait_for(lambda: stance_of(c.snapshot("stance")).same_as(new_stance), 30)
    fw1, raster1 = library_raster(new_stance)
    assert c.wait_for(lambda: same_raster(c.get_map().map, raster1), 20), pair.logs_text()
    q_new = planner.resolve_body(fw1, (new_body[0], new_body[1] - new_stance.y_left))
    assert c.wait_for(
        lambda: np.max(np.abs(wrapped_difference(mock_q(c, new_stance), q_new))) < 1e-9,
        20), "the new mock stays at its start until it gets a plan"
    goal = (0.15, 0.22)
    n_traj = len(c.snapshot("trajectories"))
    resp = c.plan(PlanRequest(None, Endpoint("world", *goal)))
    cp = chart_path_from_msg(resp.plan)
    assert cp.points, pair.logs_text()
    qs = np.array([p.q for p in cp.points])
    assert np.max(np.abs(wrapped_difference(qs[0], q_new))) < 2e-3  # from the new robot's state
    assert new_stance.to_world(fw1.model.body_position(qs[-1])) == pytest.approx(goal, abs=1e-6)
    assert margin.feasible(fw1.model, qs).all()
    assert c.wait_for(lambda: len(c.snapshot("trajectories")) > n_traj, 10)
    assert c.wait_for(lambda: joint_error(c) < 1e-3, cp.duration + 15, 0.05), pair.logs_text()
    body = fw1.model.body_position(mock_q(c, new_stance))
    assert new_stance.to_world(body) == pytest.approx(goal, abs=1e-3)
    assert c.diagnostic_values().get("bugs") == "0"


# ================================================================= (b) a stale build
def same_grid(a, b) -> bool:
    return (a.data.shape == b.data.shape and np.array_equal(a.data, b.data)
            and a.origin == pytest.approx(b.origin))


def test_a_build_interrupted_by_a_stance_change_is_never_served(gated_factory):
    a = gated_factory("before", {"build_timeout": 120.0, "diagnostics_period": 0.5})
    c, gate = a.client, a.gate
    old, new = Stance("limb1", "limb2", 0.0, 0.0), Stance("limb3", "limb2", 0.1, 0.13)
    _fw, want = library_raster(new)
    assert not same_grid(library_raster(old)[1], want)  # premise: the two maps differ
    k = a.publish_stance(old)
    assert gate.held(1) == old.chart, a.log()[-3000:]  # the old stance's build, held
    k_new = a.publish_stance(new)
    assert c.status_after(k_new, f"stance {new.chart}", 30), a.log()[-3000:]
    # requests made now wait; every answer must be the new stance's
    w0 = gate.waiting()
    futures = [c.map_client.call_async(GetMap.Request()) for _ in range(2)]
    futures.append(c.plan_client.call_async(plan_request_to_msg(
        PlanRequest(Endpoint("world", 0.20, 0.25), Endpoint("world", 0.15, 0.30)))))
    assert gate.wait_waiting(w0 + len(futures)), a.log()[-3000:]  # all three wait there
    gate.open(1)  # the old build goes on and finishes, superseded
    assert c.status_after(k, f"stale FW build for {old.chart} dropped", 60), a.log()[-3000:]
    assert gate.held(2) == new.chart, a.log()[-3000:]  # then the new stance's, held
    assert not [f for f in futures if f.done()]  # nothing was answered from the old build
    gate.open(2)
    assert c.status_after(k, f"FW ready for {new.chart}", 60), a.log()[-3000:]
    assert c.wait_for(lambda: all(f.done() for f in futures), 60), a.log()[-3000:]
    for f in futures[:2]:
        assert same_raster(f.result().map, want)
    assert c.wait_for(lambda: c.snapshot("force_workspace") is not None
                      and same_raster(c.snapshot("force_workspace"), want), 10)
    cp = chart_path_from_msg(futures[2].result().plan)
    assert cp.points and {q.chart for q in cp.points} == {new.chart}
    # two builds, each gave its one line (dropped, ready): no FW ready for the old stance
    assert gate.builds() == 2
    lines = c.snapshot("status")[k:]
    assert not [s for s in lines if f"FW ready for {old.chart}" in s or "BUG" in s], lines

    def counted():
        d = c.diagnostic_values()
        return d if d.get("builds") == "2" else None
    d = c.wait_for(counted, 10)
    assert d and d["stale_dropped"] == "1" and d["stance"] == new.chart, d
    assert same_raster(c.get_map().map, want)  # and later still


# ================================================================= (c) bad cache files
def _rewrite(path: Path, edit, fix_checksum: bool) -> None:
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(bytes(arrays.pop("header")).decode())
    edit(header, arrays)
    if fix_checksum:
        header["checksum"] = _checksum({k: v for k, v in header.items() if k != "checksum"},
                                       arrays)
    with open(path, "wb") as f:
        np.savez(f, header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8), **arrays)


def _foreign_npz(path: Path, other: Path) -> None:
    """Another program's archive, with arrays of the same names as ours."""
    with np.load(other, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k != "header"}
    with open(path, "wb") as f:
        np.savez(f, header=np.frombuffer(b'{"format": "someone-else", "version": 1}',
                                         dtype=np.uint8), **arrays)


def _flip_a_label(h, arrays):
    arrays["label"] = arrays["label"].copy()
    arrays["label"][len(arrays["label"]) // 2] ^= 1


#: name -> (how the file is spoilt, what the cache's log line says)
SPOILERS = {
    "truncated": (lambda p, other: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]),
                  "unreadable"),
    "random bytes": (lambda p, other: p.write_bytes(os.urandom(p.stat().st_size)), "unreadable"),
    "foreign npz": (_foreign_npz, "not a force-workspace cache file"),
    "payload changed": (lambda p, other: _rewrite(p, _flip_a_label, False),
                        "checksum mismatch (corrupted)"),
    "newer format version": (lambda p, other: _rewrite(
        p, lambda h, a: h.update(version=FORMAT_VERSION + 1), True),
        f"format version {FORMAT_VERSION + 1}"),
    "older engine": (lambda p, other: _rewrite(p, lambda h, a: h.update(engine=-1), True),
                     "built by engine version -1"),
    "another key's file": (lambda p, other: p.write_bytes(other.read_bytes()),
                           "written for another model, depth or test"),
}


def test_bad_files_in_the_cache_are_detected_rebuilt_and_not_loaded(alone_factory, tmp_path):
    cache_dir = tmp_path / "cache"
    stances = {name: Stance("limb1", "limb2", 0.0, 0.01 * (i + 1))
               for i, name in enumerate(["sound", *SPOILERS])}
    fresh = FwCache(16, cache_dir)
    paths = {}
    for name, st_ in stances.items():
        model = model_of(st_)
        fresh.get_or_build(model, NODE_DEPTH)
        paths[name] = fresh.path_for(cache_key(model, NODE_DEPTH))
    for name, (spoil, _why) in SPOILERS.items():
        spoil(paths[name], paths["sound"])

    a = alone_factory({"diagnostics_period": 0.3})
    assert a.cache == cache_dir
    c = a.client
    for name, st_ in stances.items():
        k = a.publish_stance(st_)
        line = c.status_after(k, f"FW ready for {st_.chart}", 60)
        assert line, a.log()[-3000:]
        if name == "sound":
            assert "cache hit" in line, line
        else:
            assert "built in" in line, (name, line)  # rebuilt: the bad file was not used
        _fw, want = library_raster(st_)
        assert same_raster(c.get_map().map, want), name  # what is served is right
    log = a.log()
    for name, (_spoil, why) in SPOILERS.items():
        assert f"ignoring {paths[name]}: {why}" in log, (name, log[-3000:])

    def counted():
        d = c.diagnostic_values()
        return d if d.get("fw_cache.builds") == str(len(SPOILERS)) else None
    d = c.wait_for(counted, 10)
    assert d and d["fw_cache.disk_hits"] == "1", c.diagnostic_values()
    # every bad file was replaced by a sound one; nothing else is in the directory
    check = FwCache(16, cache_dir)
    for name, st_ in stances.items():
        fw, hit = check.get_or_build(model_of(st_), NODE_DEPTH)
        assert hit, name
        want = build_force_workspace(model_of(st_), depth=NODE_DEPTH)
        assert np.array_equal(fw.label, want.label)
    assert check.stats.disk_hits == len(stances) and check.stats.builds == 0
    assert sorted(cache_dir.iterdir()) == sorted(paths.values())


# ================================================================= (d) SIGINT during a build
@pytest.mark.parametrize("when", ["held before the build", "computing", "ready"])
def test_sigint_during_a_build_exits_cleanly_and_leaves_a_sound_cache(gated_factory, when):
    """SIGINT while a build is held at the gate before it starts, while it is computing
    (inside the tree build, kept busy there by the gate), and as soon as the FW is ready
    (its file just written: it must load)."""
    a = gated_factory("computing" if when == "computing" else "before", {})
    if when == "ready":
        a.gate.open()
    stance = Stance("limb1", "limb2", 0.0, 0.02)
    k = a.publish_stance(stance)
    if when == "ready":
        assert a.client.status_after(k, "FW ready", 60), a.log()[-3000:]
    else:
        assert a.gate.held(1) == stance.chart, a.log()[-3000:]
    done = any("FW ready" in s for s in a.client.snapshot("status")[k:])
    assert done == (when == "ready")
    code, seconds = a.planner.interrupt(signal.SIGINT)
    print(f"SIGINT {when}: exit {code} after {seconds:.2f} s")
    assert code == 0, a.log()[-3000:]
    assert seconds < 5.0  # a hang bound; benchmarks/bench_node.py measures the 2 s target
    assert not leftover_processes(a.pids)
    # the cache: this stance's file loads, or there is none; nothing else, no temp file
    files = sorted(a.cache.iterdir()) if a.cache.exists() else []
    check = FwCache(1, a.cache)
    model = model_of(stance)
    depth = int(NODE_DEFAULTS["depth"][0])
    assert all(f == check.path_for(cache_key(model, depth)) for f in files), files
    assert bool(files) == done  # a FW served was written first; a held build wrote nothing
    if files:
        fw, hit = check.get_or_build(model, depth)
        assert hit and check.stats.disk_hits == 1 and fw.stats.count["feasible"] > 0
