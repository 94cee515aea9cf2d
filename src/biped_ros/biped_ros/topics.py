"""Topic names and QoS of the stack (the README's topic table is the contract)."""
from __future__ import annotations

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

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
TASK_REFERENCE = '/wbos/task_reference'
TASK_STATE = '/wbos/task_state'
COM = '/wbos/com'
GRF = '/wbos/grf'
STATUS = '/wbos/status'
DIAGNOSTICS = '/diagnostics'
SIM_COM = '/sim/com'
SIM_PUSH = '/sim/push'
SIM_SCENARIO = '/sim/scenario'

ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'
COM_FRAME = 'com'

RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def stream_qos(timing_mode: str) -> QoSProfile:
    """QoS of the 1 kHz streams. Lock-step must lose nothing (reliable, deep queue);
    real time wants the newest sample (sensor-data profile: best effort, keep last 5)."""
    return RELIABLE if timing_mode == 'lockstep' else qos_profile_sensor_data


def command_qos() -> QoSProfile:
    """Commands are always reliable: a lost command is a missed tick."""
    return RELIABLE
