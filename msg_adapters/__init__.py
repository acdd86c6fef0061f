"""Conversions between ROS 2 messages and fws_planner's own types, both ways.

The only package besides the node, the mock climber and the node demo that imports
ROS message types. One module per interface:

- :mod:`msg_adapters.contacts` - ``stance`` (sensor_msgs/MultiDOFJointState)
- :mod:`msg_adapters.load` - ``load`` (geometry_msgs/WrenchStamped)
- :mod:`msg_adapters.joints` - ``joint_states`` (sensor_msgs/JointState)
- :mod:`msg_adapters.paths` - plans (nav_msgs/Path) and GetPlan requests
- :mod:`msg_adapters.trajectory` - ``~/joint_trajectory`` (trajectory_msgs/JointTrajectory)
- :mod:`msg_adapters.grid` - FW rasters (nav_msgs/OccupancyGrid)
- :mod:`msg_adapters.markers` - ``~/markers`` (visualization_msgs/MarkerArray)
- :mod:`msg_adapters.holds` - ``~/holds`` (sensor_msgs/PointCloud2)
- :mod:`msg_adapters.obstacles` - ``~/obstacles`` (visualization_msgs/MarkerArray)
- :mod:`msg_adapters.diagnostics` - ``/diagnostics`` (diagnostic_msgs/DiagnosticArray)
- :mod:`msg_adapters.status` - ``~/status`` (std_msgs/String)
- :mod:`msg_adapters.stamps` - Time / Duration

Every ``*_from_msg`` raises :class:`fws_planner.exceptions.InputError` on input it cannot
use, with a message that says why.
"""
