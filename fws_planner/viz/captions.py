"""Words for figures and summaries: which world a map or plan was made in (no matplotlib).

The figures' titles and the ``fws`` summary lines name the world with :func:`world_caption`,
so that a map of the source paper's world (walls that links may pass through, no
obstacles) is never mistaken for one with solid walls.

Examples
--------
>>> from fws_planner.core.params import ClimberParams
>>> p = ClimberParams.from_name("table1")
>>> world_caption(p)
'solid walls'
>>> world_caption(p.paper_world())
"paper's world: walls not solid"
>>> world_caption(p.with_overrides({"link_radius": "0.01", "limbs_share_plane": "true"}))
'solid walls, links of radius 0.01 m, limbs in one plane'
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fws_planner.core.params import ClimberParams

#: Most obstacle names written out in a caption (more: their number).
MAX_NAMED_OBSTACLES = 3


def world_caption(params: ClimberParams) -> str:
    """The world of ``params`` in a few words.

    Parameters
    ----------
    params : ClimberParams
        The robot and its world (walls, link radius in m, obstacles, limbs in one plane).

    Returns
    -------
    str
        ``"paper's world: walls not solid"`` for the source paper's world; otherwise
        ``"solid walls"`` or ``"walls not solid"`` followed by the link radius, the
        obstacles and ``limbs in one plane`` where they apply.
    """
    plain = (params.link_radius == 0.0 and not params.obstacles
             and not params.limbs_share_plane)
    if not params.solid_walls and plain:
        return "paper's world: walls not solid"
    parts = ["solid walls" if params.solid_walls else "walls not solid"]
    if params.link_radius > 0.0:
        parts.append(f"links of radius {params.link_radius:g} m")
    names = [o.name for o in params.obstacles]
    if len(names) > MAX_NAMED_OBSTACLES:
        parts.append(f"{len(names)} obstacles")
    elif names:
        parts.append(f"obstacle{'s' if len(names) > 1 else ''} {', '.join(names)}")
    if params.limbs_share_plane:
        parts.append("limbs in one plane")
    return ", ".join(parts)
