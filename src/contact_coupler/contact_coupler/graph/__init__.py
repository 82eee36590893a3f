"""The ROS 2 node graph: protocol, partner and coupler nodes, and the launcher of
``railcat run --graph``. The only part of railcat that imports rclpy."""
