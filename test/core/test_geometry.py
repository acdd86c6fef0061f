"""Geometry as C-space obstacles (issue 18): solid walls, obstacles, limbs in one plane.

Every claim is checked against an independent route: shapely's distances between the links
(segments from the joints' positions) and the polygons, evaluated by shapely's vectorised
functions over many configurations, on robots and obstacle sets drawn at random.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
from fws_planner.core import chain_geometry, margin
from fws_planner.core.obstacles import Obstacle, covering, load_obstacles, obstacles_from_list
from fws_planner.core.robot import (
    BIND_NONE,
    BIND_OBSTACLE,
    BIND_WALL_LEFT,
    BIND_WALL_RIGHT,
    FEASIBLE,
    INFEASIBLE,
    MIXED,
)
from fws_planner.core.tree import binding_name, obstacle_name
from fws_planner.exceptions import ParameterError

SETTINGS = settings(max_examples=12, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------- the reference
def chain_points(model: PlanarClimber, q: np.ndarray) -> np.ndarray:
    """C_L, J1, X2, J3, C_R (N, 5, 2) (m); J1 and X2 straight from q, J3 from the model."""
    p = model.params
    q = np.asarray(q, dtype=float).reshape(-1, 2)
    J1 = p.a * np.stack([np.cos(q[:, 0]), np.sin(q[:, 0])], -1)
    X2 = J1 + p.b * np.stack([np.cos(q[:, 1]), np.sin(q[:, 1])], -1)
    J3 = np.stack(model.points(q)[2], -1)
    n = q.shape[0]
    return np.stack([np.zeros((n, 2)), J1, X2, J3, np.tile([p.L, p.h], (n, 1))], axis=1)


def reference_clear(model: PlanarClimber, q: np.ndarray) -> np.ndarray:
    """Whether each configuration is clear of the walls, obstacles and (if set) the other limb:
    shapely on the chain's links, vectorised (N,) bool."""
    p = model.params
    pts = chain_points(model, q)
    r = p.link_radius
    ok = np.ones(pts.shape[0], dtype=bool)
    if p.solid_walls:
        x = pts[:, 1:4, 0]
        ok &= (x >= r).all(axis=1) & (x <= p.L - r).all(axis=1)
    links = [shapely.linestrings(pts[:, k:k + 2]) for k in range(4)]
    for ob in p.obstacles:
        poly = shapely.Polygon(ob.points)
        for line in links:
            ok &= shapely.distance(line, poly) > r
    if p.limbs_share_plane:
        for i, j in ((0, 2), (0, 3), (1, 3)):
            ok &= shapely.distance(links[i], links[j]) > 2 * r
    return ok


# --------------------------------------------------------------------------- random worlds
@st.composite
def worlds(draw, obstacles: bool = True):
    """A climber (random lengths, gap, step, link radius) in a world of random obstacles
    (star-shaped simple polygons in the gap, clear of both contacts)."""
    a = draw(st.floats(0.3, 0.7))
    b = draw(st.floats(0.3, 0.7))
    L = draw(st.floats(0.5, 0.9)) * (a + b) * 1.6
    h = draw(st.floats(-0.3, 0.3))
    r = draw(st.sampled_from([0.0, 0.0, 0.01, 0.04]))
    share = draw(st.booleans())
    obs = []
    if obstacles:
        for k in range(draw(st.integers(1, 3))):
            cx = draw(st.floats(0.15, 0.85)) * L
            cy = draw(st.floats(-0.7, 0.7)) * (a + b)
            size = draw(st.floats(0.03, 0.2))
            n = draw(st.integers(3, 7))
            ang = np.sort(draw(st.lists(st.floats(0, 2 * np.pi), min_size=n, max_size=n,
                                        unique=True)))
            rad = draw(st.lists(st.floats(0.3, 1.0), min_size=n, max_size=n))
            pts = [(cx + size * rr * np.cos(t), cy + size * rr * np.sin(t))
                   for t, rr in zip(ang, rad)]
            try:
                ob = Obstacle(f"ob{k}", tuple(pts))
            except ParameterError:
                continue
            if covering((ob,), (0.0, 0.0), r) or covering((ob,), (L, h), r):
                continue
            obs.append(ob)
    p = ClimberParams(W=100.0, a=a, b=b, L=L, h=h, tau_max=(1e4,) * 3, tau_min=(-1e4,) * 3,
                      link_radius=r, limbs_share_plane=share, obstacles=tuple(obs))
    return PlanarClimber(p, pose=draw(st.sampled_from([1, 2])))


def _sample_boxes(rng, n, width):
    lo = rng.uniform(-np.pi, np.pi, (n, 2))
    return lo, lo + width


# --------------------------------------------------------------------------- pointwise
@SETTINGS
@given(model=worlds(), seed=st.integers(0, 2**31))
def test_pointwise_codes_agree_with_shapely(model, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (4000, 2))
    q = q[model.reach(q) > 0]
    codes = model.geometry_binding(q)
    assert np.array_equal(codes == BIND_NONE, reference_clear(model, q))
    # and the one-at-a-time reference the node uses says the same, code for code
    pts = chain_points(model, q[:200])
    for k in range(pts.shape[0]):
        ref = chain_geometry.binding_reference(pts[k, 1], pts[k, 2], pts[k, 3], model.params)
        assert ref == codes[k]


def test_the_wall_codes_name_the_wall():
    p = ClimberParams.from_name("table2")
    m = PlanarClimber(p, pose=1)
    right = m.ik_body(np.array([0.75, -0.10]))    # the paper's B: knee 3 in the right wall
    left = m.ik_body(np.array([0.3, -0.3]), elbow="down")
    assert int(m.geometry_binding(right)) == BIND_WALL_RIGHT
    assert binding_name(m, BIND_WALL_RIGHT) == "wall_right"
    J1 = np.array([float(v) for v in m.points(left)[0]])
    assert J1[0] < 0 and int(m.geometry_binding(left)) == BIND_WALL_LEFT
    # the paper's world has no walls: the same configurations are clear
    free = PlanarClimber(p.paper_world(), pose=1)
    assert int(free.geometry_binding(right)) == BIND_NONE


def test_obstacle_codes_carry_the_obstacles_name():
    beam = Obstacle("beam", ((0.3, 0.55), (0.7, 0.55), (0.7, 0.6), (0.3, 0.6)))
    p = replace(ClimberParams.from_name("table2"), obstacles=(beam,))
    m = PlanarClimber(p, pose=1)
    q = m.ik_body(np.array([0.5, 0.57]))          # the body inside the beam
    code = int(m.geometry_binding(q))
    assert code == BIND_OBSTACLE and obstacle_name(m, code) == "beam"
    assert binding_name(m, code) == "obstacle"


# --------------------------------------------------------------------------- boxes
@SETTINGS
@given(model=worlds(), seed=st.integers(0, 2**31),
       width=st.sampled_from([0.4, 0.1, 0.03, 0.01]))
def test_box_labels_hold_at_every_sampled_configuration(model, seed, width):
    """FEASIBLE: every reachable sample clear; INFEASIBLE: none (a sign flipped in a wall
    bound, a hull axis or a crossing test fails this)."""
    rng = np.random.default_rng(seed)
    lo, hi = _sample_boxes(rng, 400, width)
    lab = model.geometry_box(lo, hi)
    t = rng.uniform(0, 1, (400, 64, 2))
    t[:, :4] = [[0, 0], [1, 0], [0, 1], [1, 1]]
    q = (lo[:, None] + t * (hi - lo)[:, None]).reshape(-1, 2)
    reach = (model.reach(q) > 0).reshape(400, 64)
    clear = reference_clear(model, q).reshape(400, 64)
    assert not ((lab == FEASIBLE)[:, None] & reach & ~clear).any()
    assert not ((lab == INFEASIBLE)[:, None] & reach & clear).any()


def test_box_labels_decide_most_small_boxes():
    """Tight as well as sound: at a depth-8 cell size most boxes get a label."""
    ob = Obstacle("ledge", ((0.3, 0.1), (0.5, 0.1), (0.5, 0.15), (0.3, 0.15)))
    p = replace(ClimberParams.from_name("table2"), obstacles=(ob,), link_radius=0.02,
                limbs_share_plane=True)
    m = PlanarClimber(p, pose=1)
    rng = np.random.default_rng(3)
    lo, hi = _sample_boxes(rng, 5000, 2 * np.pi / 256)
    q = 0.5 * (lo + hi)
    ok = m.reach(q) > 0
    lo, hi = lo[ok], hi[ok]
    lab = m.geometry_box(lo, hi)
    t = rng.uniform(0, 1, (lo.shape[0], 100, 2))
    t[:, :4] = [[0, 0], [1, 0], [0, 1], [1, 1]]
    clear = reference_clear(m, (lo[:, None] + t * (hi - lo)[:, None]).reshape(-1, 2))
    clear = clear.reshape(lo.shape[0], 100)
    one_sided = clear.all(axis=1) | ~clear.any(axis=1)     # no boundary seen inside
    assert ((lab == MIXED) & one_sided).mean() < 0.05       # measured: 0.032
    assert (lab == INFEASIBLE).any() and (lab == FEASIBLE).any()


def test_a_link_across_a_thin_beam_is_proven_to_collide():
    """The crossing proof: no joint lies in the beam, every link position crosses it."""
    free = PlanarClimber(ClimberParams.from_name("table2").paper_world(), pose=1)
    q = free.ik_body(np.array([0.5, 0.6]), elbow="down")
    J1, X2 = chain_points(free, q[None])[0, 1:3]
    y = 0.5 * (J1[1] + X2[1])      # a beam 1 cm thick across the middle of limb 1's link b
    x0, x1 = min(J1[0], X2[0]) - 0.1, max(J1[0], X2[0]) + 0.1
    beam = Obstacle("beam", ((x0, y), (x1, y), (x1, y + 0.01), (x0, y + 0.01)))
    m = PlanarClimber(replace(free.params, obstacles=(beam,)), pose=1)
    assert abs(J1[1] - y) > 0.05 and abs(X2[1] - y) > 0.05
    assert m.geometry_box(q[None] - 0.005, q[None] + 0.005)[0] == INFEASIBLE


# --------------------------------------------------------------------------- the tree
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(model=worlds(), seed=st.integers(0, 2**31))
def test_fw_labels_hold_against_a_dense_independent_check(model, seed):
    """0 colliding configurations in feasible leaves; 0 feasible ones in infeasible leaves
    (the whole model: reach, forces and the geometry by shapely)."""
    fw = build_force_workspace(model, depth=5)
    rng = np.random.default_rng(seed)
    leaves = np.repeat(np.arange(fw.n_leaves), 24)
    t = rng.uniform(0, 1, (leaves.size, 2))
    q = fw.lo[leaves] + t * (fw.hi - fw.lo)[leaves]
    lab = fw.label[leaves]
    clear = reference_clear(model, q)
    statics = margin.feasible(model, q, geometry=False)
    reach = model.reach(q) > 0
    assert not ((lab == FEASIBLE) & ~clear).any()
    assert not ((lab == FEASIBLE) & ~statics).any()
    assert not ((lab == INFEASIBLE) & reach & clear & statics).any()


def test_solid_walls_remove_the_paper_s_configurations_with_a_knee_in_a_wall():
    p = ClimberParams.from_name("table1")
    paper = build_force_workspace(PlanarClimber(p.paper_world()), depth=6)
    solid = build_force_workspace(PlanarClimber(p), depth=6)
    assert solid.area(FEASIBLE) < paper.area(FEASIBLE)
    q = solid.centres[solid.label == FEASIBLE]
    pts = chain_points(solid.model, q)
    assert (pts[:, 1:4, 0] >= 0).all() and (pts[:, 1:4, 0] <= p.L).all()
    # every feasible leaf of the solid world was feasible or mixed in the paper's world
    assert (paper.label_at(q) != INFEASIBLE).all()


# --------------------------------------------------------------------------- input
@pytest.mark.parametrize("points,why", [
    (((0, 0), (1, 1), (1, 0), (0, 1)), "crosses itself"),
    (((0, 0), (1, 1), (2, 2)), "one line"),
    (((0, 0), (1, 0)), "at least three"),
    (((0, 0), (float("nan"), 1), (1, 0)), "finite"),
    (((0, 0), (1e9, 1), (1, 0)), "finite"),
    (((0, 0), ("x", 1), (1, 0)), "not a number"),
    (((0, 0), (True, 1), (1, 0)), "boolean"),
])
def test_bad_polygons_are_refused_with_the_reason(points, why):
    with pytest.raises(ParameterError, match=why) as err:
        Obstacle("p", points)
    assert "obstacles.p" in str(err.value) and "\n" not in str(err.value)


def test_bad_obstacle_lists_are_refused(tmp_path):
    tri = [[0.2, 0.0], [0.3, 0.0], [0.25, 0.1]]
    with pytest.raises(ParameterError, match="twice"):
        obstacles_from_list([{"name": "a", "points": tri}, {"name": "a", "points": tri}])
    with pytest.raises(ParameterError, match="1000 vertices"):
        obstacles_from_list([{"name": f"o{k}", "points": tri} for k in range(334)])
    with pytest.raises(ParameterError, match="unknown keys"):
        obstacles_from_list([{"name": "a", "points": tri, "colour": "red"}])
    big = tmp_path / "big.yaml"
    big.write_text("obstacles: []\n" + "#" * (1 << 20))
    with pytest.raises(ParameterError, match="larger than the limit"):
        load_obstacles(big)
    with pytest.raises(ParameterError, match="radius cannot be negative"):
        replace(ClimberParams.from_name("table2"), link_radius=-0.01)


def test_an_obstacle_file_round_trips_through_the_params(tmp_path):
    f = tmp_path / "o.yaml"
    f.write_text("obstacles:\n  - {name: ledge, points: [[0.3, 0.1], [0.5, 0.1], [0.5, 0.15]]}\n")
    obs = load_obstacles(f)
    p = replace(ClimberParams.from_name("table2"), obstacles=obs)
    again = ClimberParams.from_mapping(p.to_dict())
    assert again == p and again.key() == p.key()
    assert p.world_dict() == {"solid_walls": True, "link_radius": 0.0,
                              "limbs_share_plane": False, "obstacles": ["ledge"]}
    assert p.paper_world().key() != p.key()
