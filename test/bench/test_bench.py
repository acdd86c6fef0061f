"""The benchmark's smallest case runs end to end, so the benchmark cannot rot.

No timing is asserted: only the structure of the report and invariants that must hold
whatever the machine (sound default labels, positive ratios, consistent counts).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

import fws_planner.bench as bench
from fws_planner.bench import BenchConfig
from fws_planner.bench.pathcheck import check_points
from fws_planner.bench.reference import grid_keys
from fws_planner.cli.parser import main
from fws_planner.core import margin
from fws_planner.planning.graph import grid_components

SUMMARY_KEYS = {"depth", "speedup_vs_grid_lp", "speedup_vs_paper", "false_feasible_default",
                "fw_success_rate", "ompl_success_rate", "fw_mb",
                # issue 12
                "coverage_by_depth", "coverage_bound_by_depth", "decidable_mixed_area_by_depth",
                "coverage_bound_points_by_depth",
                "uniform_mixed_area_by_depth", "build_seconds_by_depth", "fw_certified_rate",
                "margin_cost_ratio_max", "margin_cost_ratio_median", "ab_margin_cost_ratio",
                "bottleneck_vs_ompl", "bottleneck_vs_maximin_min", "bracket_ratio_by_depth",
                "brackets_hold_truth",
                # issue 18
                "world_depth", "world_coverage_min", "world_coverage_bound_min",
                "world_coverage", "world_obstacles_coverage_min", "world_wrong_labels",
                "world_cost_ratio", "world_cost_ratio_solid_max", "solid_removed_share",
                "ab_solid_refused"}


@pytest.fixture(scope="module")
def tiny_report():
    cfg = replace(BenchConfig.tiny(), memory=True)
    return bench.run_benchmarks(cfg)


def test_tiny_run_json_structure(tiny_report):
    doc = json.loads(json.dumps(tiny_report.to_dict()))
    assert SUMMARY_KEYS <= set(doc["summary"])
    for key in ("config", "machine", "build", "throughput", "planning", "memory", "targets",
                "paths", "brackets", "world"):
        assert key in doc
    s = doc["summary"]
    assert s["depth"] == 3
    assert s["false_feasible_default"] == 0
    assert s["speedup_vs_grid_lp"] > 0 and s["speedup_vs_paper"] > 0
    assert 0 <= s["fw_success_rate"] <= 1 and 0 <= s["ompl_success_rate"] <= 1
    assert s["fw_mb"] > 0
    methods = {r["method"] for r in doc["build"]}
    assert methods == {"default", "paper", "grid_lp", "grid_vectorised"}
    assert doc["machine"]["nproc"] >= 1 and doc["machine"]["cpu"]
    assert {r["method"] for r in doc["planning"]["summary"]} == {
        "fw_distance", "fw_margin", "fw_bottleneck", "ompl_rrtconnect"}
    assert doc["planning"]["pair_count"] == 2
    assert len(doc["planning"]["pairs"]) == 4 * 2  # three FW weights and OMPL per pair
    default = next(r for r in doc["build"] if r["method"] == "default")
    assert 0 <= default["coverage"] <= default["coverage_bound"] <= 1  # depth 3: coarse
    # the dense per-leaf check contains a finest leaf's reference points: a tighter bound
    assert default["coverage_bound"] <= default["coverage_bound_points"] <= 1
    assert 0 <= default["decidable_mixed_area"] <= default["unresolved_area"] + 1e-9
    assert s["brackets_hold_truth"] is True
    assert {b["table"] for b in doc["brackets"]} == {"table1"}
    # the world benchmark: table1 with solid walls and table2 with the example obstacles,
    # both poses; no wrong label; solid walls refuse the paper's A -> B in both poses
    w = doc["world"]
    assert w["depth"] == 3 and s["world_wrong_labels"] == 0
    assert {(r["table"], r["pose"], r["world"]) for r in w["coverage"]} == {
        ("table1", 1, "solid"), ("table1", 2, "solid"), ("table2", 1, "solid+obstacles"),
        ("table2", 2, "solid+obstacles")}
    assert 0 <= s["world_coverage_min"] <= s["world_coverage_bound_min"] <= 1
    assert 0 < s["solid_removed_share"]["table1/pose1"] < 1
    assert s["world_cost_ratio"] > 0 and s["ab_solid_refused"] is True
    assert {t["name"] for t in doc["targets"]} >= {"world_coverage_depth_3",
                                                   "world_wrong_labels", "world_cost_ratio"}


def test_tiny_run_invariants(tiny_report):
    rows = {r.method: r for r in tiny_report.build}
    d, lp, vec = rows["default"], rows["grid_lp"], rows["grid_vectorised"]
    assert d.false_feasible_cells == 0 and d.misclassified_area == 0
    # the LP grid and the vectorised grid label every solved point alike
    assert lp.label_disagreements == 0 and lp.extrapolated_from == 40
    assert lp.cells == vec.cells == 4 ** 3
    assert lp.misclassified_area == vec.misclassified_area
    for r in tiny_report.build:
        assert r.seconds > 0 and r.d_star_evaluations > 0
        assert r.unresolved_area >= 0 and r.misclassified_area >= 0
        assert r.uniform_mixed_area is None or r.uniform_mixed_area <= r.unresolved_area
    for t in tiny_report.throughput:
        assert t.configs_per_second > 0 and t.slowdown_vs_vectorised > 0
        assert t.max_abs_diff is not None and t.max_abs_diff < 1e-3 * 300
    # every returned path is re-checked; FW paths must be feasible at every dense sample
    for p in tiny_report.pairs:
        if p.success and p.method.startswith("fw_"):
            assert p.infeasible_samples == 0 and p.min_d_star > 0
            assert p.certified and p.margin_cost > 0
        if p.success:
            assert p.min_d_star <= p.endpoint_d_star + 1e-9
    assert any(not p.reference_connected for p in tiny_report.pairs)
    text = bench.format_report(tiny_report)
    assert "Targets" in text and "summary:" in text
    md = bench.markdown_tables(tiny_report.to_dict())
    assert md.count("| default |") == 1 and "`summary`" in md
    assert "| table2 | 1 | solid+obstacles |" in md and "7. The robot in its world" in text


def test_every_benchmark_but_the_world_one_runs_in_the_papers_world():
    """Issue 18: the existing rows keep measuring the paper's world (no walls, no
    obstacles), whatever the parameters' default world."""
    for table in ("table1", "table2", "table3"):
        for pose in (1, 2):
            p = bench.model_of(table, pose).params
            assert not p.solid_walls and not p.obstacles and not p.has_geometry
            assert p == bench.params_of(table).paper_world()
    solid = bench.params_of("table2", "solid")
    assert solid.solid_walls and solid.paper_world() == bench.params_of("table2")
    with pytest.raises(ValueError):
        bench.params_of("table2", "moon")


def test_dense_maximin_agrees_with_the_planner_widest_path():
    """The bench's maximin (binary search over components) and the planner's fine grid
    (maximum spanning tree) answer the same question on their own grids: on one grid of the
    same points they agree exactly."""
    from fws_planner.bench.optimum import DenseGrid

    model = bench.model_of("table2")
    g = DenseGrid(model, level=6)
    rng = np.random.default_rng(2)
    ok = np.nonzero(g.feasible)[0]
    for _ in range(4):
        s, t = rng.choice(ok, 2, replace=False)
        best = g.maximin(g.points[s], g.points[t])
        assert best <= min(g.d_star[s], g.d_star[t]) + 1e-9
        # brute force: the largest level at which s and t are still connected
        u, v = g.edges()
        cap = np.minimum(g.d_star[u], g.d_star[v])
        import scipy.sparse
        from scipy.sparse.csgraph import connected_components

        brute = -np.inf
        for level in np.sort(np.unique(cap))[::-1]:
            keep = cap >= level
            adj = scipy.sparse.coo_matrix((np.ones(int(keep.sum())), (u[keep], v[keep])),
                                          shape=(g.points.shape[0],) * 2)
            lab = connected_components(adj, directed=False)[1]
            if lab[s] == lab[t]:
                brute = float(level)
                break
        assert best == pytest.approx(min(brute, g.d_star[s], g.d_star[t]))


def test_reference_labels_match_margin():
    model = bench.model_of("table2")
    ref = bench.reference_grid(model, 2)
    assert ref.points.shape == (16 * 16, 2)
    assert np.array_equal(ref.feasible, margin.feasible(model, ref.points))
    assert math.isclose(ref.point_area * ref.points.shape[0], (2 * np.pi) ** 2)


def test_false_feasible_counting_catches_a_wrong_label():
    """A grid whose every cell claims feasible has false-feasible cells exactly where the
    reference finds an infeasible point."""
    model = bench.model_of("table1")
    ref = bench.reference_grid(model, 3)
    acc = bench.grid_accuracy(model, 8, np.ones(64, dtype=bool), ref)
    cells = grid_keys(model, ref.points, 8)
    assert acc.false_feasible_cells == np.unique(cells[~ref.feasible]).size > 0
    assert math.isclose(acc.misclassified_area, (~ref.feasible).sum() * ref.point_area)


def test_periodic_components_wrap():
    mask = np.zeros((6, 6), dtype=bool)
    mask[:, 0] = mask[:, 5] = True  # two columns joined only across the seam
    assert periodic_count(mask, (False, True)) == 1
    assert periodic_count(mask, (False, False)) == 2


def periodic_count(mask, periodic):
    return int(grid_components(mask, periodic).max()) + 1


def test_densify_goes_the_short_way_round():
    model = bench.model_of("table1")
    pts = check_points(model, np.array([[3.0, 0.0], [-3.0, 0.0]]), 0.05)
    assert np.all(np.abs(pts[:, 0]) >= 3.0 - 1e-12)  # across the seam, not through 0


def test_cli_bench_is_registered(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--help"])
    assert exc.value.code == 0
    assert "--quick" in capsys.readouterr().out
