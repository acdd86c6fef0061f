"""Force-Workspace (FW) planning for multi-limb robots that push on their surroundings.

The library is pure Python + numpy: nothing here imports rclpy. The ROS 2 node lives in
:mod:`fws_planner.ros.node` and the message conversions in the top-level ``msg_adapters``
package.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> model = PlanarClimber(ClimberParams.from_name("table1"), pose=1)
>>> fw = build_force_workspace(model, depth=5)
>>> fw.stats.count["feasible"] > 0
True
"""

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.tree import ForceWorkspace, build_force_workspace
from fws_planner.exceptions import FwsError, InputError, ParameterError, PlanningError

__all__ = [
    "ClimberParams",
    "ForceWorkspace",
    "FwsError",
    "InputError",
    "ParameterError",
    "PlanarClimber",
    "PlanningError",
    "build_force_workspace",
]

__version__ = "0.1.0"
