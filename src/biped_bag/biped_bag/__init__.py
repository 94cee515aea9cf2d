"""rosbag2-compatible MCAP bags without ROS (docs/bags.md)."""
