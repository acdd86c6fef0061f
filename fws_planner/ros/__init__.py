"""The ROS 2 layer: the planner node, the mock climber, the node demo. The only subpackage
(with the top-level ``msg_adapters``) that imports rclpy or message packages.

The node: :mod:`~fws_planner.ros.node` (``PlannerNode``: inputs, builds, waiting,
reporting; ``main``), :mod:`~fws_planner.ros.services` (its services and plan publishing),
:mod:`~fws_planner.ros.settings` (parameter schema, validation, shipped config),
:mod:`~fws_planner.ros.inputs` (input checks), :mod:`~fws_planner.ros.worker` (FW build
jobs and the builder thread), :mod:`~fws_planner.ros.runtime` (spin and clean shutdown,
guarded callbacks, QoS profiles; shared with the mock). The robot stand-in:
:mod:`~fws_planner.ros.mock_climber`. Around them: :mod:`~fws_planner.ros.processes`
(``python -m`` children on DDS kept on loopback), :mod:`~fws_planner.ros.client` (a client
node in this process), :mod:`~fws_planner.ros.node_demo` (the ROS part of ``make demo``,
which :mod:`fws_planner.demo` runs), :mod:`~fws_planner.ros.harness` (the load and storm
harness of the tests and benchmarks). Climb composition is planning:
:mod:`fws_planner.planning.climb`.
"""
