"""The one colour palette of the package's figures and RViz markers (no matplotlib import).

Colours are hex strings (matplotlib takes them as they are); :func:`rgba` turns one into
the (r, g, b, a) floats in [0, 1] that a ``std_msgs/ColorRGBA`` carries, so the ROS layer
shows the same colours as the figures without loading matplotlib.

Examples
--------
>>> rgba(CATEGORY_COLOURS[2], alpha=0.6)
(0.6313725490196078, 0.8509803921568627, 0.6078431372549019, 0.6)
>>> rgba("#000")
(0.0, 0.0, 0.0, 1.0)
"""

from __future__ import annotations

#: Body-space categories, indexed like :data:`fws_planner.core.bodyspace.CATEGORY_NAMES`
#: (out of reach, force obstacle, free, unresolved, joint-range obstacle, geometric
#: obstacle).
CATEGORY_COLOURS = ("#4d4d4d", "#d62728", "#a1d99b", "#fdd49e", "#e08214", "#542788")
#: Walls and obstacle polygons drawn in the figures (solid walls: hatched in this colour).
SOLID = "#542788"
#: Paths by weight.
PATH_COLOURS = {"distance": "#0b3d91", "margin": "#c2185b", "bottleneck": "#00838f"}
#: The body path on RViz.
BODY_PATH = "#1f77b4"
#: Joint torques tau1..3 in the profile figures.
JOINT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c")
#: Left and right contact in the profile figures.
CONTACT_COLOURS = ("#9467bd", "#8c564b")
#: Stance transfer points.
TRANSFER = "#9467bd"
#: A transfer point in the gait figure.
TRANSFER_STAR = "#ffd700"
#: Footholds and walls.
FOOTHOLD = "#8c564b"
#: The robot's links.
ROBOT = "#000000"
#: Other paths drawn for comparison.
OTHER_PATH = "#444444"
#: Limits (torque limits, d* = 0, the reference design).
LIMIT = "#d62728"
REFERENCE = "#ff7f0e"
#: Holds by friction coefficient: a colour map from slippery (red) to grippy (green),
#: evenly spaced stops over HOLD_FRICTION_RANGE (-).
HOLD_FRICTION = ("#d73027", "#fc8d59", "#fee08b", "#d9ef8b", "#91cf60", "#1a9850")
HOLD_FRICTION_RANGE = (0.0, 1.2)


def rgba(colour: str, alpha: float = 1.0) -> tuple[float, float, float, float]:
    """A hex colour (``#rgb`` or ``#rrggbb``) as (r, g, b, alpha) floats in [0, 1].

    Parameters
    ----------
    colour : str
        Hex colour, for example ``"#d62728"``.
    alpha : float
        Opacity in [0, 1].

    Returns
    -------
    tuple of float
        (r, g, b, a).

    Raises
    ------
    ValueError
        If ``colour`` is not a hex colour.
    """
    h = colour.lstrip("#")
    if len(h) == 3:
        h = "".join(c * 2 for c in h)
    if len(h) != 6 or not colour.startswith("#"):
        raise ValueError(f"colour {colour!r} is not a hex colour like '#d62728'")
    r, g, b = (int(h[i:i + 2], 16) / 255.0 for i in (0, 2, 4))
    return (r, g, b, float(alpha))
