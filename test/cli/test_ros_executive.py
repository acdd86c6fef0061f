"""``fws ros``: the executive client of a running planner, run as the ``fws`` command.

The arguments are checked before any ROS traffic (exit 2, one line), and the ``fws``
command loads rclpy only for ``fws ros``. The tests marked ``ros`` start the planner and
the mock climber once for the module on the session's private domain (DDS on loopback)
and run ``python -m fws_planner ros ...`` as a subprocess in the pair's environment: a
plan to a body goal, a plan from a body start to stdout, an empty plan with the node's
reason, the map as a PNG, the status stream, a climb, and no planner (exit 4).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest

from fws_planner.cli.parser import main
from fws_planner.core import margin
from fws_planner.ros.client import wait_until_idle
from fws_planner.ros.executive import EMPTY_ANSWER, NO_ANSWER, png_layout
from fws_planner.ros.harness import START_BODY, model_of, stance_of, start_pair
from fws_planner.ros.processes import leftover_processes, ros_env
from fws_planner.viz import palette
from msg_adapters.grid import occupancy_from_msg
from msg_adapters.paths import Endpoint, PlanRequest

#: Faster execution than the defaults, so the mock finishes quickly.
PLANNER_PARAMS = {"body_speed": 0.3, "joint_speed": 3.0, "transfer_duration": 0.2}
GOAL = (0.15, 0.20)


def fws(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """``python -m fws_planner ros ARGS`` in ``env`` (the session's ROS environment)."""
    return subprocess.run([sys.executable, "-m", "fws_planner", "ros", *args],
                          env=env if env is not None else ros_env(), capture_output=True,
                          text=True, timeout=180)


def err_lines(proc: subprocess.CompletedProcess) -> list[str]:
    return proc.stderr.strip().splitlines()


# ----------------------------------------------------------------- no ROS needed
CHECK = """
import sys
from fws_planner.cli.parser import build_parser, main
args = build_parser().parse_args(["ros", "plan", "--goal", "0.1", "0.2"])
assert args.command == "ros" and args.action == "plan"
rc_map = main(["map", "--params", "table1", "--depth", "2", "--out", sys.argv[1]])
rc_bad = main(["ros", "plan", "--goal", "nan", "0.2"])
print(rc_map, rc_bad, "rclpy" in sys.modules)
"""


def test_the_fws_command_without_ros_loads_no_rclpy(tmp_path):
    out = subprocess.run([sys.executable, "-c", CHECK, str(tmp_path / "fw.json")],
                         capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split() == ["0", "2", "False"], out.stderr


NO_RCLPY = """
import sys
sys.modules["rclpy"] = None  # as on a machine without the ROS wheels
from fws_planner.cli.parser import main
sys.exit(main(["ros", "status", "--timeout", "1"]))
"""


def test_without_rclpy_fws_ros_is_one_line_and_exit_2():
    out = subprocess.run([sys.executable, "-c", NO_RCLPY], capture_output=True, text=True,
                         timeout=120)
    err = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(err) == 1, out.stderr
    assert err[0].startswith("fws ros: error: rclpy or the ROS messages cannot be imported")


@pytest.mark.parametrize(("argv", "says"), [
    (["plan", "--goal", "nan", "0.2"], "--goal nan 0.2: expected two finite numbers X Z"),
    (["plan", "--goal", "a", "0.2"], "--goal a 0.2: expected two numbers X Z"),
    (["climb", "--goal", "0.1", "0.4", "--start", "0.1", "inf"], "--start 0.1 inf"),
    (["plan", "--goal", "0.1", "0.2", "--tolerance", "-1"], "--tolerance '-1' must be"),
    (["plan", "--goal", "0.1", "0.2", "--timeout", "0"], "--timeout '0' must be"),
    (["map", "--png", "m.png", "--planner", "robot 1/fws"], "is not a ROS node name"),
    (["map", "--png", "m.png", "--planner", "/robot1//fws_planner"], "is not a ROS node name"),
    (["status", "--count", "1.5"], "--count '1.5' must be a whole number"),
    (["status", "--seconds", "-3"], "--seconds '-3' must be"),
])
def test_bad_input_is_one_line_and_exit_2_before_any_ros_traffic(argv, says, capsys):
    assert main(["ros", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fws ros: error: ") and says in err[0], err


def test_an_output_that_cannot_be_written_is_refused_first(tmp_path, capsys):
    assert main(["ros", "plan", "--goal", "0.1", "0.2", "--out", str(tmp_path)]) == 2
    assert main(["ros", "map", "--png", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("is a directory" in e for e in err), err


# ----------------------------------------------------------------- a running pair
@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    p = start_pair(tmp_path_factory.mktemp("ros_executive"), PLANNER_PARAMS)
    yield p
    p.stop()
    assert not leftover_processes(p.pids)


def idle(pair) -> None:
    """Until the mock has executed the last trajectory it was sent."""
    if pair.client.snapshot("trajectories"):
        assert wait_until_idle(pair.client, 60), pair.logs_text()


def current_stance(pair):
    return stance_of(pair.client.snapshot("stance"))


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_plan_to_a_body_goal_writes_the_answer(pair, tmp_path):
    idle(pair)
    stance = current_stance(pair)
    out = tmp_path / "plan.json"
    proc = fws("plan", "--goal", *map(str, GOAL), "--out", str(out), "--timeout", "60")
    assert proc.returncode == 0, proc.stderr + pair.logs_text()
    assert proc.stdout == ""
    assert err_lines(proc)[-1].endswith(f"; wrote {out}")
    doc = json.loads(out.read_text())
    assert doc["service"] == "/fws_planner/plan" and doc["start"] is None
    assert doc["goal"] == {"frame": "world", "x": GOAL[0], "z": GOAL[1]}
    wps = doc["waypoints"]
    assert len(wps) >= 2 and doc["charts"] == [stance.chart] and doc["transfers"] == []
    assert {w["chart"] for w in wps} == {stance.chart}
    t = np.array([w["t"] for w in wps])
    assert t[0] == 0.0 and np.all(np.diff(t) > 0) and doc["duration"] == t[-1]
    qs = np.array([w["q"] for w in wps])
    assert margin.feasible(model_of(stance), qs).all()  # joint coordinates in the chart
    assert wps[-1]["body"] == pytest.approx(list(GOAL), abs=1e-6)  # world (x, z)


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_plan_from_a_body_start_prints_json(pair):
    idle(pair)
    proc = fws("plan", "--start", *map(str, GOAL), "--goal", *map(str, START_BODY),
               "--tolerance", "0.001", "--timeout", "60")
    assert proc.returncode == 0, proc.stderr + pair.logs_text()
    doc = json.loads(proc.stdout)
    assert doc["start"] == {"frame": "world", "x": GOAL[0], "z": GOAL[1]}
    assert doc["tolerance"] == 0.001
    assert doc["waypoints"][0]["body"] == pytest.approx(list(GOAL), abs=1e-6)
    assert doc["waypoints"][-1]["body"] == pytest.approx(list(START_BODY), abs=1e-3)


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_an_empty_plan_is_exit_3_with_the_nodes_reason(pair, tmp_path):
    idle(pair)
    out = tmp_path / "plan.json"
    proc = fws("plan", "--goal", "0.15", "0.9", "--out", str(out), "--timeout", "60")
    assert proc.returncode == EMPTY_ANSWER == 3, proc.stderr
    err = err_lines(proc)
    assert len(err) == 1 and err[0].startswith("fws ros plan: plan refused"), err
    assert "out of reach" in err[0]
    assert not out.exists()


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_map_png_is_the_nodes_grid_in_world_metres(pair, tmp_path):
    from PIL import Image

    png = tmp_path / "map.png"
    proc = fws("map", "--png", str(png), "--planner", "fws_planner", "--timeout", "60")
    assert proc.returncode == 0, proc.stderr + pair.logs_text()
    assert err_lines(proc)[-1].endswith(f"wrote {png}")
    grid = occupancy_from_msg(pair.client.get_map().map)
    with Image.open(png) as im:
        assert im.format == "PNG"
        info = json.loads(im.text["fws_map"])
        rgb = np.asarray(im.convert("RGB"))
    ny, nx = grid.data.shape
    s, (left, lower), size = png_layout((ny, nx))
    assert (rgb.shape[1], rgb.shape[0]) == size
    assert (info["width"], info["height"]) == (nx, ny) and info["frame"] == "world"
    assert info["resolution"] == pytest.approx(grid.resolution)
    assert info["origin"] == pytest.approx(list(grid.origin))
    assert info["sheet"] == "current" and info["planner"] == "/fws_planner"
    assert info["source"] == "/fws_planner/get_force_workspace"
    # each cell is drawn at its place, z up: the centre pixel of a cell has its colour
    want = {0: palette.CATEGORY_COLOURS[2], 100: palette.CATEGORY_COLOURS[1],
            -1: palette.CATEGORY_COLOURS[3]}
    for value, colour in want.items():
        cells = np.argwhere(grid.data == value)
        assert len(cells), value
        for i, j in cells[:: max(1, len(cells) // 25)]:
            px = rgb[lower - int((i + 0.5) * s), left + int((j + 0.5) * s)]
            assert np.abs(px / 255.0 - palette.rgba(colour)[:3]).max() < 0.02, (value, i, j)


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_map_of_a_sheet_comes_from_its_topic(pair, tmp_path):
    from PIL import Image

    for sheet in ("elbow_down", "elbow_up"):
        png, topic = tmp_path / f"{sheet}.png", f"/fws_planner/force_workspace/{sheet}"
        proc = fws("map", "--png", str(png), "--sheet", sheet, "--timeout", "60")
        assert proc.returncode == 0, proc.stderr + pair.logs_text()
        with Image.open(png) as im:
            info = json.loads(im.text["fws_map"])
        assert info["sheet"] == sheet and info["source"] == topic
        assert f"left {sheet.replace('_', ' ')}" in err_lines(proc)[-1]


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_status_prints_the_lines_as_they_come(pair):
    idle(pair)
    env = ros_env()
    cmd = [sys.executable, "-m", "fws_planner", "ros", "status", "--timeout", "60"]
    procs = [subprocess.Popen([*cmd, *extra], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
             for extra in (["--count", "2"], ["--seconds", "8"])]
    bad = PlanRequest(None, Endpoint("map", 0.15, 0.2))  # refused: one status line each
    try:
        deadline = time.monotonic() + 150
        while any(p.poll() is None for p in procs) and time.monotonic() < deadline:
            pair.client.plan(bad, timeout=30)
            time.sleep(0.5)
        outs = [p.communicate(timeout=30) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert [p.returncode for p in procs] == [0, 0], outs
    counted, timed = (o[0].splitlines() for o in outs)
    assert len(counted) == 2, outs
    for lines in (counted, timed):
        assert any("plan refused: goal in unknown frame 'map'" in s for s in lines), outs


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_climb_to_a_body_goal(pair, tmp_path):
    idle(pair)
    stance = current_stance(pair)
    goal = (0.15, 0.30)
    out = tmp_path / "climb.json"
    proc = fws("climb", "--goal", *map(str, goal), "--out", str(out), "--timeout", "120")
    assert proc.returncode == 0, proc.stderr + pair.logs_text()
    doc = json.loads(out.read_text())
    assert doc["service"] == "/fws_planner/plan_climb"
    assert doc["charts"][0] == stance.chart and len(doc["transfers"]) >= 1
    wps = doc["waypoints"]
    for i in doc["transfers"]:  # the two sides of a transfer: two charts, one body position
        assert wps[i]["chart"] != wps[i + 1]["chart"]
        assert wps[i]["body"] == pytest.approx(wps[i + 1]["body"], abs=1e-6)
    assert wps[-1]["body"] == pytest.approx(list(goal), abs=1e-6)


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_an_inactive_planner_answers_empty_with_its_reason(pair, tmp_path):
    c = pair.client
    idle(pair)
    assert c.change_state("deactivate"), pair.logs_text()
    try:
        plan = fws("plan", "--goal", *map(str, GOAL), "--timeout", "60")
        fw = fws("map", "--png", str(tmp_path / "m.png"), "--timeout", "60")
    finally:
        assert c.change_state("activate"), pair.logs_text()
    for proc, what in ((plan, "plan"), (fw, "map")):
        assert proc.returncode == EMPTY_ANSWER, proc.stderr
        err = err_lines(proc)
        assert len(err) == 1 and err[0].startswith(f"fws ros {what}: "), err
        assert "refused (inactive)" in err[0], err
    assert not (tmp_path / "m.png").exists()
    assert c.wait_for(lambda: c.diagnostic_values().get("lifecycle_state") == "active", 60)


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_no_planner_at_that_name_is_exit_4_within_the_timeout(pair):
    proc = fws("plan", "--goal", *map(str, GOAL), "--planner", "/robot1/fws_planner",
               "--timeout", "3")
    assert proc.returncode == NO_ANSWER == 4, proc.stderr
    err = err_lines(proc)
    assert len(err) == 1 and err[0].startswith("fws ros plan: no planner answered "
                                               "/robot1/fws_planner/plan within 3 s"), err


@pytest.mark.ros
@pytest.mark.timeout(300)
def test_no_planner_on_that_domain_is_exit_4(pair):
    other = 201 + (int(ros_env()["ROS_DOMAIN_ID"]) % 30)  # tests use 1..200
    proc = fws("status", "--timeout", "3", env=ros_env(other))
    assert proc.returncode == NO_ANSWER, proc.stderr
    err = err_lines(proc)
    assert len(err) == 1 and f"ROS_DOMAIN_ID={other}" in err[0], err
