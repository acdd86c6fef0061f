"""The ROS 2 layer: the planner node, the mock climber, the demo. The only subpackage (with the
top-level ``msg_adapters``) that imports rclpy or message packages."""
