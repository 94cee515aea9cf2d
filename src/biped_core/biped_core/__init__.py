"""ROS-free core of the passive-foot biped stack.

Dynamics (Pinocchio), the WBOS controller (paper eqs. 1-8), the foot placement planner
(eqs. 9-18), the gait state machine, safety, the state estimator, the one control cycle and
the URDF's transform tree. Nothing in this package imports rclpy, message types or a
simulator (the MuJoCo plant is biped_sim's); time is always passed in.
"""
