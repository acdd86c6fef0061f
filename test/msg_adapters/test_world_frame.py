"""The REP-103 world of the adapters (issue 11, item 2; no DDS: messages only).

``world`` is z up and the climber lives in its x-z plane: the library's planar (x, y) is
world (x, z), a planar moment (counter-clockwise, x towards y) is a world moment about -y.
Messages off the plane are refused with one line naming the value and the tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Vector3
from nav_msgs.msg import Path
from sensor_msgs.msg import MultiDOFJointState
from visualization_msgs.msg import Marker

from fws_planner.core.bodyspace import FREE, OBSTACLE
from fws_planner.exceptions import InputError
from fws_planner.planning.chart_path import ChartPath
from fws_planner.planning.holds import Hold, HoldSet
from fws_planner.planning.stance import Contact, derive_stance
from fws_planner.planning.waypoint import Waypoint
from fws_planner.viz import palette
from msg_adapters.contacts import contacts_from_msg, contacts_to_msg
from msg_adapters.grid import UPRIGHT, OccupancyData, occupancy_from_msg, occupancy_to_msg
from msg_adapters.load import load_from_msg, load_to_msg
from msg_adapters.markers import (
    SHEET_COLOURS,
    MarkerScene,
    hold_colour,
    hold_positions,
    markers_from_msg,
    markers_to_msg,
)
from msg_adapters.paths import (
    Endpoint,
    PlanRequest,
    body_path_from_msg,
    body_path_to_msg,
    plan_request_from_msg,
    plan_request_to_msg,
)

L = 0.304


def rotate(quat: tuple[float, float, float, float], v: np.ndarray) -> np.ndarray:
    """Vectors v (..., 3) turned by the unit quaternion (x, y, z, w)."""
    x, y, z, w = quat
    u = np.array([x, y, z])
    v = np.asarray(v, dtype=float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def stance_message(points: list[tuple[str, tuple[float, float, float]]]) -> MultiDOFJointState:
    """A stance message of world points (x, y, z), written field by field."""
    msg = MultiDOFJointState()
    msg.header.frame_id = "world"
    msg.joint_names = [n for n, _ in points]
    for _, (x, y, z) in points:
        msg.transforms.append(Transform(translation=Vector3(x=x, y=y, z=z)))
    return msg


# ----------------------------------------------------------------- stance
def test_contacts_are_points_of_worlds_x_z_plane():
    msg = stance_message([("limb1", (0.0, 0.0, 0.40)), ("limb2", (L, 0.001, 0.52))])
    contacts = contacts_from_msg(msg)
    assert [c.point for c in contacts] == [(0.0, 0.40, 0.0), (L, 0.52, 0.0)]
    stance = derive_stance(contacts, ("limb1", "limb2"), L)
    assert (stance.y_left, stance.y_right, stance.h) == pytest.approx((0.40, 0.52, 0.12))
    back = contacts_to_msg(contacts)
    t = back.transforms[1].translation
    assert (t.x, t.y, t.z) == (L, 0.0, 0.52)


def test_contact_forces_follow_the_same_axes():
    c = [Contact("limb1", (0.0, 0.1, 0.0), (12.0, 20.0, -1.0)),
         Contact("limb2", (L, 0.1, 0.0), (-12.0, 17.8, 0.5))]
    msg = contacts_to_msg(c)
    f = msg.wrench[0].force
    assert (f.x, f.y, f.z) == (12.0, -1.0, 20.0)  # planar y (up) is world z
    assert contacts_from_msg(msg) == c


@pytest.mark.parametrize("y, tolerance", [(0.12, 0.005), (-0.006, 0.005), (0.011, 0.01)])
def test_a_contact_off_the_plane_is_refused_with_one_line(y, tolerance):
    msg = stance_message([("limb1", (0.0, y, 0.0)), ("limb2", (L, 0.0, 0.0))])
    with pytest.raises(InputError) as exc:
        contacts_from_msg(msg, plane_tolerance=tolerance)
    text = str(exc.value)
    assert "\n" not in text and text.startswith(f"contact of limb1 at y={y:.4g} m is off")
    assert "x-z plane" in text and f"plane_tolerance {tolerance:g} m" in text


def test_a_contact_within_the_plane_tolerance_is_put_on_the_plane():
    msg = stance_message([("limb1", (0.0, 0.004, 0.0)), ("limb2", (L, -0.009, 0.1))])
    with pytest.raises(InputError, match="limb2"):
        contacts_from_msg(msg)
    got = contacts_from_msg(msg, plane_tolerance=0.01)
    assert [c.point for c in got] == [(0.0, 0.0, 0.0), (L, 0.1, 0.0)]


def test_a_non_finite_contact_is_left_for_derive_stance_to_refuse():
    msg = stance_message([("limb1", (0.0, math.nan, 0.0)), ("limb2", (L, 0.0, 0.0))])
    contacts = contacts_from_msg(msg)
    with pytest.raises(InputError, match="contact of limb1 has a non-finite number"):
        derive_stance(contacts, ("limb1", "limb2"), L)


def test_an_old_convention_stance_is_refused():
    """Heights in world y (the convention before REP-103) are off the plane."""
    msg = stance_message([("limb1", (0.0, 0.3, 0.0)), ("limb2", (L, 0.3, 0.0))])
    with pytest.raises(InputError, match=r"at y=0\.3 m is off the climbing plane"):
        contacts_from_msg(msg)


# ----------------------------------------------------------------- load
def test_the_weight_is_along_minus_z_and_the_planar_moment_about_minus_y():
    msg = load_to_msg((0.0, -37.81, 0.0))
    f = msg.wrench.force
    assert (f.x, f.y, f.z) == (0.0, 0.0, -37.81)
    # a planar force F at planar r from the body: Mz = r x F; in world r_w x F_w
    r, F = np.array([0.03, -0.02]), np.array([4.0, -30.0])
    mz = float(np.cross(r, F))
    torque = np.cross([r[0], 0.0, r[1]], [F[0], 0.0, F[1]])
    msg.wrench.force = Vector3(x=F[0], y=0.0, z=F[1])
    msg.wrench.torque = Vector3(x=torque[0], y=torque[1], z=torque[2])
    assert load_from_msg(msg) == pytest.approx((F[0], F[1], mz), abs=1e-12)
    t = load_to_msg((F[0], F[1], mz)).wrench.torque
    assert (t.x, t.y, t.z) == pytest.approx(tuple(torque), abs=1e-12)


@pytest.mark.parametrize("force, torque, match", [
    ((0.0, -37.81, 0.0), (0.0, 0.0, 0.0), r"load force y = -37.81 N is off the climbing plane"),
    ((0.0, 0.6, -37.81), (0.0, 0.0, 0.0), r"force y = 0.6 N .*force_tolerance 0.5 N"),
    ((0.0, 0.0, -37.81), (0.0, 0.0, 1.0), r"torque about x, z \(0, 1\) N m .* acts 0.0264 m off"),
    ((10.0, 0.0, 0.0), (0.5, 0.0, 0.0), r"torque about x, z \(0.5, 0\) N m is off"),
    ((0.0, 0.0, 0.0), (0.1, 0.0, 0.0), r"a couple out of the plane"),
])
def test_a_load_off_the_plane_is_refused_with_one_line(force, torque, match):
    msg = load_to_msg((0.0, 0.0, 0.0))
    msg.wrench.force = Vector3(x=force[0], y=force[1], z=force[2])
    msg.wrench.torque = Vector3(x=torque[0], y=torque[1], z=torque[2])
    with pytest.raises(InputError, match=match) as exc:
        load_from_msg(msg)
    assert "\n" not in str(exc.value)


def test_the_load_tolerances_are_the_keywords():
    msg = load_to_msg((0.0, -37.81, 0.0))
    msg.wrench.force.y = 2.0
    with pytest.raises(InputError):
        load_from_msg(msg)
    assert load_from_msg(msg, force_tolerance=2.5) == (0.0, -37.81, 0.0)
    msg.wrench.force.y = 0.0
    msg.wrench.torque.x = 37.81 * 0.009  # its force acting 9 mm off the plane
    with pytest.raises(InputError, match=r"plane_tolerance 0\.005 m"):
        load_from_msg(msg)
    assert load_from_msg(msg, plane_tolerance=0.01) == (0.0, -37.81, 0.0)
    with pytest.raises(InputError):
        load_from_msg(msg, plane_tolerance=0.0, moment_tolerance=0.3)
    assert load_from_msg(msg, plane_tolerance=0.0, moment_tolerance=0.35)[1] == -37.81


# ----------------------------------------------------------------- plans and body paths
def test_world_goals_and_starts_are_x_and_z():
    req = plan_request_to_msg(PlanRequest(Endpoint("world", 0.2, 0.15),
                                          Endpoint("world", 0.12, 0.31), 0.01))
    for ps, (x, z) in ((req.start, (0.2, 0.15)), (req.goal, (0.12, 0.31))):
        p = ps.pose.position
        assert (p.x, p.y, p.z) == (x, 0.0, z)
    req.goal.pose.position.y = 0.004  # within plane_tolerance
    back = plan_request_from_msg(req)
    assert back.goal == Endpoint("world", 0.12, 0.31)
    assert back.start == Endpoint("world", 0.2, 0.15)


def test_chart_endpoints_keep_q1_q2_in_x_y():
    req = plan_request_to_msg(PlanRequest(None, Endpoint("stance/limb1-limb2", 0.3, 1.9)))
    p = req.goal.pose.position
    assert (p.x, p.y, p.z) == (0.3, 1.9, 0.0)
    p.z = 7.0  # not used
    assert plan_request_from_msg(req).goal == Endpoint("stance/limb1-limb2", 0.3, 1.9)


@pytest.mark.parametrize("what", ["goal", "start"])
def test_an_endpoint_off_the_plane_is_refused_with_one_line(what):
    req = plan_request_to_msg(PlanRequest(Endpoint("world", 0.2, 0.15),
                                          Endpoint("world", 0.15, 0.2)))
    getattr(req, what).pose.position.y = 0.2  # the old convention: height in y
    with pytest.raises(InputError) as exc:
        plan_request_from_msg(req)
    assert str(exc.value).startswith(f"{what} at y=0.2 m is off the climbing plane, world's "
                                     "x-z plane (plane_tolerance 0.005 m)")
    assert plan_request_from_msg(req, plane_tolerance=0.25).goal.is_world


def test_body_paths_are_in_the_x_z_plane():
    p = ChartPath((Waypoint((0.1, 1.2), (0.15, 0.1), chart="stance/limb1-limb2", t=0.0),
                   Waypoint((0.2, 1.1), (0.16, 0.12), chart="stance/limb1-limb2", t=0.5)))
    msg = body_path_to_msg(p)
    assert [(ps.pose.position.x, ps.pose.position.y, ps.pose.position.z)
            for ps in msg.poses] == [(0.15, 0.0, 0.1), (0.16, 0.0, 0.12)]
    xy, _t = body_path_from_msg(msg)
    assert xy.tolist() == [[0.15, 0.1], [0.16, 0.12]]
    msg.poses[1].pose.position.y = 0.03
    with pytest.raises(InputError, match=r"body path pose 1 at y=0\.03 m is off"):
        body_path_from_msg(msg)
    assert isinstance(msg, Path)


# ----------------------------------------------------------------- occupancy grids
def test_a_grid_stands_upright_in_the_x_z_plane():
    data = np.array([[0, 100, -1], [100, 0, 0]], dtype=np.int8)
    g = OccupancyData(0.01, (-0.25, 0.4), data)
    msg = occupancy_to_msg(g)
    o, r = msg.info.origin.position, msg.info.origin.orientation
    assert (o.x, o.y, o.z) == (-0.25, 0.0, 0.4)
    quat = (r.x, r.y, r.z, r.w)
    assert quat == pytest.approx(UPRIGHT) and np.linalg.norm(quat) == pytest.approx(1.0)
    # cell (i, j) centre in the grid's own frame, turned and moved into world
    i, j = np.nonzero(np.ones_like(data))
    local = np.stack([(j + 0.5) * 0.01, (i + 0.5) * 0.01, 0 * j], axis=-1)
    world = rotate(quat, local) + [o.x, o.y, o.z]
    assert world[:, 1] == pytest.approx(0.0, abs=1e-15)  # in the plane y = 0
    assert world[:, 0] == pytest.approx(-0.25 + (j + 0.5) * 0.01)  # x along x
    assert world[:, 2] == pytest.approx(0.4 + (i + 0.5) * 0.01)  # rows go up z
    assert rotate(quat, [0.0, 0.0, 1.0]) == pytest.approx([0.0, -1.0, 0.0])  # normal: -y
    for (wx, _, wz), v in zip(world, data[i, j]):
        assert g.value_at(wx, wz) == v
    back = occupancy_from_msg(msg)
    assert back.origin == pytest.approx(g.origin) and np.array_equal(back.data, data)


def test_grids_not_upright_or_off_the_plane_are_refused():
    msg = occupancy_to_msg(OccupancyData(0.01, (0.0, 0.0), np.zeros((2, 2), dtype=np.int8)))
    msg.info.origin.orientation.x, msg.info.origin.orientation.w = 0.0, 1.0
    with pytest.raises(InputError, match="does not stand it upright"):
        occupancy_from_msg(msg)
    msg = occupancy_to_msg(OccupancyData(0.01, (0.0, 0.0), np.zeros((2, 2), dtype=np.int8)))
    msg.info.origin.position.y = 0.02
    with pytest.raises(InputError, match=r"origin at y=0\.02 m is off the climbing plane"):
        occupancy_from_msg(msg)
    msg.header.frame_id = "map"
    with pytest.raises(InputError, match="frame 'map'"):
        occupancy_from_msg(msg)


def test_an_empty_grid_reads_as_an_empty_raster():
    from nav_msgs.msg import OccupancyGrid

    assert occupancy_from_msg(OccupancyGrid()).data.size == 0  # the failure answer


# ----------------------------------------------------------------- markers
def test_markers_are_drawn_in_the_x_z_plane():
    scene = MarkerScene(cells={FREE: np.array([[0.1, 0.2]]), OBSTACLE: np.array([[0.0, 0.3]])},
                        cell_size=0.01, path=np.array([[0.1, 0.2], [0.12, 0.25]]),
                        transfers=np.array([[0.12, 0.25]]),
                        robot=np.array([[0, 0.1], [0.1, 0.2], [0.15, 0.25], [0.2, 0.2],
                                        [L, 0.1]]))
    msg = markers_to_msg(scene)
    pts = [(p.x, p.y, p.z) for m in msg.markers for p in m.points]
    assert pts and all(y == 0.0 for _, y, _ in pts)
    path = next(m for m in msg.markers if m.ns == "path")
    assert [(p.x, p.z) for p in path.points] == [(0.1, 0.2), (0.12, 0.25)]
    tile = next(m for m in msg.markers if m.ns == "cells")
    assert tile.scale.x == tile.scale.z == 0.01 and tile.scale.y < 0.01  # flat in x-z
    back = markers_from_msg(msg)
    assert back.robot.tolist() == scene.robot.tolist() and back.path_sheets == ()


def test_path_stretches_are_coloured_by_sheet():
    path = np.array([[0.1, 0.2], [0.12, 0.25], [0.14, 0.27], [0.15, 0.3]])
    sheets = ("elbow_down", "elbow_down", "elbow_up", "elbow_up")
    msg = markers_to_msg(MarkerScene(path=path).with_path_sheets(sheets), clear=False)
    (m,) = msg.markers
    assert m.ns == "path" and m.type == Marker.LINE_STRIP and len(m.colors) == 4
    colours = [(c.r, c.g, c.b) for c in m.colors]
    down, up = (palette.rgba(SHEET_COLOURS[s])[:3] for s in ("elbow_down", "elbow_up"))
    assert colours == [down, down, up, up] and down != up
    assert markers_from_msg(msg).path_sheets == sheets
    with pytest.raises(ValueError, match="3 sheets for a path of 4 points"):
        MarkerScene(path=path).with_path_sheets(sheets[:3])
    with pytest.raises(ValueError, match="unknown sheet 'down'"):
        MarkerScene(path=path).with_path_sheets(("down",) * 4)


def test_holds_are_coloured_by_their_coefficient_and_the_used_ones_marked():
    hs = HoldSet([Hold("left", 0.0, 0.2), Hold("right", 0.3, 1.0), Hold("left", 0.6, 0.6)])
    xy = hold_positions(hs, L)
    assert xy.tolist() == [[0.0, 0.0], [L, 0.3], [0.0, 0.6]]
    scene = MarkerScene(holds=xy, hold_mu=hs.mu, holds_used=xy[[0, 1]])
    msg = markers_to_msg(scene)
    holds = next(m for m in msg.markers if m.ns == "holds")
    used = next(m for m in msg.markers if m.ns == "holds_used")
    assert holds.type == used.type == Marker.SPHERE_LIST and used.scale.x > holds.scale.x
    assert [(p.x, p.y, p.z) for p in holds.points] == [(0.0, 0.0, 0.0), (L, 0.0, 0.3),
                                                      (0.0, 0.0, 0.6)]
    got = [(c.r, c.g, c.b, c.a) for c in holds.colors]
    assert got == [hold_colour(mu) for mu in (0.2, 1.0, 0.6)]
    assert len(set(got)) == 3
    # slippery red to grippy green: red falls, green rises with the coefficient
    reds = [hold_colour(mu)[0] for mu in np.linspace(0.0, 1.2, 7)]
    greens = [hold_colour(mu)[1] for mu in np.linspace(0.0, 1.2, 7)]
    assert reds[0] > reds[-1] and greens[-1] > greens[0]
    back = markers_from_msg(msg)
    assert back.holds.tolist() == xy.tolist() and back.holds_used.tolist() == xy[:2].tolist()
    assert np.isnan(back.hold_mu).all() and len(back.hold_mu) == 3
    assert not [m for m in markers_to_msg(MarkerScene()).markers if m.ns.startswith("holds")]
