"""``fws sweep``: grid parsing, the JSON contract, interruption and --resume, and Dask."""

from __future__ import annotations

import json

import pytest

from fws_planner.cli import parser as cli
from fws_planner.core.params import ClimberParams
from fws_planner.design import sweep
from fws_planner.design.sweep import SweepSpec, grid, parse_vary, point_key, run_sweep
from fws_planner.exceptions import InputError, ParameterError

POINT_KEYS = {"values", "feasible_area", "feasible_fraction", "obstacles", "components",
              "vertical_reach", "seconds"}
#: A small, quick sweep: 2 x 3 points at depth 5.
SMALL = ["--params", "table1", "--vary", "i_nd=0.45,0.6", "--vary", "a_nd=0.45:0.55:3",
         "--pose", "1", "--depth", "5", "--no-progress"]


def run_cli(argv: list[str]) -> int:
    return cli.main(["sweep", *argv])


def without_seconds(doc: dict) -> list[dict]:
    return [{k: v for k, v in p.items() if k != "seconds"} for p in doc["points"]]


# --------------------------------------------------------------------------- parsing
def test_vary_lists_ranges_and_the_grid_order():
    v = parse_vary(["i_nd=0.4,0.5", "a_nd=0.3:0.5:3", "mu=0.7"])
    assert [x.key for x in v] == ["i_nd", "a_nd", "mu"]
    assert v[1].values == pytest.approx((0.3, 0.4, 0.5))
    g = grid(v)
    assert len(g) == 6
    assert g[0] == {"i_nd": 0.4, "a_nd": 0.3, "mu": 0.7}
    assert g[1]["a_nd"] == pytest.approx(0.4) and g[1]["i_nd"] == 0.4  # first key slowest
    assert g[3]["i_nd"] == 0.5
    assert point_key({"b": 1, "a": 2}) == point_key({"a": 2.0, "b": 1.0})


@pytest.mark.parametrize("item", [
    "i_nd", "bogus=1,2", "i_nd=", "i_nd=0.4,,0.5", "i_nd=0.4:0.5", "i_nd=0.4:0.5:x",
    "i_nd=0.4:0.5:0", "i_nd=0.4:0.5:1", "i_nd=a,b", "i_nd=0.4,0.4", "i_nd=nan",
])
def test_bad_vary_items_are_refused(item):
    with pytest.raises(InputError):
        parse_vary([item])


def test_a_key_varied_twice_is_refused():
    with pytest.raises(InputError):
        parse_vary(["i_nd=0.4", "i_nd=0.5"])


def test_a_bad_point_is_refused_before_any_work():
    with pytest.raises(ParameterError):
        SweepSpec(ClimberParams.from_name("table1"), parse_vary(["a_nd=0.5,-0.1"]))


@pytest.mark.parametrize("argv,needle", [
    (["--vary", "bogus=1"], "unknown key"),
    (["--vary", "i_nd=0.4:0.5"], "LO:HI:N"),
    (["--vary", "a_nd=-0.5"], "a_nd"),
    (["--vary", "i_nd=0.5", "--scheduler", "tcp://127.0.0.1:1"], "--executor dask"),
    (["--vary", "i_nd=0.5", "--vary", "a_nd=0.5", "--vary", "mu=0.5", "--png", "x.png"],
     "one or two"),
    (["--vary", "i_nd=0.5", "--workers", "0", "--executor", "dask"], "--workers"),
    (["--vary", "i_nd=0.5", "--set", "W=-3"], "W"),
    (["--vary", "i_nd=0.5", "--depth", "40"], "depth"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, argv, needle):
    out = tmp_path / "s.json"
    rc = run_cli(["--out", str(out), "--no-progress", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith("fws sweep: error:") and needle in err[0]
    assert not out.exists()


def test_an_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc = run_cli(["--vary", "i_nd=0.5", "--depth", "3", "--no-progress",
                  "--out", str(blocker / "s.json")])
    err = capsys.readouterr().err.strip().splitlines()
    # refused before any work: one line, nothing computed
    assert rc == 2 and len(err) == 1 and "cannot write" in err[0]


def test_an_unreachable_scheduler_is_an_input_error():
    spec = SweepSpec(ClimberParams.from_name("table1"), parse_vary(["i_nd=0.5"]), depth=3)
    stream = sweep.iter_dask([spec.task({"i_nd": 0.5})], scheduler="tcp://127.0.0.1:9",
                             connect_timeout="1s")
    with pytest.raises(InputError, match="cannot reach the dask scheduler"):
        next(stream)


# --------------------------------------------------------------------------- JSON contract
@pytest.fixture(scope="module")
def small_local(tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "s.json"
    png = out.with_suffix(".png")
    assert run_cli([*SMALL, "--out", str(out), "--png", str(png)]) == 0
    return json.loads(out.read_text()), out, png


def test_the_document_holds_the_contract_keys(small_local):
    doc, out, png = small_local
    assert doc["pose"] == 1 and doc["depth"] == 5 and doc["varied"] == ["i_nd", "a_nd"]
    assert doc["params"] == ClimberParams.from_name("table1").to_dict()
    assert doc["complete"] is True and len(doc["points"]) == doc["n_points"] == 6
    for p in doc["points"]:
        assert POINT_KEYS <= set(p)
        assert set(p["values"]) == {"i_nd", "a_nd"}
        assert isinstance(p["components"], int) and p["seconds"] > 0
        assert 0 <= p["feasible_fraction"] <= 1 and p["feasible_area"] >= 0
        assert set(p["obstacles"]) >= {"actuator_1", "actuator_2", "actuator_3"}
    # points in grid order, first key slowest
    assert [p["values"]["i_nd"] for p in doc["points"]] == [0.45] * 3 + [0.6] * 3
    # stronger actuators: more feasible area at every link length
    for k in range(3):
        assert doc["points"][k + 3]["feasible_area"] > doc["points"][k]["feasible_area"]
    assert png.is_file() and png.stat().st_size > 10_000
    assert not list(out.parent.glob(".*.tmp"))  # the atomic writer leaves no temporaries


def test_a_point_equals_a_direct_evaluation(small_local):
    doc, _, _ = small_local
    spec = SweepSpec(ClimberParams.from_name("table1"),
                     parse_vary(["i_nd=0.45,0.6", "a_nd=0.45:0.55:3"]), depth=5)
    direct = sweep.evaluate_point(spec.task(doc["points"][4]["values"]))
    got = {k: v for k, v in doc["points"][4].items() if k != "seconds"}
    assert got == {k: v for k, v in direct.items() if k != "seconds"}


# --------------------------------------------------------------------------- interrupt, resume
def test_resume_skips_the_points_already_in_the_file(small_local, tmp_path):
    full, _, _ = small_local
    partial = dict(full)
    first, fourth = dict(full["points"][0]), dict(full["points"][3])
    first["seconds"] = fourth["seconds"] = -1.0  # mark: a reused point keeps it
    partial["points"] = [fourth, first]
    partial["complete"] = False
    out = tmp_path / "s.json"
    out.write_text(json.dumps(partial))
    assert run_cli([*SMALL, "--out", str(out), "--resume"]) == 0
    doc = json.loads(out.read_text())
    assert doc["complete"] is True and len(doc["points"]) == 6
    assert [p["seconds"] == -1.0 for p in doc["points"]] == [True, False, False, True, False,
                                                             False]
    assert without_seconds(doc) == without_seconds(full)


def test_resume_refuses_a_file_of_another_sweep(small_local, tmp_path, capsys):
    full, _, _ = small_local
    out = tmp_path / "s.json"
    out.write_text(json.dumps(full))
    argv = [a if a != "5" else "6" for a in SMALL]  # another depth
    assert run_cli([*argv, "--out", str(out), "--resume"]) == 2
    assert "different depth" in capsys.readouterr().err
    out.write_text("{not json")
    assert run_cli([*SMALL, "--out", str(out), "--resume"]) == 2


def test_ctrl_c_keeps_the_finished_points_and_resume_completes(small_local, tmp_path,
                                                               monkeypatch, capsys):
    full, _, _ = small_local
    real = sweep.evaluate_point
    calls = {"n": 0}

    def interrupted_on_the_third(task):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(sweep, "evaluate_point", interrupted_on_the_third)
    out = tmp_path / "s.json"
    assert run_cli([*SMALL, "--out", str(out)]) == 130
    assert "--resume" in capsys.readouterr().err
    doc = json.loads(out.read_text())
    assert doc["complete"] is False and len(doc["points"]) == 2
    assert without_seconds(doc) == without_seconds(full)[:2]
    monkeypatch.setattr(sweep, "evaluate_point", real)
    spec = SweepSpec(ClimberParams.from_name("table1"),
                     parse_vary(["i_nd=0.45,0.6", "a_nd=0.45:0.55:3"]), depth=5,
                     source="table1")
    res = run_sweep(spec, out, resume=True, progress=False)
    assert res.reused == 2 and res.computed == 4
    assert without_seconds(json.loads(out.read_text())) == without_seconds(full)


def test_the_file_grows_as_points_complete(tmp_path, monkeypatch):
    real = sweep.evaluate_point
    out = tmp_path / "s.json"
    seen = []

    def checking(task):
        doc = json.loads(out.read_text())  # a valid document at every moment
        seen.append(len(doc["points"]))
        return real(task)

    monkeypatch.setattr(sweep, "evaluate_point", checking)
    spec = SweepSpec(ClimberParams.from_name("table1"), parse_vary(["i_nd=0.4,0.5,0.6"]),
                     depth=3)
    run_sweep(spec, out, progress=False, flush_seconds=0.0)
    assert seen == [0, 1, 2]
    assert len(json.loads(out.read_text())["points"]) == 3


# --------------------------------------------------------------------------- dask
def test_dask_results_equal_the_local_executor_exactly(small_local, tmp_path):
    """A real LocalCluster of two worker processes (on 127.0.0.1), reached by --scheduler,
    then the command's own LocalCluster (--workers 2): every field but the timing equal."""
    from distributed import Client, LocalCluster

    full, _, _ = small_local
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", silence_logs=40) as cluster:
        with Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
        out = tmp_path / "remote.json"
        assert run_cli([*SMALL, "--out", str(out), "--executor", "dask",
                        "--scheduler", cluster.scheduler_address]) == 0
    remote = json.loads(out.read_text())
    assert remote["executor"] == "dask" and remote["complete"] is True
    assert without_seconds(remote) == without_seconds(full)
    out2 = tmp_path / "own.json"
    assert run_cli([*SMALL, "--out", str(out2), "--executor", "dask", "--workers", "2"]) == 0
    assert without_seconds(json.loads(out2.read_text())) == without_seconds(full)


def test_a_sweep_says_which_world_it_was_measured_in(tmp_path):
    from dataclasses import replace as _replace

    from fws_planner.core.obstacles import Obstacle

    ob = Obstacle("rail", ((0.1, 0.2), (0.2, 0.2), (0.2, 0.21), (0.1, 0.21)))
    params = _replace(ClimberParams.from_name("table1"), obstacles=(ob,), link_radius=0.002)
    header = SweepSpec(params, parse_vary(["i_nd=0.5"]), depth=3).header()
    assert header["world"] == {"solid_walls": True, "link_radius": 0.002,
                               "limbs_share_plane": False, "obstacles": ["rail"]}
    paper = SweepSpec(params.paper_world(), parse_vary(["i_nd=0.5"]), depth=3).header()
    assert paper["world"]["solid_walls"] is False and paper["world"]["obstacles"] == []
