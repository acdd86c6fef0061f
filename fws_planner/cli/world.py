"""The world of a command: ``--obstacles FILE.yaml`` and the contacts no obstacle may cover.

Obstacles are read in the walls' frame (x from the left wall, y up, m; the heights of
``--holds``). ``fws map`` and ``fws plan`` have one stance with its left contact at y = 0,
so there the walls' frame is the stance frame and the parameters take the obstacles as
they are; gaits move them into each stance's frame themselves
(:meth:`fws_planner.planning.stance.Stance.params_for`).

A contact (a foot on a wall) inside an obstacle, or closer to it than the link radius, can
never be stood on: :func:`check_contacts` refuses it before any work, with one
:class:`~fws_planner.exceptions.ParameterError` naming the obstacle and the contact.

Example
-------
>>> from fws_planner.core.obstacles import Obstacle
>>> from fws_planner.core.params import ClimberParams
>>> p = ClimberParams.from_name("table2")
>>> ob = Obstacle("boulder", ((0.9, 0.1), (1.0, 0.1), (1.0, 0.3), (0.9, 0.3)))
>>> check_contacts(replace(p, obstacles=(ob,)), stance_contacts(p))
Traceback (most recent call last):
...
fws_planner.exceptions.ParameterError: parameter obstacles.boulder=(1.0, 0.2) refused: \
the obstacle covers the right contact at (1, 0.2) m; no foot can stand there
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Sequence
from dataclasses import replace
from pathlib import Path

from fws_planner.core.obstacles import covered_place, load_obstacles
from fws_planner.core.params import ClimberParams
from fws_planner.exceptions import ParameterError

#: The help of ``--obstacles`` (every command that builds a FW).
OBSTACLES_HELP = (
    "obstacles the links may not touch: YAML 'obstacles:', a list of {name: STR, points: "
    "[[x, y], ...]} (simple polygons, m) in the walls' frame: x from the left wall, y up, "
    "the heights of --holds (for one stance the left contact is at y = 0); replaces any "
    "obstacles of --params. No obstacle may cover a contact or hold (within link_radius)")

#: A contact: what it is called in a refusal, and where it is (walls' frame, m).
Contact = tuple[str, tuple[float, float]]


def add_obstacles_arg(p: argparse.ArgumentParser) -> None:
    """Register ``--obstacles FILE.yaml`` on the parser ``p``."""
    p.add_argument("--obstacles", type=Path, metavar="FILE.yaml", help=OBSTACLES_HELP)


def with_obstacles(params: ClimberParams, path: Path | None) -> ClimberParams:
    """``params`` with the obstacles of the file ``path`` (walls' frame), or unchanged if
    ``path`` is None.

    Raises
    ------
    ParameterError
        If the file is missing, too large, not YAML, or an obstacle is refused
        (:func:`fws_planner.core.obstacles.load_obstacles`).
    """
    if path is None:
        return params
    return replace(params, obstacles=load_obstacles(path))


def stance_contacts(params: ClimberParams, y_left: float = 0.0) -> list[Contact]:
    """The two contacts of the stance of ``params`` with its left contact at height
    ``y_left`` (m): (0, y_left) and (L, y_left + h)."""
    return [("the left contact", (0.0, float(y_left))),
            ("the right contact", (params.L, float(y_left) + params.h))]


def hold_contacts(params: ClimberParams, holds: Iterable) -> list[Contact]:
    """Every hold of ``holds`` as a contact: (0, y) on the left wall, (L, y) on the right."""
    return [(f"hold {i} on the {h.wall} wall",
             (0.0 if h.wall == "left" else params.L, float(h.y)))
            for i, h in enumerate(holds)]


def check_contacts(params: ClimberParams, contacts: Sequence[Contact]) -> None:
    """Refuse an obstacle of ``params`` that covers one of ``contacts`` (walls' frame, m):
    the contact lies inside it or within ``params.link_radius`` of it.

    Raises
    ------
    ParameterError
        Naming the first obstacle and the contact it covers.
    """
    r = params.link_radius
    got = covered_place(params.obstacles, contacts, r)
    if got is None:
        return
    ob, what, (x, y), d = got
    where = (f"covers {what} at ({x:g}, {y:g}) m" if d == 0.0 else
             f"comes within {d:.3g} m of {what} at ({x:g}, {y:g}) m, closer than the "
             f"link radius {r:g} m")
    raise ParameterError(f"obstacles.{ob.name}", (x, y),
                         f"the obstacle {where}; no foot can stand there")
