"""Every topic, node and frame name of the stack, written once (the README's topic table is
the contract). ROS-free: the nodes take their QoS from biped_ros.topics, everything else
(bags, reports, the recorder's topic list, the contract) only these names."""
from __future__ import annotations

from biped_core.side import Side

CLOCK = '/clock'
JOINT_STATES = '/joint_states'
IMU = '/imu'
ODOM = '/odom'
FOOT_CONTACT = {Side.LEFT: '/foot_contact/left', Side.RIGHT: '/foot_contact/right'}
JOINT_COMMANDS = '/joint_commands'
SWING_REFERENCE = '/planner/swing_reference'
FOOT_TARGET = '/planner/foot_target'
TOUCHDOWN = '/planner/touchdown'
CMD_VEL = '/cmd_vel'
TASK_REFERENCE = '/wbos/task_reference'
TASK_STATE = '/wbos/task_state'
COM = '/wbos/com'
GRF = '/wbos/grf'
STATUS = '/wbos/status'
DIAGNOSTICS = '/diagnostics'
ROSOUT = '/rosout'
ROBOT_DESCRIPTION = '/robot_description'
SIM_ODOM = '/sim/odom'
SIM_COM = '/sim/com'
SIM_PUSH = '/sim/push'
SIM_SCENARIO = '/sim/scenario'
TF = '/tf'
TF_STATIC = '/tf_static'
MARKERS = '/viz/markers'
RECORDER_PROGRESS = '/recorder/progress'

# what a run records by default: every topic above but the operator's pushes to the simulator
RECORDED_TOPICS = (
    CLOCK, JOINT_STATES, IMU, ODOM, FOOT_CONTACT[Side.LEFT], SIM_ODOM, FOOT_CONTACT[Side.RIGHT],
    JOINT_COMMANDS, SWING_REFERENCE, FOOT_TARGET, TOUCHDOWN, CMD_VEL, TASK_REFERENCE, TASK_STATE,
    COM, GRF, STATUS, SIM_COM, SIM_PUSH, SIM_SCENARIO, DIAGNOSTICS, ROSOUT, TF, TF_STATIC,
    ROBOT_DESCRIPTION, MARKERS)

RECORDER_NODE = 'recorder'
ESTIMATOR_NODE = 'state_estimator'

ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'
COM_FRAME = 'com'
