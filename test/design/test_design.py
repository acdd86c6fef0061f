"""Design studies: non-dimensional parameters, their invariance, body-space measures, Figure 9."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from fws_planner.cli import parser as cli
from fws_planner.core.bodyspace import GEOMETRIC, JOINT_RANGE, OBSTACLE, body_map
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import build_force_workspace
from fws_planner.design.measures import (
    DESIGN_KEYS,
    apply_values,
    lens_mask,
    measure,
    measure_reference,
    obstacle_regions,
    value_of,
)
from fws_planner.exceptions import ParameterError
from fws_planner.viz.design_figures import (
    chart_matrix,
    demo,
    plot_design_chart,
)

TABLE1 = ClimberParams.from_name("table1")
FIG9 = (0.411, 0.499, 0.587, 0.675)


# --------------------------------------------------------------------------- parameters
def test_non_dimensional_keys_resolve_with_w_and_l():
    p = apply_values(TABLE1, {"i_nd": 0.6, "a_nd": 0.55, "b_nd": 0.45, "h_nd": 0.1,
                              "mu_left": 0.6})
    WL = TABLE1.W * TABLE1.L
    assert p.tau_max == pytest.approx((0.6 * WL,) * 3, rel=1e-15)
    assert p.tau_min == tuple(-t for t in p.tau_max)
    assert (p.a, p.b, p.h) == pytest.approx((0.55 * 0.304, 0.45 * 0.304, 0.0304), rel=1e-15)
    assert p.mu_left == 0.6 and p.mu_right == TABLE1.mu_right and p.W == TABLE1.W


def test_dimensional_keys_first_then_non_dimensional_with_the_new_w_and_l():
    p = apply_values(TABLE1, {"i_nd2": 1.0, "W": 10.0, "L": 0.5, "ab_nd": 0.6})
    assert p.tau_max == pytest.approx((5.74, 5.0, 5.74))
    assert p.tau_min == pytest.approx((-5.74, -5.0, -5.74))
    assert (p.a, p.b) == pytest.approx((0.3, 0.3))
    # i_nd sets all joints, i_ndK then overrides joint K, whatever the dict order
    q = apply_values(TABLE1, {"i_nd3": 0.2, "i_nd": 0.5})
    assert [t / (TABLE1.W * TABLE1.L) for t in q.tau_max] == pytest.approx([0.5, 0.5, 0.2])


def test_a_point_changes_only_the_fields_its_keys_name():
    p = apply_values(TABLE1, {"i_nd": 0.5})
    assert (p.a, p.b, p.h, p.L, p.W) == (TABLE1.a, TABLE1.b, TABLE1.h, TABLE1.L, TABLE1.W)


@pytest.mark.parametrize("values", [
    {"i_nd": -0.1}, {"a_nd": 0.0}, {"ab_nd": -1}, {"i_nd": "x"}, {"a_nd": float("nan")},
    {"nope": 1.0}, {"W": -1.0}, {"mu_left": -0.5},
])
def test_meaningless_design_values_are_refused(values):
    with pytest.raises(ParameterError):
        apply_values(TABLE1, values)


@pytest.mark.parametrize("key", [k for k in DESIGN_KEYS])
def test_value_of_reads_back_what_apply_values_set(key):
    v = 0.37 if key not in ("W", "L") else 1.7
    assert value_of(apply_values(TABLE1, {key: v}), key) == pytest.approx(v, rel=1e-12)


def test_table1_is_the_papers_design_point():
    assert value_of(TABLE1, "i_nd") == pytest.approx(0.499, abs=5e-4)
    assert value_of(TABLE1, "a_nd") == value_of(TABLE1, "b_nd") == 0.5


# --------------------------------------------------------------------------- invariance
def scaled(p: ClimberParams, k_force: float = 1.0, k_length: float = 1.0,
           scale_torques: bool = True) -> ClimberParams:
    """W times k_force; L, a, b, h times k_length; torques times both (so i_nd is kept)."""
    kt = k_force * k_length if scale_torques else 1.0
    return p.with_overrides({
        "W": p.W * k_force, "L": p.L * k_length, "a": p.a * k_length, "b": p.b * k_length,
        "h": p.h * k_length,
        "tau_max": ",".join(repr(t * kt) for t in p.tau_max),
        "tau_min": ",".join(repr(t * kt) for t in p.tau_min),
    })


def leaves(p: ClimberParams, pose: int, depth: int = 6):
    """The FW's leaves, sorted by (level, index): the cells of C-space and their labels."""
    fw = build_force_workspace(PlanarClimber(p, pose=pose), depth=depth)
    order = np.lexsort((fw.index[:, 1], fw.index[:, 0], fw.level))
    return fw, fw.level[order], fw.index[order], fw.label[order], fw.d_star[order] / p.W


# A design off every symmetry: unequal links, a step between the contacts, two frictions.
ND_POINT = {"i_nd1": 0.52, "i_nd2": 0.47, "i_nd3": 0.6, "a_nd": 0.55, "b_nd": 0.47,
            "h_nd": 0.13, "mu_left": 0.7, "mu_right": 0.9}


@pytest.mark.parametrize("pose", [1, 2])
@pytest.mark.parametrize("k_force,k_length", [(3.7, 1.0), (0.41, 1.0), (1.0, 2.3),
                                              (1.0, 0.137), (26.0, 9.5)])
def test_labels_of_every_cell_are_unchanged_by_the_scalings(pose, k_force, k_length):
    """What is compared: the FW itself, leaf by leaf. Every design's tree lives on the same
    C-space box [-pi, pi)^2 (the root does not depend on the parameters), so two FWs are
    equal when they have the same leaves (level and integer index) with the same labels;
    no common refinement is needed, and a structural difference fails the test. The
    claim holds exactly, not just up to a tolerance, for these non-power-of-two factors
    (the interval tests' decisions are far from their rounding slack here); d*/W agrees
    to rounding."""
    base = apply_values(TABLE1, ND_POINT)
    _, lev0, idx0, lab0, d0 = leaves(base, pose)
    _, lev, idx, lab, d = leaves(scaled(base, k_force, k_length), pose)
    assert lev.shape == lev0.shape
    assert np.array_equal(lev, lev0) and np.array_equal(idx, idx0)
    assert np.array_equal(lab, lab0)
    assert (lab0 == FEASIBLE).sum() > 100 and (lab0 == 0).sum() > 100
    fin = np.isfinite(d0)
    assert np.array_equal(fin, np.isfinite(d))
    assert np.allclose(d[fin], d0[fin], rtol=1e-9, atol=1e-12)


def test_resolving_one_non_dimensional_point_with_other_w_and_l_gives_the_same_fw():
    _, lev0, idx0, lab0, _ = leaves(apply_values(TABLE1, ND_POINT), 1)
    other = TABLE1.with_overrides({"W": 300.0, "L": 1.0})  # table2's W and L
    _, lev, idx, lab, _ = leaves(apply_values(other, ND_POINT), 1)
    assert np.array_equal(lev, lev0) and np.array_equal(idx, idx0)
    assert np.array_equal(lab, lab0)


@pytest.mark.parametrize("k_force,k_length", [(3.7, 1.0), (1.0, 2.3)])
def test_the_invariance_needs_the_torques_scaled_too(k_force, k_length):
    """Control: the comparison above can fail. Scaling W (or the lengths) while the
    torque limits stay put changes i_nd, and the labels change."""
    base = apply_values(TABLE1, ND_POINT)
    _, lev0, idx0, lab0, _ = leaves(base, 1)
    _, lev, idx, lab, _ = leaves(scaled(base, k_force, k_length, scale_torques=False), 1)
    same = lev.shape == lev0.shape and np.array_equal(idx, idx0) and np.array_equal(lab, lab0)
    assert not same


def test_body_space_measures_scale_with_the_lengths():
    base = apply_values(TABLE1, ND_POINT)
    m0 = measure(build_force_workspace(PlanarClimber(base), depth=6))
    k = 2.3
    m = measure(build_force_workspace(PlanarClimber(scaled(base, 1.7, k)), depth=6))
    # the trees are equal leaf by leaf (above); a raster cell centre that lies on a leaf
    # boundary may land on either side after scaling: allow two raster cells
    cell = m.resolution**2 * (1 + 1e-9)  # two whole cells, not less by a rounding error
    assert m.feasible_area == pytest.approx(k * k * m0.feasible_area, abs=2 * cell)
    assert m.vertical_reach == pytest.approx(k * m0.vertical_reach, abs=2 * m.resolution)
    assert m.components == m0.components
    for name, a in m0.obstacles.items():
        assert m.obstacles[name] == pytest.approx(k * k * a, abs=2 * cell)
    # the lens is evaluated at raster cell centres: a centre on its edge may flip
    assert m.feasible_fraction == pytest.approx(m0.feasible_fraction, abs=1e-4)


# --------------------------------------------------------------------------- measures
@pytest.fixture(scope="module")
def fw6():
    return build_force_workspace(PlanarClimber(TABLE1, pose=1), depth=6)


@pytest.mark.parametrize("elbow,connectivity", [("down", 1), ("up", 2)])
def test_vectorised_measures_equal_the_cell_by_cell_reference(fw6, elbow, connectivity):
    res = TABLE1.L / 25
    fast = measure(fw6, resolution=res, elbow=elbow, connectivity=connectivity,
                   min_component_area=4 * res * res)
    ref = measure_reference(fw6, resolution=res, elbow=elbow, connectivity=connectivity,
                            min_component_area=4 * res * res)
    assert fast.components == ref.components
    assert fast.small_components == ref.small_components
    assert fast.vertical_reach == ref.vertical_reach
    for f in ("feasible_area", "reachable_area", "feasible_fraction", "unresolved_area",
              "unresolved_lens_area"):
        assert getattr(fast, f) == pytest.approx(getattr(ref, f), rel=1e-12)
    assert fast.obstacles.keys() == ref.obstacles.keys()
    for k in fast.obstacles:
        assert fast.obstacles[k] == pytest.approx(ref.obstacles[k], rel=1e-12, abs=1e-15)
    assert fast.feasible_area > 0 and fast.components >= 1


def test_measures_are_consistent_with_the_body_map(fw6):
    m = measure(fw6)
    bm = body_map(fw6, resolution=m.resolution)
    blocked = bm.area(OBSTACLE) + bm.area(JOINT_RANGE) + bm.area(GEOMETRIC)
    assert bm.area(GEOMETRIC) > 0  # solid walls
    assert sum(m.obstacles.values()) == pytest.approx(blocked, rel=1e-12)
    assert 0 < m.feasible_area < m.reachable_area
    assert m.feasible_fraction == pytest.approx(m.feasible_area / m.reachable_area)
    # the lens of table1 (a + b = L, h = 0): two discs of radius L, area (2pi/3 - sqrt3/2) L^2
    lens = (2 * math.pi / 3 - math.sqrt(3) / 2) * TABLE1.L**2
    assert m.reachable_area == pytest.approx(lens, rel=0.01)
    # the body rises at most over the lens: +- L sqrt(3)/2
    assert 0 < m.vertical_reach <= math.sqrt(3) * TABLE1.L
    # every feasible raster cell lies in the lens
    free = bm.category == 2
    assert not np.any(free & ~lens_mask(TABLE1, bm.x, bm.y))


def test_an_empty_fw_measures_zero():
    weak = apply_values(TABLE1, {"i_nd": 0.05})
    m = measure(build_force_workspace(PlanarClimber(weak), depth=5))
    assert m.feasible_area == 0 and m.components == 0 and m.vertical_reach == 0.0
    assert m.feasible_fraction == 0.0 and m.reachable_area > 0


def test_two_separate_feasible_regions_are_two_components_and_reach_is_per_component():
    """A synthetic FW stand-in: reuse the measure on a hand-made body map."""
    fw = build_force_workspace(PlanarClimber(TABLE1), depth=4)
    bm = body_map(fw, resolution=TABLE1.L / 30)
    cat = np.zeros_like(bm.category)
    cat[5:15, 10:12] = 2      # tall thin block: 10 rows
    cat[20:24, 11:21] = 2     # short wide block: 4 rows
    cat[30, 30] = 2           # a speck
    from dataclasses import replace

    m = measure(fw, bm=replace(bm, category=cat), min_component_area=2 * bm.resolution**2)
    assert m.components == 2 and m.small_components == 1
    assert m.vertical_reach == pytest.approx(9 * bm.resolution)
    cat[15:20, 11] = 2        # join the blocks through one column of cells
    m = measure(fw, bm=replace(bm, category=cat), min_component_area=2 * bm.resolution**2)
    assert m.components == 1 and m.vertical_reach == pytest.approx(18 * bm.resolution)


# --------------------------------------------------------------------------- Figure 9
@pytest.fixture(scope="module")
def fig9_doc(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig9") / "fig9.json"
    rc = cli.main(["sweep", "--params", "table1", "--vary", "i_nd=0.411,0.499,0.587,0.675",
                   "--pose", "1", "--out", str(out), "--no-progress"])
    assert rc == 0
    return json.loads(out.read_text())


def test_figure9_trend_feasible_area_grows_and_every_obstacle_shrinks(fig9_doc):
    pts = fig9_doc["points"]
    assert [p["values"]["i_nd"] for p in pts] == list(FIG9)
    area = [p["feasible_area"] for p in pts]
    assert all(b > a for a, b in itertools.pairwise(area)), area
    frac = [p["feasible_fraction"] for p in pts]
    assert all(b > a for a, b in itertools.pairwise(frac))
    for name in ("actuator_1", "actuator_2", "actuator_3"):
        ob = [p["obstacles"][name] for p in pts]
        assert ob[0] > 0, name
        assert all(b < a for a, b in itertools.pairwise(ob)), (name, ob)
    # friction alone never binds an obstacle: it is always actuator k against a wall
    assert all(p["obstacles"]["friction_left"] == 0 for p in pts)


def test_table1_obstacles_sit_where_the_paper_puts_a_b_and_c():
    fw = build_force_workspace(PlanarClimber(TABLE1, pose=1), depth=7)
    bm = body_map(fw, resolution=TABLE1.L / 150)
    regions = obstacle_regions(fw, bm)
    largest = {}
    for r in regions:  # sorted largest first
        largest.setdefault(r.binding, r)
    L = TABLE1.L
    a, b, c = largest["actuator_1"], largest["actuator_2"], largest["actuator_3"]
    assert a.centroid[0] < L / 3                                   # A: near the left wall
    assert abs(b.centroid[0] - L / 2) < L / 10 and b.centroid[1] < 0  # B: below the middle
    assert c.centroid[0] > 2 * L / 3                               # C: near the right wall
    # mirror images of each other (to within the tree's grid)
    assert abs(a.centroid[0] - (L - c.centroid[0])) < L / 20
    assert c.area == pytest.approx(a.area, rel=0.35)
    for r in (a, b, c):  # the label point is inside its region
        q = fw.model.ik_body(np.array(r.anchor), "down")
        assert fw.label_at(q[None, :])[0] == 0


def test_figure9_demo_writes_the_small_multiples(tmp_path):
    lines = demo(tmp_path)
    png = tmp_path / "fig9_i_nd.png"
    assert png.is_file() and png.stat().st_size > 20_000
    assert len(lines) == 6 and "0.411" in lines[1] and str(png) in lines[-1]


def test_design_chart_places_values_and_draws(tmp_path):
    doc = {"varied": ["a_nd", "i_nd"], "vary": {"a_nd": [0.4, 0.5, 0.6], "i_nd": [0.45, 0.55]},
           "pose": 1, "depth": 5, "params_source": "table1", "points": []}
    for a in (0.4, 0.5, 0.6):
        for i in (0.45, 0.55):
            doc["points"].append({"values": {"a_nd": a, "i_nd": i}, "feasible_fraction": a * i,
                                  "vertical_reach": a})
    xs, ys, Z = chart_matrix(doc, "feasible_fraction")
    assert list(xs) == [0.4, 0.5, 0.6] and list(ys) == [0.45, 0.55]
    assert Z[1, 2] == pytest.approx(0.6 * 0.55) and Z[0, 0] == pytest.approx(0.4 * 0.45)
    doc["points"].pop()
    assert np.isnan(chart_matrix(doc, "vertical_reach")[2][1, 2])
    out = plot_design_chart(doc, tmp_path / "chart.png", measure="vertical_reach")
    assert out.is_file() and out.stat().st_size > 10_000


# --------------------------------------------------------------------------- brackets
@pytest.mark.parametrize("name", ("table1", "table2", "table3"))
def test_the_bracket_holds_the_truth_on_the_same_raster(name):
    """feasible_area <= truth <= feasible_area + unresolved_area, the truth being the raster
    cells whose centre is feasible pointwise (a sound labelling cannot do otherwise)."""
    from fws_planner.design.measures import true_feasible_area

    model = PlanarClimber(ClimberParams.from_name(name))
    fw = build_force_workspace(model, depth=6)
    bm = body_map(fw, resolution=0.004 * model.params.L / 0.304)
    m = measure(fw, resolution=bm.resolution, bm=bm)
    area = true_feasible_area(model, bm)
    lo, hi = m.feasible_area_bounds
    assert lo <= area <= hi and lo < hi <= lo + m.unresolved_area
    f_lo, f_hi = m.feasible_fraction_bounds
    assert f_lo == pytest.approx(m.feasible_fraction) and f_lo < f_hi <= 1.0
    assert m.to_dict()["feasible_area_bounds"] == [lo, hi]


def test_bracket_figures_draw(tmp_path):
    from fws_planner.viz.design_figures import (
        plot_bracket_by_depth,
        plot_design_chart,
        plot_measure_line,
    )

    doc = {"varied": ["a_nd", "i_nd"], "vary": {"a_nd": [0.4, 0.5], "i_nd": [0.45, 0.55]},
           "pose": 1, "depth": 5, "params_source": "table1", "points": []}
    for a in (0.4, 0.5):
        for i in (0.45, 0.55):
            lo = a * i
            doc["points"].append({"values": {"a_nd": a, "i_nd": i}, "feasible_fraction": lo,
                                  "feasible_fraction_bounds": [lo, lo + 0.1]})
    assert plot_design_chart(doc, tmp_path / "c.png").stat().st_size > 10_000
    line = {"varied": ["i_nd"], "vary": {"i_nd": [0.45, 0.55]},
            "points": [{"values": {"i_nd": v}, "feasible_fraction": v,
                        "feasible_fraction_bounds": [v, v + 0.05]} for v in (0.45, 0.55)]}
    assert plot_measure_line(line, tmp_path / "l.png").stat().st_size > 10_000
    rows = [{"table": "table1", "depth": d, "feasible_area": 0.05 - 0.01 / d,
             "upper": 0.05 + 0.02 / d, "true_area": 0.051} for d in (5, 6, 7)]
    assert plot_bracket_by_depth(rows, tmp_path / "b.png").stat().st_size > 10_000
