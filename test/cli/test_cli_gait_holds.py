"""``fws gait --holds``: the climb through a hold file (JSON per stance with hold and mu,
figure), no climb (exit 3, one line saying how high and why, the partial climb in the
JSON), bad hold files and sizes past their limits (one line, exit 2, no work)."""

from __future__ import annotations

import json

import pytest

from fws_planner.cli import main

HOLDS = """holds:
  - {wall: left, y: 0.0, mu: 0.8}
  - {wall: left, y: 0.8, mu: 0.4}
  - {wall: left, y: 1.1, mu: 0.8}
  - {wall: right, y: 0.4, mu: 0.8}
  - {wall: right, y: 1.1, mu: 0.2}
  - {wall: right, y: 1.2, mu: 0.4}
"""
NO_CLIMB = """holds:
  - {wall: left, y: 0.0, mu: 0.8}
  - {wall: right, y: 0.4, mu: 0.8}
  - {wall: left, y: 0.8, mu: 0.8}
  - {wall: right, y: 0.7, mu: 0.05}
  - {wall: left, y: 3.0, mu: 0.8}
"""


def _run(tmp_path, capsys, text: str | None, *args: str):
    argv = ["gait", "--params", "table3", "--depth", "6", "--out", str(tmp_path / "g.json")]
    if text is not None:
        (tmp_path / "holds.yaml").write_text(text)
        argv += ["--holds", str(tmp_path / "holds.yaml")]
    rc = main([*argv, *args])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    return rc, err


def test_a_climb_through_a_hold_file(tmp_path, capsys):
    rc, err = _run(tmp_path, capsys, HOLDS, "--climb", "1.2", "--png", str(tmp_path / "g.png"))
    assert rc == 0, err
    doc = json.loads((tmp_path / "g.json").read_text())
    assert doc["reached"] is True and doc["climbed"] >= 1.2 and "reason" not in doc
    assert len(doc["holds"]) == 6
    for s in doc["stances"]:
        for side in ("left", "right"):
            assert set(s[side]) == {"limb", "y", "hold", "mu"}
            hold = doc["holds"][s[side]["hold"]]
            assert (hold["wall"], hold["y"], hold["mu"]) == (side, s[side]["y"], s[side]["mu"])
    assert {"stances", "segments", "transfers", "climbed", "params", "depth", "stats"} <= set(doc)
    assert doc["stats"]["stance_graph"]["stances"] > 0
    assert (tmp_path / "g.png").stat().st_size > 20_000


def test_start_holds_name_the_start_stance(tmp_path, capsys):
    rc, err = _run(tmp_path, capsys, HOLDS, "--climb", "0.3", "--start-holds", "0.8,0.4")
    assert rc == 0, err
    s = json.loads((tmp_path / "g.json").read_text())["stances"][0]
    assert (s["left"]["y"], s["left"]["mu"], s["right"]["y"]) == (0.8, 0.4, 0.4)


def test_no_climb_is_exit_3_with_one_line_and_the_partial_climb(tmp_path, capsys):
    rc, err = _run(tmp_path, capsys, NO_CLIMB, "--climb", "2")
    assert rc == 3 and len(err) == 1, err
    assert err[0].startswith("fws gait: no climb: highest reachable body height ")
    assert "right wall" in err[0] and "wrote" in err[0]
    doc = json.loads((tmp_path / "g.json").read_text())
    assert doc["reached"] is False and doc["reason"] in err[0]
    assert doc["segments"] and doc["climbed"] < 2.0


@pytest.mark.parametrize("text, args, needle", [
    ("holds:\n  - {wall: middle, y: 0.0, mu: 0.8}\n", [], "neither 'left' nor 'right'"),
    ("holds:\n  - {wall: left, y: 0.0, mu: -0.5}\n", [], "negative"),
    ("holds:\n  - {wall: left, y: .nan, mu: 0.5}\n", [], "not a finite number"),
    ("holds:\n  - {wall: left, y: -1.0, mu: 0.5}\n", [], "below the ground"),
    ("holds:\n  - {wall: left, y: 0.0, mu: 0.5}\n  - {wall: left, y: 0.0, mu: 0.8}\n", [],
     "both at y = 0 m"),
    ("holds:\n  - {wall: left, y: 0.0, mu: 0.5}\n  - {wall: right, y: 0.4, mu: 0.8}\n", [],
     "no hold above the start"),
    ("holds:\n  - {wall: left, y: 0.0, mu: 0.5}\n", [], "no hold on the right wall"),
    (HOLDS, ["--start-holds", "0.3,0.4"], "no hold at y = 0.3 m on the left wall"),
    (HOLDS, ["--start-holds", "x"], "--start-holds"),
    (None, ["--start-holds", "0,0.4"], "needs --holds"),
    (None, ["--climb", "1e9"], "limit of 100 m"),
    (None, ["--foothold-spacing", "1e-9"], "more than the limit of 1000"),
    (None, ["--spacing", "1e-9"], "below the limit"),
])
def test_bad_holds_and_sizes_are_one_line_exit_2_and_no_file(tmp_path, capsys, text, args,
                                                              needle):
    if "--climb" not in args:
        args = [*args, "--climb", "1"]
    rc, err = _run(tmp_path, capsys, text, *args)
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith("fws gait: error: ") and needle in err[0]
    assert not (tmp_path / "g.json").exists()


def test_missing_hold_file_is_refused(tmp_path, capsys):
    rc, err = _run(tmp_path, capsys, None, "--climb", "1", "--holds", str(tmp_path / "no.yaml"))
    assert rc == 2 and len(err) == 1 and "no such file" in err[0]
