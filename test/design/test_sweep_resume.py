"""``fws sweep --resume`` (issue 14, item 5): every point read back is checked before anything
is written. A tampered file - values that are not numbers, not finite, not on this sweep's
grid, not its keys; a measure missing, of the wrong type, or one a computed point does not
have; a point of another grid, or twice - is refused with one line naming the point and the
key, exit 2, and the file is left as it was, byte for byte. (On the code before, such
files were taken: a string value matched its point, NaN and off-grid points were kept, and
the command crashed in its summary after rewriting the file as complete.)"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from pathlib import Path

import pytest

from fws_planner.cli import parser as cli
from fws_planner.core.params import ClimberParams
from fws_planner.design import sweep
from fws_planner.design.sweep import POINT_FIELDS, SweepSpec, check_point, parse_vary
from fws_planner.exceptions import InputError

#: A quick sweep: 2 x 2 points at depth 3.
VARY = ["i_nd=0.45,0.6", "a_nd=0.45,0.55"]
ARGV = ["--params", "table1", "--vary", VARY[0], "--vary", VARY[1], "--pose", "1",
        "--depth", "3", "--no-progress"]


def spec() -> SweepSpec:
    return SweepSpec(ClimberParams.from_name("table1"), parse_vary(VARY), depth=3,
                     source="table1")


@pytest.fixture(scope="module")
def full(tmp_path_factory) -> dict:
    """The finished sweep's document."""
    out = tmp_path_factory.mktemp("resume") / "s.json"
    assert cli.main(["sweep", *ARGV, "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["complete"] is True and len(doc["points"]) == 4
    return doc


def test_a_computed_point_has_exactly_the_checked_fields_and_passes(full):
    header = spec().header()
    for i, pt in enumerate(full["points"]):
        assert set(pt) == set(POINT_FIELDS)
        assert check_point(pt, i, header) == sweep.point_key(pt["values"])
    direct = sweep.evaluate_point(spec().task({"i_nd": 0.45, "a_nd": 0.55}))
    assert set(direct) == set(POINT_FIELDS)


def _set(path: tuple, value) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        obj = doc["points"]
        for p in path[:-1]:
            obj = obj[p]
        obj[path[-1]] = value
    return edit


def _delete(path: tuple) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        obj = doc["points"]
        for p in path[:-1]:
            obj = obj[p]
        del obj[path[-1]]
    return edit


def _append_copy(i: int, values: dict | None) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        pt = copy.deepcopy(doc["points"][i])
        if values is not None:
            pt["values"].update(values)
        doc["points"].append(pt)
    return edit


#: name -> (how the file is tampered with, what the one line must name)
TAMPERED = {
    "value a string": (_set((1, "values", "i_nd"), "0.45"), ["points[1].values.i_nd", "'0.45'"]),
    "value NaN": (_set((2, "values", "a_nd"), math.nan), ["points[2].values.a_nd", "nan"]),
    "value infinite": (_set((0, "values", "i_nd"), math.inf), ["points[0].values.i_nd"]),
    "value a boolean": (_set((0, "values", "a_nd"), True), ["points[0].values.a_nd"]),
    "value not on the grid": (_set((3, "values", "a_nd"), 0.5),
                              ["points[3].values.a_nd", "not on this sweep's grid"]),
    "value of an unknown key": (_set((1, "values", "mu"), 0.8),
                                ["points[1].values.mu", "not a varied key"]),
    "value missing": (_delete((2, "values", "i_nd")), ["points[2].values", "i_nd"]),
    "values not an object": (_set((0, "values"), [0.45, 0.45]), ["points[0].values"]),
    "point not an object": (_set((1,), 17), ["points[1]"]),
    "measure missing": (_delete((2, "feasible_area")), ["points[2]", "feasible_area"]),
    "measure a string": (_set((0, "feasible_fraction"), "0.5"),
                         ["points[0]", "feasible_fraction", "'0.5'"]),
    "measure NaN": (_set((3, "vertical_reach"), math.nan), ["points[3]", "vertical_reach"]),
    "count not an integer": (_set((1, "components"), 2.5), ["points[1]", "components"]),
    "negative area": (_set((0, "feasible_area"), -1.0), ["points[0]", "feasible_area"]),
    "obstacles not areas": (_set((2, "obstacles", "actuator_1"), "big"),
                            ["points[2]", "obstacles", "actuator_1"]),
    "bounds not a pair": (_set((1, "feasible_area_bounds"), [0.1]),
                          ["points[1]", "feasible_area_bounds"]),
    "another elbow": (_set((3, "elbow"), "up"), ["points[3]", "elbow"]),
    "seconds missing": (_delete((0, "seconds")), ["points[0]", "seconds"]),
    "a field no computed point has": (_set((2, "comment"), "mine"), ["points[2].comment"]),
    "an extra point off the grid": (_append_copy(1, {"i_nd": 0.9}),
                                    ["points[4].values.i_nd", "not on this sweep's grid"]),
    "a point twice": (_append_copy(1, None), ["points[4]", "points[1]"]),
}


def _write_tampered(full: dict, tmp_path: Path, edit, partial: bool) -> Path:
    doc = copy.deepcopy(full)
    if partial:  # an interrupted file: what --resume is for
        doc["complete"] = False
    edit(doc)
    out = tmp_path / "s.json"
    out.write_text(json.dumps(doc, indent=1))  # NaN and Infinity as Python's json writes them
    return out


@pytest.mark.parametrize("name", list(TAMPERED))
def test_a_tampered_file_is_refused_in_one_line_and_left_as_it_was(full, tmp_path, capsys,
                                                                   name):
    edit, needles = TAMPERED[name]
    out = _write_tampered(full, tmp_path, edit, partial=True)
    before = out.read_bytes()
    capsys.readouterr()
    rc = cli.main(["sweep", *ARGV, "--out", str(out), "--resume"])
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert rc == 2, cap
    assert len(err) == 1 and err[0].startswith("fws sweep: error: --resume:"), err
    for needle in needles:
        assert needle in err[0], (needle, err[0])
    assert cap.out == ""  # no summary either
    assert out.read_bytes() == before  # byte for byte
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]  # no temporary left


def test_the_library_refuses_before_writing_too(full, tmp_path, monkeypatch):
    """run_sweep(resume=True) reads and checks the file itself: the same refusal, nothing
    computed, nothing written."""
    out = _write_tampered(full, tmp_path, TAMPERED["measure missing"][0], partial=True)
    before = out.read_bytes()
    calls = []
    real = sweep.evaluate_point
    monkeypatch.setattr(sweep, "evaluate_point", lambda task: calls.append(task) or real(task))
    with pytest.raises(InputError, match=r"points\[2\].*feasible_area"):
        sweep.run_sweep(spec(), out, resume=True, progress=False)
    assert calls == [] and out.read_bytes() == before


def test_a_sound_partial_file_still_resumes(full, tmp_path):
    """The checks refuse nothing a sweep wrote: two points kept, two computed, and the
    result equals the full run's."""
    doc = copy.deepcopy(full)
    doc["points"] = [doc["points"][3], doc["points"][0]]
    doc["complete"] = False
    out = tmp_path / "s.json"
    out.write_text(json.dumps(doc, indent=1))
    res = sweep.run_sweep(spec(), out, resume=True, progress=False)
    assert res.reused == 2 and res.computed == 2
    got = json.loads(out.read_text())
    assert got["complete"] is True
    strip = [{k: v for k, v in p.items() if k != "seconds"} for p in got["points"]]
    assert strip == [{k: v for k, v in p.items() if k != "seconds"} for p in full["points"]]
