"""ROS-free core of the passive-foot biped stack.

Dynamics (Pinocchio), the WBOS controller (paper eqs. 1-8), the foot placement planner
(eqs. 9-18), the gait state machine and the MuJoCo simulator wrapper. Nothing in this package
imports rclpy or message types; time is always passed in.
"""
