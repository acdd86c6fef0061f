"""The robot in its world on the command line: ``--obstacles`` on map, plan, gait and sweep,
the ``"world"`` of every JSON, and bad worlds refused with one line and exit status 2.

A plan's clearance is checked independently of the cell test: every waypoint's chain
C_L, J1, X2, J3, C_R (``model.points(q)``) and the straight joint-space segments between
them, sampled finely, against the obstacle polygons with shapely, and the knees and the
body inside the gap.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import shapely
from test_cli_gait_holds import HOLDS

from fws_planner.cli import main
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.obstacles import load_obstacles
from fws_planner.core.params import OVERRIDE_KEYS, ClimberParams, config_dir

EXAMPLE = config_dir() / "obstacles_example.yaml"
WORLD_KEYS = {"solid_walls", "link_radius", "limbs_share_plane", "obstacles"}
#: Table 2's start A and a goal C on the other side of the example's pipe (m).
A, C = "0.62,0.6", "0.88,0.32"
KNOB = "obstacles:\n  - {name: knob, points: [[0.0, 0.55], [0.12, 0.58], [0.0, 0.62]]}\n"


def _run(argv, capsys):
    rc = main(argv)
    return rc, [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]


def _write(tmp_path: Path, name: str, text: str) -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def _chain_clearance(params: ClimberParams, pose: int, qs: np.ndarray, y_left: float,
                     obstacles) -> tuple[float, float]:
    """(smallest distance (m) of the chain from any obstacle, smallest distance of a knee or
    the body from a wall (negative: inside it)) over configurations ``qs`` (rad) of a
    stance with its left contact at ``y_left`` (walls' frame)."""
    model = PlanarClimber(replace(params.paper_world(), h=params.h), pose=pose)
    J1, X2, J3 = (np.stack(v, axis=-1) + [0.0, y_left] for v in model.points(qs))
    polys = [shapely.Polygon(o.points) for o in obstacles]
    lines = shapely.linestrings(np.stack([
        np.broadcast_to([0.0, y_left], J1.shape), J1, X2, J3,
        np.broadcast_to([params.L, y_left + params.h], J1.shape)], axis=1))
    clear = min(float(shapely.distance(lines, p).min()) for p in polys) if polys else math.inf
    xs = np.stack([J1[:, 0], X2[:, 0], J3[:, 0]])
    walls = float(np.minimum(xs, params.L - xs).min())
    return clear, walls


def _dense(qs: np.ndarray, n: int = 20) -> np.ndarray:
    """The straight joint-space segments between waypoints (rad), ``n`` samples each."""
    t = np.linspace(0.0, 1.0, n, endpoint=False)[None, :, None]
    seg = qs[:-1, None, :] + t * (qs[1:] - qs[:-1])[:, None, :]
    return np.concatenate([seg.reshape(-1, 2), qs[-1:]])


def test_set_help_lists_every_override_key_and_obstacles_help_names_the_frame(capsys):
    for command in ("map", "plan", "gait", "sweep"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        for key in OVERRIDE_KEYS:
            assert f" {key}," in text or f" {key}." in text, (command, key)
        assert "--obstacles FILE.yaml" in text
        assert "walls' frame: x from the left wall, y up, the heights of --holds" in text


def test_map_with_obstacles_names_them_in_the_world_and_the_cells(tmp_path, capsys):
    out, png = tmp_path / "fw.json", tmp_path / "fw.png"
    rc, err = _run(["map", "--params", "table2", "--depth", "6", "--obstacles", str(EXAMPLE),
                    "--out", str(out), "--png", str(png), "--space", "body"], capsys)
    assert rc == 0, err
    assert "solid walls, obstacles ledge, pipe" in err[0]
    doc = json.loads(out.read_text())
    assert doc["world"] == {"solid_walls": True, "link_radius": 0.0,
                            "limbs_share_plane": False, "obstacles": ["ledge", "pipe"]}
    assert [o["name"] for o in doc["params"]["obstacles"]] == ["ledge", "pipe"]
    assert {"params", "pose", "depth", "space", "test", "cells", "stats"} <= set(doc)
    named = {c["obstacle"] for c in doc["cells"] if c["binding"] == "obstacle"}
    assert named and named <= {"ledge", "pipe"}
    assert all("obstacle" not in c for c in doc["cells"] if c["binding"] != "obstacle")
    assert png.stat().st_size > 20_000


def test_map_without_obstacles_says_which_world(tmp_path, capsys):
    out = tmp_path / "fw.json"
    rc, err = _run(["map", "--depth", "4", "--set", "solid_walls=false", "--out", str(out)],
                   capsys)
    assert rc == 0 and "paper's world: walls not solid" in err[0], err
    assert json.loads(out.read_text())["world"] == {
        "solid_walls": False, "link_radius": 0.0, "limbs_share_plane": False, "obstacles": []}


@pytest.mark.parametrize("radius", ["0", "0.02"])
def test_a_plan_around_obstacles_keeps_every_link_clear_and_the_knees_in_the_gap(
        tmp_path, capsys, radius):
    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    rc, err = _run(["plan", "--params", "table2", "--depth", "7", "--weight", "margin",
                    "--obstacles", str(EXAMPLE), "--set", f"link_radius={radius}",
                    "--start-body", A, "--goal-body", C, "--out", str(out), "--png", str(png)],
                   capsys)
    assert rc == 0, err
    doc = json.loads(out.read_text())
    assert doc["world"]["obstacles"] == ["ledge", "pipe"]
    assert doc["world"]["link_radius"] == float(radius) and doc["world"]["solid_walls"]
    assert doc["certified"] is True
    params = ClimberParams.from_mapping(doc["params"])
    qs = np.array([w["q"] for w in doc["waypoints"]])
    clear, walls = _chain_clearance(params, doc["pose"], _dense(qs), 0.0,
                                    load_obstacles(EXAMPLE))
    assert clear > float(radius), clear
    assert walls >= float(radius) - 1e-9, walls
    assert png.stat().st_size > 20_000


def test_without_the_obstacles_the_straight_plan_would_hit_the_pipe(tmp_path, capsys):
    """The obstacles matter: the shortest plan without them passes through the pipe."""
    out = tmp_path / "plan.json"
    rc, err = _run(["plan", "--params", "table2", "--depth", "7", "--start-body", A,
                    "--goal-body", C, "--out", str(out)], capsys)
    assert rc == 0, err
    doc = json.loads(out.read_text())
    assert doc["world"]["obstacles"] == []
    qs = np.array([w["q"] for w in doc["waypoints"]])
    clear, _ = _chain_clearance(ClimberParams.from_mapping(doc["params"]), doc["pose"],
                                _dense(qs), 0.0, load_obstacles(EXAMPLE))
    assert clear == 0.0


def test_a_climb_through_holds_keeps_clear_of_an_obstacle_in_world_heights(tmp_path, capsys):
    holds, obs = _write(tmp_path, "holds.yaml", HOLDS), _write(tmp_path, "o.yaml", KNOB)
    out, png = tmp_path / "g.json", tmp_path / "g.png"
    rc, err = _run(["gait", "--params", "table3", "--depth", "6", "--climb", "1.2",
                    "--holds", str(holds), "--obstacles", str(obs), "--out", str(out),
                    "--png", str(png)], capsys)
    assert rc == 0, err
    doc = json.loads(out.read_text())
    assert doc["world"]["obstacles"] == ["knob"] and doc["reached"] is True
    # the obstacle is kept in the walls' frame in params (not moved into a stance frame)
    assert doc["params"]["obstacles"][0]["points"][1] == [0.12, 0.58]
    params = ClimberParams.from_mapping(doc["params"])
    for seg in doc["segments"]:
        stance = doc["stances"][seg["stance"]]
        yl, yr = stance["left"]["y"], stance["right"]["y"]
        qs = np.array([w["q"] for w in seg["waypoints"]])
        clear, walls = _chain_clearance(replace(params, h=yr - yl), stance["pose"],
                                        _dense(qs), yl, params.obstacles)
        assert clear > 0.0 and walls >= -1e-9, (seg["stance"], clear, walls)
    assert png.stat().st_size > 20_000


def test_a_climb_over_footholds_with_an_obstacle_has_the_world(tmp_path, capsys):
    obs = _write(tmp_path, "o.yaml", KNOB)
    out = tmp_path / "g.json"
    rc, err = _run(["gait", "--params", "table3", "--depth", "6", "--climb", "0.5",
                    "--obstacles", str(obs), "--out", str(out)], capsys)
    assert rc == 0, err
    assert json.loads(out.read_text())["world"]["obstacles"] == ["knob"]


def test_a_sweep_with_an_obstacle_loses_area_to_it(tmp_path, capsys):
    obs = _write(tmp_path, "o.yaml", "obstacles:\n  - {name: peg, points: [[0.13, 0.15], "
                                     "[0.17, 0.15], [0.17, 0.19], [0.13, 0.19]]}\n")
    areas = []
    for extra in ([], ["--obstacles", str(obs)]):
        out = tmp_path / f"s{len(extra)}.json"
        rc, err = _run(["sweep", "--params", "table1", "--vary", "i_nd=0.5", "--depth", "5",
                        "--no-progress", "--out", str(out), *extra], capsys)
        assert rc == 0, err
        doc = json.loads(out.read_text())
        assert [o["name"] for o in doc["params"]["obstacles"]] == (["peg"] if extra else [])
        areas.append(doc["points"][0]["feasible_area"])
        if extra:
            assert doc["points"][0]["obstacles"]["obstacle"] > 0
    assert areas[1] < areas[0]


def _bad_files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """name -> (obstacles file, text the one error line must contain)."""
    ring = [[round(0.5 + 0.1 * math.cos(2 * math.pi * k / 1001), 6),
             round(0.3 + 0.1 * math.sin(2 * math.pi * k / 1001), 6)] for k in range(1001)]
    files = {
        "crossing": ("[[0.3, 0.3], [0.5, 0.5], [0.5, 0.3], [0.3, 0.5]]",
                     "obstacles.bad=((0.3, 0.3), (0.5, 0.5), (0.5, 0.3), (0.3, 0.5)) refused: "
                     "the polygon crosses itself"),
        "flat": ("[[0.3, 0.3], [0.4, 0.3], [0.5, 0.3]]", "obstacles.bad=((0.3, 0.3), (0.4, "
                 "0.3), (0.5, 0.3)) refused: degenerate polygon"),
        "nan": ("[[0.3, .nan], [0.4, 0.3], [0.5, 0.4]]", "obstacles.bad=[0.3, nan] refused: "
                "coordinates must be finite"),
        "huge": ("[[0.3, 0.3], [1.0e+6, 0.3], [0.5, 0.4]]",
                 "obstacles.bad=[1000000.0, 0.3] refused: coordinates must be finite"),
        "left_contact": ("[[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]",
                         "obstacles.bad=(0.0, 0.0) refused: the obstacle covers the left "
                         "contact at (0, 0) m"),
        "vertices": (json.dumps(ring), "more than 1000 vertices"),
    }
    out = {}
    for name, (points, needle) in files.items():
        out[name] = (_write(tmp_path, f"{name}.yaml",
                            f"obstacles:\n  - {{name: bad, points: {points}}}\n"), needle)
    big = _write(tmp_path, "big.yaml", "# " + "x" * (1 << 20) + "\nobstacles: []\n")
    out["big"] = (big, "larger than the limit of 1048576 bytes")
    return out


BAD = ("crossing", "flat", "nan", "huge", "left_contact", "vertices", "big")
COMMANDS = {
    "map": ["map", "--params", "table2", "--depth", "3"],
    "plan": ["plan", "--params", "table2", "--depth", "3", "--start-body", A, "--goal-body", C],
    "gait": ["gait", "--params", "table3", "--depth", "3", "--climb", "0.5"],
    "sweep": ["sweep", "--params", "table2", "--vary", "i_nd=0.5", "--depth", "3",
              "--no-progress"],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("case", BAD)
def test_a_bad_obstacles_file_is_one_line_exit_2_and_no_file(tmp_path, capsys, command, case):
    path, needle = _bad_files(tmp_path)[case]
    out = tmp_path / "out.json"
    rc, err = _run([*COMMANDS[command], "--obstacles", str(path), "--out", str(out)], capsys)
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith(f"fws {command}: error: parameter obstacles") and needle in err[0]
    assert not out.exists()


@pytest.mark.parametrize("command", ["map", "plan"])
def test_an_obstacle_within_the_link_radius_of_the_right_contact_is_refused(
        tmp_path, capsys, command):
    bolt = _write(tmp_path, "bolt.yaml", "obstacles:\n  - {name: bolt, points: [[0.9, 0.2], "
                                         "[0.98, 0.18], [0.98, 0.22]]}\n")
    out = tmp_path / "out.json"
    argv = [*COMMANDS[command], "--obstacles", str(bolt), "--out", str(out)]
    rc, err = _run([*argv, "--set", "link_radius=0.03"], capsys)
    assert rc == 2 and len(err) == 1, err
    assert ("obstacles.bolt=(1.0, 0.2) refused: the obstacle comes within 0.02 m of the right "
            "contact at (1, 0.2) m, closer than the link radius 0.03 m") in err[0]
    assert not out.exists()
    rc, err = _run([*argv, "--set", "link_radius=0.01"], capsys)  # clear of it: not refused
    assert not any("obstacles.bolt" in line for line in err), err


def test_an_obstacle_covering_a_hold_is_refused_before_the_climb(tmp_path, capsys):
    holds = _write(tmp_path, "holds.yaml", HOLDS)
    cover = _write(tmp_path, "o.yaml", "obstacles:\n  - {name: moss, points: [[0.0, 0.75], "
                                       "[0.05, 0.75], [0.05, 0.85], [0.0, 0.85]]}\n")
    out = tmp_path / "g.json"
    rc, err = _run(["gait", "--params", "table3", "--depth", "3", "--climb", "1",
                    "--holds", str(holds), "--obstacles", str(cover), "--out", str(out)],
                   capsys)
    assert rc == 2 and len(err) == 1, err
    assert ("obstacles.moss=(0.0, 0.8) refused: the obstacle covers hold 1 on the left wall "
            "at (0, 0.8) m") in err[0]
    assert not out.exists()


def test_a_sweep_refuses_an_obstacle_on_the_contact_of_one_design_point(tmp_path, capsys):
    """h_nd = 0.33 puts table1's right contact at h = 0.1 m, inside the obstacle."""
    obs = _write(tmp_path, "o.yaml", "obstacles:\n  - {name: lump, points: [[0.28, 0.08], "
                                     "[0.304, 0.08], [0.304, 0.12], [0.28, 0.12]]}\n")
    out = tmp_path / "s.json"
    rc, err = _run(["sweep", "--params", "table1", "--vary", "h_nd=0,0.33", "--depth", "3",
                    "--no-progress", "--obstacles", str(obs), "--out", str(out)], capsys)
    assert rc == 2 and len(err) == 1, err
    assert "obstacles.lump=" in err[0] and "covers the right contact" in err[0]
    assert not out.exists()


@pytest.mark.parametrize("setting, needle", [
    ("link_radius=-0.01", "parameter link_radius=-0.01 refused: a radius cannot be negative"),
    ("link_radius=nan", "parameter link_radius='nan' refused"),
    ("solid_walls=maybe", "parameter solid_walls='maybe' refused: must be true or false"),
])
def test_a_bad_world_setting_is_one_line_and_exit_2(setting, needle):
    proc = subprocess.run([sys.executable, "-m", "fws_planner", "map", "--set", setting],
                          capture_output=True, text=True, timeout=60)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert lines[0].startswith("fws map: error: ") and needle in lines[0]
