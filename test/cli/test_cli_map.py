"""The `fws map` contract: flags, JSON keys, exit status 2 on bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from fws_planner.cli.parser import main


def test_map_writes_the_contract_json_and_a_figure(tmp_path):
    out, png = tmp_path / "fw.json", tmp_path / "fw.png"
    rc = main(["map", "--params", "table1", "--set", "tau_max=6", "--set", "tau_min=-6",
               "--pose", "2", "--depth", "5", "--test", "default", "--out", str(out),
               "--png", str(png), "--space", "body"])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert {"params", "pose", "depth", "space", "cells", "stats"} <= set(doc)
    assert doc["pose"] == 2 and doc["depth"] == 5 and doc["space"] == "body"
    assert doc["params"]["tau_max"] == [6.0, 6.0, 6.0]
    cell = doc["cells"][0]
    assert set(cell) == {"lo", "hi", "label", "d_star", "binding"}
    labels = {c["label"] for c in doc["cells"]}
    assert labels == {"feasible", "infeasible", "mixed"}
    assert {"feasible", "infeasible", "mixed", "d_star_evaluations", "seconds"} <= set(
        doc["stats"])
    assert sum(doc["stats"][k] for k in ("feasible", "infeasible", "mixed")) == len(doc["cells"])
    assert png.stat().st_size > 10_000


def test_map_accepts_a_parameter_file(tmp_path):
    f = tmp_path / "robot.yaml"
    f.write_text("W: 50\na: 0.2\nb: 0.2\nL: 0.4\nmu: 0.7\ntau_max: [9, 9, 9]\n"
                 "tau_min: [-9, -9, -9]\n")
    out = tmp_path / "fw.json"
    assert main(["map", "--params", str(f), "--depth", "4", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["params"]["mu_right"] == 0.7


@pytest.mark.parametrize(
    "args",
    [["--set", "W=-1"], ["--set", "a=0"], ["--set", "L=-0.3"], ["--set", "mu_left=-1"],
     ["--set", "tau_min=10"], ["--set", "bogus=1"], ["--set", "h=nan"], ["--params", "nope"],
     ["--depth", "40"]],
)
def test_bad_input_is_one_line_and_exit_2(args):
    proc = subprocess.run([sys.executable, "-m", "fws_planner", "map", *args],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "error" in lines[0]
    assert "Traceback" not in proc.stderr


def test_unreachable_stance_is_an_empty_fw_not_an_error(tmp_path, capsys):
    out = tmp_path / "fw.json"
    assert main(["map", "--set", "L=0.9", "--depth", "4", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["stats"]["feasible"] == 0
    assert "empty FW" in capsys.readouterr().err
