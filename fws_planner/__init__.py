"""Force-Workspace (FW) planning for multi-limb robots that push on their surroundings.

The public namespace: everything a notebook needs, none of rclpy, matplotlib, clarabel,
dask or ompl (figures live in :mod:`fws_planner.viz`, the ROS 2 node in
:mod:`fws_planner.ros`, the message conversions in the top-level ``msg_adapters``).

Build, locate, plan, verify:

- :func:`build_force_workspace`, :func:`locate`, :class:`ForceWorkspace`, :class:`Label`
- :func:`resolve_body`, :func:`plan`, :class:`PlannedPath`, :class:`Waypoint`,
  :func:`verify_path`
- :func:`plan_climb`, :class:`GaitPlan`, :class:`Stance`
- :func:`body_map`, :class:`BodyMap`, :class:`FwCache`

Robots: :class:`RobotModel` (the interface), :class:`PlanarClimber` and its
:class:`ClimberParams`, :class:`BallModel` (an n-dimensional test model). Errors:
:class:`FwsError` and its subclasses.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace, plan
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=6)
>>> path = plan(fw, resolve_body(fw, (0.8, 0.55)), resolve_body(fw, (0.7, 0.25)),
...             weight="margin")
>>> path.min_d_star > 0 and verify_path(fw.model, path.qs) > 0
True
"""

from importlib.metadata import PackageNotFoundError, version

from fws_planner.core.analytic import BallModel
from fws_planner.core.bodyspace import BodyMap, body_map
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import Label, RobotModel
from fws_planner.core.tree import ForceWorkspace, build_force_workspace, locate
from fws_planner.exceptions import FwsError, InputError, ParameterError, PlanningError
from fws_planner.planning.cache import FwCache
from fws_planner.planning.gait import GaitPlan, plan_climb
from fws_planner.planning.planner import PlannedPath, plan, resolve_body
from fws_planner.planning.stance import Stance
from fws_planner.planning.verify import verify_path
from fws_planner.planning.waypoint import Waypoint

try:
    __version__ = version("fws_planner")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "BallModel",
    "BodyMap",
    "ClimberParams",
    "ForceWorkspace",
    "FwCache",
    "FwsError",
    "GaitPlan",
    "InputError",
    "Label",
    "ParameterError",
    "PlanarClimber",
    "PlannedPath",
    "PlanningError",
    "RobotModel",
    "Stance",
    "Waypoint",
    "__version__",
    "body_map",
    "build_force_workspace",
    "locate",
    "plan",
    "plan_climb",
    "resolve_body",
    "verify_path",
]
