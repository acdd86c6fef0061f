"""The robot's world in the planner node: solid walls, link radius and the obstacles of
``~/obstacles``.

:class:`World` is a mixin of :class:`fws_planner.ros.node.PlannerNode`. The walls'
parameters (``robot.solid_walls``, ``robot.link_radius``, ``robot.limbs_share_plane``) are
robot parameters like the others; the obstacles come from the latched ``~/obstacles``
(visualization_msgs/MarkerArray, :mod:`msg_adapters.obstacles`) and are held beside the
parameters: :meth:`World.world_settings` puts them into the settings' robot, so every FW
built (and its cache key) is of the world as it is. Obstacles are in ``world``'s x-z
plane, planar (x, y) = world (x, z): the walls' frame of
:class:`~fws_planner.core.params.ClimberParams`, which each stance moves into its own frame
(:meth:`~fws_planner.planning.stance.Stance.params_for`).

An obstacle set that covers a contact of the held stance or a hold of ``~/holds`` (within
``robot.link_radius``) is refused with one line and the obstacles held stay; a change
cancels the trajectory segments not sent yet (they were planned in the old world) and
builds the FW again. The obstacles held are kept across cleanup (the latched message is
not delivered again to the node's subscription, which lives as long as the node).

Examples
--------
>>> from fws_planner.core.obstacles import Obstacle
>>> ob = Obstacle("ledge", ((0.1, -0.07), (0.2, -0.07), (0.2, -0.01), (0.1, -0.01)))
>>> covered_place((ob,), [("the contact of limb1", (0.0, 0.0))], 0.0) is None
True
>>> covered_place((ob,), [("hold 3 on the left wall", (0.15, -0.05))], 0.0)
"obstacle 'ledge' covers hold 3 on the left wall at (x, z) = (0.15, -0.05) m"
>>> obstacle_text(())
'none'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from visualization_msgs.msg import MarkerArray

from fws_planner.core.obstacles import Obstacle
from fws_planner.core.obstacles import covered_place as first_covered
from fws_planner.core.params import ClimberParams
from fws_planner.exceptions import InputError, ParameterError
from fws_planner.planning.holds import HoldSet
from fws_planner.planning.stance import Stance
from fws_planner.ros.runtime import guarded
from fws_planner.ros.settings import Settings, settings_from
from msg_adapters.markers import wall_segments
from msg_adapters.obstacles import obstacles_from_msg

Place = tuple[str, tuple[float, float]]


def covered_place(obstacles: Sequence[Obstacle], places: Sequence[Place],
                  radius: float) -> str | None:
    """Which of ``places`` an obstacle covers (:func:`fws_planner.core.obstacles.covered_place`:
    inside it or within ``radius`` m of it), as a phrase; None if none is.

    Parameters
    ----------
    obstacles : sequence of Obstacle
        Polygons in world's x-z plane, planar (x, y) = world (x, z) (m).
    places : sequence of (str, (float, float))
        What each place is (``"the contact of limb1"``) and where, planar (m).
    radius : float
        ``robot.link_radius`` (m).
    """
    got = first_covered(obstacles, places, radius)
    if got is None:
        return None
    ob, what, xy, _d = got
    within = f" (within link_radius {radius:g} m)" if radius > 0 else ""
    return (f"obstacle {ob.name!r} covers {what} at (x, z) = ({xy[0]:.4g}, "
            f"{xy[1]:.4g}) m{within}")


def stance_places(stance: Stance | None, L: float) -> list[Place]:
    """The contacts of ``stance`` in world's x-z plane (planar, m), named by their limbs."""
    if stance is None:
        return []
    return [(f"the contact of {stance.left}", (0.0, stance.y_left)),
            (f"the contact of {stance.right}", (float(L), stance.y_right))]


def hold_places(holds: HoldSet | None, L: float) -> list[Place]:
    """The holds in world's x-z plane (planar, m), named by their index and wall."""
    if not holds:
        return []
    return [(f"hold {k} on the {h.wall} wall", (0.0 if h.wall == "left" else float(L), h.y))
            for k, h in enumerate(holds)]


def obstacle_text(obstacles: Sequence[Obstacle]) -> str:
    """The obstacles' names for a status line (``none`` for none).

    >>> from fws_planner.core.obstacles import Obstacle
    >>> obstacle_text([Obstacle("a", ((0, 0), (1, 0), (0, 1)))])
    "1 ('a')"
    """
    if not obstacles:
        return "none"
    names = ", ".join(repr(o.name) for o in obstacles[:5])
    more = f", ... ({len(obstacles) - 5} more)" if len(obstacles) > 5 else ""
    return f"{len(obstacles)} ({names}{more})"


def same_obstacles(a: Sequence[Obstacle], b: Sequence[Obstacle]) -> bool:
    """Whether two obstacle sets are the same names and vertices, in the same order."""
    return [o.to_dict() for o in a] == [o.to_dict() for o in b]


def world_parts(robot: ClimberParams, stance: Stance, holds: HoldSet | None
                ) -> tuple[np.ndarray, tuple[tuple[str, np.ndarray], ...]]:
    """What ``~/markers`` draws of the world (planar (x, y) = world (x, z), m): the solid
    walls (segment end points, empty when the walls are not solid) over the heights the
    stance's limbs reach, the holds and the obstacles span; and each obstacle's name and
    vertices."""
    obstacles = tuple((o.name, np.asarray(o.points, dtype=float)) for o in robot.obstacles)
    if not robot.solid_walls:
        return np.zeros((0, 2)), obstacles
    reach = robot.a + robot.b
    ys = [stance.y_left - reach, stance.y_left + reach, stance.y_right - reach,
          stance.y_right + reach]
    ys += [h.y for h in holds or ()]
    ys += [v for o in robot.obstacles for v in (o.bounds[1], o.bounds[3])]
    return wall_segments(robot.L, min(ys), max(ys)), obstacles


class World:
    """The world's part of the planner node (a mixin; see the module)."""

    _obstacles: tuple[Obstacle, ...] = ()

    def world_settings(self, values: Mapping[str, Any], check: bool = True) -> Settings:
        """The settings of the parameter ``values`` (:func:`settings_from`) with the
        obstacles held in their robot; with ``check``, ParameterError for a
        ``robot.link_radius`` that would make an obstacle held cover a contact or a hold.
        """
        s = settings_from(values)
        with self._cv:
            obstacles, stance, holds = self._obstacles, self._stance, self._holds
            old = self.settings.robot.link_radius
        robot = replace(s.robot, obstacles=obstacles)
        if check and robot.link_radius != old:
            why = covered_place(obstacles, stance_places(stance, robot.L)
                                + hold_places(holds, robot.L), robot.link_radius)
            if why:
                raise ParameterError("robot.link_radius", robot.link_radius, why)
        return replace(s, robot=robot)

    def check_holds_clear(self, holds: HoldSet) -> None:
        """InputError if an obstacle held covers one of ``holds``."""
        with self._cv:
            obstacles = self._obstacles
        robot = self.settings.robot
        why = covered_place(obstacles, hold_places(holds, robot.L), robot.link_radius)
        if why:
            raise InputError(f"{why}; keeping the holds held")

    @guarded("obstacles")
    def on_obstacles(self, msg: MarkerArray) -> None:
        """``~/obstacles``: the obstacles of the world (an empty set: none). A new set
        builds the FW again and cancels the trajectory segments not sent yet."""
        if not self.configured:
            return
        obstacles = obstacles_from_msg(msg, plane_tolerance=self.settings.plane_tolerance)
        with self._cv:
            held, stance, holds = self._obstacles, self._stance, self._holds
            s = self.settings
        keep = f"keeping the obstacles held: {obstacle_text(held)}"
        why = covered_place(obstacles, stance_places(stance, s.robot.L)
                            + hold_places(holds, s.robot.L), s.robot.link_radius)
        if why:
            raise InputError(f"{why}; {keep}")
        try:
            replace(s.robot, obstacles=obstacles)
        except ParameterError as exc:  # the robot refuses them: the same line
            raise InputError(f"obstacles refused by the robot model: {exc.reason}; "
                             f"{keep}") from None
        text = f"obstacles: {obstacle_text(obstacles)}, " \
               f"{sum(len(o.points) for o in obstacles)} vertices in {'world'!r}"
        if same_obstacles(obstacles, held):
            self.say("info", f"{text}: unchanged")
            return
        with self._cv:
            pending = len(self._segment_timers)
        self.cancel_segments()  # planned in the old world: not sent
        with self._cv:
            self._obstacles = obstacles
            self.settings = replace(self.settings,
                                    robot=replace(self.settings.robot, obstacles=obstacles))
            self._request_build_locked("obstacles changed")
        cancelled = (f"; {pending} trajectory segment(s) not sent yet cancelled"
                     if pending else "")
        self.say("info", f"{text}: in force, FWs are built with them{cancelled}")
