"""Every command that writes a document refuses a bad output path before the work, with one
line and exit 2, and leaves no partial file; good outputs are written whole."""

from __future__ import annotations

import json
import os

import pytest

from fws_planner.cli import main

COMMANDS = {
    "map": ["map", "--params", "table1", "--depth", "3", "--out"],
    # endpoints feasible with solid walls (the default world; at (0.85, 0.0) the right
    # knee is in the right wall)
    "plan": ["plan", "--params", "table2", "--depth", "5", "--start-body", "0.62,0.6",
             "--goal-body", "0.85,0.35", "--out"],
    "gait": ["gait", "--params", "table3", "--climb", "0.2", "--depth", "5", "--out"],
    "sweep": ["sweep", "--params", "table1", "--vary", "i_nd=0.5", "--depth", "3",
              "--no-progress", "--out"],
    "bench": ["bench", "--quick", "--json"],
}


def _run(argv, capsys):
    rc = main(argv)
    return rc, capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_an_output_that_is_a_directory_is_refused_before_the_work(command, tmp_path, capsys):
    rc, err = _run([*COMMANDS[command], str(tmp_path)], capsys)
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith(f"fws {command}: error:") and "is a directory" in err[0]
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_an_unwritable_folder_is_refused_before_the_work(command, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc, err = _run([*COMMANDS[command], str(blocker / "x.json")], capsys)
    assert rc == 2 and len(err) == 1 and "cannot write" in err[0], err
    assert sorted(os.listdir(tmp_path)) == ["file"]


@pytest.mark.parametrize("command", ["map", "plan", "gait"])
def test_a_good_output_is_written_whole_with_no_temporary_file_left(command, tmp_path, capsys):
    out = tmp_path / "deep" / "out.json"
    rc, _ = _run([*COMMANDS[command], str(out)], capsys)
    assert rc == 0
    json.loads(out.read_text())
    assert os.listdir(out.parent) == ["out.json"]


@pytest.mark.parametrize("spacing", ["1e-9", "0.0005"])
def test_a_tiny_waypoint_spacing_is_refused_before_the_work(spacing, tmp_path, capsys):
    rc, err = _run([*COMMANDS["plan"][:-1], "--spacing", spacing, "--out",
                    str(tmp_path / "p.json")], capsys)
    assert rc == 2 and len(err) == 1 and "limit" in err[0] and "spacing" in err[0], err


def test_the_waypoint_cap_is_checked_before_the_waypoints_are_made():
    import numpy as np

    from fws_planner.planning.refine import MAX_WAYPOINTS, resample

    pts = np.array([[0.0, 0.0], [3.0, 0.0]])
    assert resample(pts, 0.5).shape == (7, 2)
    with pytest.raises(Exception, match=str(MAX_WAYPOINTS)):
        resample(pts, 3.0 / (MAX_WAYPOINTS + 10))
