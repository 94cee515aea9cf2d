"""A robot is data: which joints of its URDF are each leg's hip roll, hip pitch and knee, its
passive joints, the frames of its feet (docs/robots.md).

The stack assumes a point-foot biped with three actuated joints per leg (hip roll, hip pitch,
knee, in that order from the torso) and, at most, passive joints below the knee (the paper's
robot has a passive ankle pitch; ODRI's Bolt none). Everything that names a joint or a frame
reads it from :class:`RobotConfig`: the control model (biped_core.model), the simulator's
plant, the driver's messages, the contract's joint names. Its defaults are the paper's robot;
a robot file, ``config/robots/<name>.yaml``, holds the same keys for another one (read by
biped_cli.robots: the core reads no files but the URDF).
"""
from __future__ import annotations

from dataclasses import dataclass

from .errors import ConfigError
from .params import param
from .side import Side

ROLES = ('hip_roll', 'hip_pitch', 'knee')     # the actuated joints of a leg, torso to foot


@dataclass(frozen=True)
class RobotConfig:
    """The names of a robot's legs and feet in its URDF; each pair left, then right."""

    base_frame: str = param('base_link', 'the free-flyer body: the URDF\'s root link')
    actuated_joints: tuple[str, ...] = param(
        ['l_hip_roll', 'l_hip_pitch', 'l_knee', 'r_hip_roll', 'r_hip_pitch', 'r_knee'],
        'the actuated joints, left leg then right, each hip roll, hip pitch, knee: the '
        'controller\'s order')
    passive_joints: tuple[str, ...] = param(
        ['l_ankle', 'r_ankle'], 'joints that carry no torque (locked in the control model), '
        'left leg then right, as many each; the first of a leg is its ankle pitch (the foot '
        'flat at start); empty: none')
    contact_frames: tuple[str, ...] = param(
        ['l_ankle', 'r_ankle'], 'left, right: the point the ground holds in stance (the '
        'paper\'s J_c, eq. 1); a swing reference names its foot by it')
    sole_frames: tuple[str, ...] = param(
        ['l_sole', 'r_sole'], 'left, right: the frame of each foot\'s force sensor '
        '(/foot_contact/*)')
    foot_bodies: tuple[str, ...] = param(
        ['l_foot', 'r_foot'], 'left, right: the link that touches the ground (its collision '
        'geometry is the simulator\'s foot)')
    effort_limits_nm: tuple[float, ...] = param(
        (), 'the actuated joints\' effort limits [N m], in actuated_joints\' order, where the '
        'URDF\'s are not the actuators\' (placeholders such as 1000); empty: the URDF\'s')
    contact_height_m: float = param(
        -1.0, 'height of the contact frame above flat ground in stance [m] (a round foot: its '
        'radius); negative: the contact frame\'s height above the sole frame in the URDF (the '
        'paper\'s robot: its ankle axis above its sole)', -1.0, 1.0)


@dataclass(frozen=True)
class Leg:
    """One leg's names in the URDF."""

    actuated: tuple[str, str, str]   # hip roll, hip pitch, knee
    passive: tuple[str, ...]
    contact_frame: str
    sole_frame: str
    foot_body: str


def legs(robot: RobotConfig) -> dict[Side, Leg]:
    """Each side's names, checked: three actuated joints a leg, the same number of passive
    joints each, one of each frame a side, no name twice."""
    pairs = {'contact_frames': robot.contact_frames, 'sole_frames': robot.sole_frames,
             'foot_bodies': robot.foot_bodies}
    bad = {k: list(v) for k, v in pairs.items() if len(v) != 2}
    if len(robot.actuated_joints) != 2 * len(ROLES) or len(robot.passive_joints) % 2 or bad:
        raise ConfigError(
            f'robot: actuated_joints must name {2 * len(ROLES)} joints (left then right: '
            f'{", ".join(ROLES)}), got {list(robot.actuated_joints)}; passive_joints as many '
            f'each leg, got {list(robot.passive_joints)}; and one frame each side (left, '
            f'right) in {sorted(pairs)}' + (f', got {bad}' if bad else ''))
    joints = [*robot.actuated_joints, *robot.passive_joints]
    if len(set(joints)) != len(joints):
        raise ConfigError(f'robot: a joint is named twice in {joints}')
    limits = robot.effort_limits_nm
    if limits and (len(limits) != len(robot.actuated_joints)
                   or not all(v > 0.0 for v in limits)):
        raise ConfigError(f'robot: effort_limits_nm must give {len(robot.actuated_joints)} '
                          f'positive limits [N m] (one per actuated joint) or none, got '
                          f'{list(limits)}')
    k, p = len(ROLES), len(robot.passive_joints) // 2
    return {side: Leg(tuple(robot.actuated_joints[i * k:(i + 1) * k]),
                      tuple(robot.passive_joints[i * p:(i + 1) * p]),
                      robot.contact_frames[i], robot.sole_frames[i], robot.foot_bodies[i])
            for i, side in enumerate(Side)}


def side_of(robot: RobotConfig, name: str) -> Side:
    """The leg a name of this robot belongs to (a joint, a contact or sole frame, a foot)."""
    for side, leg in legs(robot).items():
        if name in (*leg.actuated, *leg.passive, leg.contact_frame, leg.sole_frame,
                    leg.foot_body):
            return side
    raise ConfigError(f'{name!r} is no joint or foot frame of this robot (its legs: '
                      f'{legs(robot)})')
