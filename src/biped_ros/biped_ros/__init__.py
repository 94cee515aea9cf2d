"""ROS 2 nodes of the biped stack: message translation around biped_core."""
