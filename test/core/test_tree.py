"""The 2^n-tree: sound labels (dense sampling), genericity in n, merge, point location."""

from __future__ import annotations

import numpy as np
import pytest

from fws_planner.core import margin
from fws_planner.core.analytic import BallModel
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import ParameterError


def sample_cells(fw, sel, per_cell, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = fw.lo[sel], fw.hi[sel]
    u = rng.uniform(size=(len(sel), per_cell, fw.model.dim))
    # include the corners' neighbourhood: closed boxes, so push a few samples to the faces
    u[:, :2] = np.round(u[:, :2])
    return lo[:, None, :] + u * (hi - lo)[:, None, :]


def mislabelled(fw, per_cell=16, seed=0):
    """(cells labelled feasible holding an infeasible sample, and the converse)."""
    out = []
    for label in (FEASIBLE, INFEASIBLE):
        sel = np.nonzero(fw.label == label)[0]
        q = sample_cells(fw, sel, per_cell, seed)
        f = margin.feasible(fw.model, q)
        bad = (~f).any(axis=1) if label == FEASIBLE else f.any(axis=1)
        out.append(int(bad.sum()))
    return tuple(out)


@pytest.mark.parametrize("name", ("table1", "table2", "table3"))
@pytest.mark.parametrize("pose", (1, 2))
def test_default_labels_hold_under_dense_sampling_at_depth_6(name, pose):
    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name(name), pose=pose), depth=6)
    assert fw.stats.count["feasible"] > 0 and fw.stats.count["infeasible"] > 0
    assert mislabelled(fw, per_cell=24) == (0, 0)


def test_labels_hold_with_joint_ranges_and_a_sideways_load():
    p = ClimberParams.from_name("table2").with_overrides({
        "joint_min": "-2.8,-3.0,-2.8", "joint_max": "2.8,3.0,2.8", "load": "40,-300,5"})
    fw = build_force_workspace(PlanarClimber(p), depth=6)
    assert fw.stats.count["feasible"] > 0
    assert mislabelled(fw, per_cell=16, seed=2) == (0, 0)


def test_paper_test_runs_and_its_disagreement_is_reported(record_property, capsys):
    model = PlanarClimber(ClimberParams.from_name("table1"))
    default = build_force_workspace(model, depth=5)
    paper = build_force_workspace(model, depth=5, test="paper")
    assert paper.stats.count["feasible"] > 0
    bad_paper = mislabelled(paper, per_cell=64, seed=4)
    bad_default = mislabelled(default, per_cell=64, seed=4)
    # disagreement of labels at sample points where both decided
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, (20000, 2))
    a, b = default.label_at(q), paper.label_at(q)
    decided = (a != MIXED) & (b != MIXED)
    disagree = float(np.mean(a[decided] != b[decided]))
    record_property("paper_false_feasible_cells", bad_paper[0])
    record_property("paper_false_infeasible_cells", bad_paper[1])
    record_property("label_disagreement_where_both_decided", disagree)
    with capsys.disabled():
        print(f"\n[paper test, table1 depth 5] mislabelled cells (feasible, infeasible) = "
              f"{bad_paper}; default = {bad_default}; disagreement where both decided = "
              f"{disagree:.4f}")
    assert bad_default == (0, 0)
    assert paper.stats.d_star_evaluations > default.stats.d_star_evaluations


@pytest.mark.parametrize(("dim", "depth"), [(1, 8), (2, 6), (3, 5)])
def test_tree_is_generic_in_n(dim, depth):
    model = BallModel(dim=dim)
    fw = build_force_workspace(model, depth=depth)
    assert fw.index.shape[1] == dim
    assert mislabelled(fw, per_cell=16) == (0, 0)
    # leaves tile the root box exactly
    vol = np.prod(fw.side(fw.level), axis=-1).sum()
    assert np.isclose(vol, (2 * np.pi) ** dim)
    # feasible volume converges to the exact one: reach ball minus obstacle ball
    from math import gamma, pi

    def ball(r):
        return pi ** (dim / 2) / gamma(dim / 2 + 1) * r**dim

    exact = ball(model.reach_radius) - ball(model.radius)
    feas, mixed = fw.area(FEASIBLE), fw.area(MIXED)
    assert feas <= exact + 1e-9 <= feas + mixed + 1e-9


def test_point_location_finds_the_containing_leaf():
    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=6)
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, (3000, 2))
    leaf = fw.locate(q)
    assert np.all(leaf >= 0)
    assert np.all((fw.lo[leaf] <= q) & (q <= fw.hi[leaf]))
    # wrapping: q and q + 2 pi are the same place
    assert np.array_equal(fw.locate(q + 2 * np.pi), leaf)


def test_merge_keeps_every_label_and_reduces_leaves():
    model = PlanarClimber(ClimberParams.from_name("table1"))
    plain = build_force_workspace(model, depth=6)
    merged = build_force_workspace(model, depth=6, merge=True)
    assert merged.n_leaves < plain.n_leaves
    q = np.random.default_rng(2).uniform(-np.pi, np.pi, (20000, 2))
    assert np.array_equal(plain.label_at(q), merged.label_at(q))
    assert mislabelled(merged) == (0, 0)


def test_cells_carry_d_star_and_binding():
    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=6)
    cells = fw.cells()
    assert len(cells) == fw.n_leaves
    feas = [c for c in cells if c["label"] == "feasible"]
    assert all(c["d_star"] is not None and c["d_star"] > 0 for c in feas)
    names = {c["binding"] for c in cells}
    assert {"kinematic", "actuator_1", "actuator_2", "actuator_3"} <= names
    out = [c for c in cells if c["binding"] == "kinematic"]
    assert all(c["label"] != "feasible" for c in out)


def test_an_unreachable_stance_gives_an_empty_fw():
    # walls further apart than both limbs can span
    p = ClimberParams.from_name("table1").with_overrides({"L": "0.7"})
    fw = build_force_workspace(PlanarClimber(p), depth=5)
    assert fw.stats.count["feasible"] == 0 and fw.stats.count["mixed"] == 0


def test_bad_depth_and_test_are_refused():
    model = PlanarClimber(ClimberParams.from_name("table1"))
    with pytest.raises(ParameterError, match="depth"):
        build_force_workspace(model, depth=-1)
    with pytest.raises(ParameterError, match="test"):
        build_force_workspace(model, depth=3, test="magic")


def test_derived_data_is_built_once_under_concurrent_first_calls():
    """A burst of first calls (the node's request threads on a new FW) builds a derived
    value once: the others wait for it and get the same object; a build that raises
    stores nothing, and the next call builds again."""
    import threading
    import time

    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=3)
    builds: list[int] = []

    def slow(_fw):
        builds.append(1)
        time.sleep(0.05)
        return object()

    got: list[object] = []
    start = threading.Barrier(8)

    def call():
        start.wait()
        got.append(fw.derived("slow", slow))

    threads = [threading.Thread(target=call) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(builds) == 1 and len(got) == 8 and all(g is got[0] for g in got)

    def broken(_fw):
        raise RuntimeError("no")

    with pytest.raises(RuntimeError):
        fw.derived("late", broken)
    assert fw.derived("late", lambda _fw: 7) == 7
