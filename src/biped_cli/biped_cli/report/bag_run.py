"""A run rebuilt from its bag: what ``biped report BAG`` summarises and plots.

Only recorded messages are used (no file the bridge wrote): the scenario from /sim/scenario,
the ground-truth CoM from /sim/com (the values the bridge's own trace books, every
``truth_every`` ticks: the report's timeline),
commanded torques from /joint_commands, touchdowns from /planner/touchdown, pushes from
/sim/push, the true base (fall detection, rendering) from /sim/odom, the estimated base from
/odom (the state_estimator's: the estimator's errors), joint positions from
/joint_states and the legs' sides from /robot_description (a link is on the side its
branch leaves the torso on: any robot's names). So a report from the bag and the bridge's
summary agree (tested). A bag without /sim/odom (a robot's) takes its base from /odom and
has no estimator errors.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from biped_bag.reader import Bag
from biped_core.errors import BagError
from biped_core.params import build
from biped_core.quaternion import tilt_of_xyzw
from biped_core.robot import RobotConfig, legs
from biped_core.urdf_tree import UrdfTree
from biped_wire import names as topic
from biped_wire.cdr import (read_joint_state, read_odometry, read_string,
                            read_transform_stamped, read_wrench_stamped)
from biped_sim.disturbance import Push
from biped_sim.params_file import parse_yaml
from biped_sim.scenario import ScenarioConfig
from biped_sim.trace import RunResult, Touchdown, Trace

NEEDED = (topic.SIM_SCENARIO, topic.SIM_COM)


@dataclass(frozen=True)
class BagRun:
    result: RunResult
    base_time_s: np.ndarray               # (N,) of /sim/odom (else /odom)
    base_position_world: np.ndarray       # (N, 3)
    base_quat_xyzw: np.ndarray            # (N, 4)
    joint_names: tuple[str, ...]
    joint_time_s: np.ndarray              # (M,) of /joint_states
    joint_position_rad: np.ndarray        # (M, n) measured (noisy in the noise scenario)
    description: str | None = None        # the recorded /robot_description (the URDF)


READERS = {topic.SIM_SCENARIO: read_string, topic.SIM_COM: read_odometry,
           topic.JOINT_COMMANDS: read_joint_state, topic.TOUCHDOWN: read_transform_stamped,
           topic.SIM_PUSH: read_wrench_stamped, topic.ODOM: read_odometry,
           topic.SIM_ODOM: read_odometry, topic.JOINT_STATES: read_joint_state,
           topic.ROBOT_DESCRIPTION: read_string}


def _read_all(bag: Bag) -> dict[str, list]:
    """Every message of the topics a report needs, decoded, in one pass over the bag."""
    topics = [t for t in READERS if t in bag.topics]
    out: dict[str, list] = {t: [] for t in READERS}
    for m in bag.messages(topics):
        out[m.topic].append(READERS[m.topic](m.data))
    return out


def _scenario(bag: Bag, texts: list[str]) -> ScenarioConfig:
    if not texts:
        raise BagError(f'{bag.directory}: /sim/scenario has no message (was the recorder '
                       'started before the sim_bridge?)')
    return build(ScenarioConfig, parse_yaml(texts[0]))


def _pushes(ticks: list, period_s: float) -> list[Push]:
    pushes: list[Push] = []
    group: list = []
    for w in ticks + [None]:
        if w is not None and group and w.stamp_ns - group[-1].stamp_ns <= round(period_s * 1e9):
            group.append(w)
            continue
        if group:
            f = np.array([g.force for g in group])
            pushes.append(Push(group[0].stamp_ns / 1e9,
                               float(np.linalg.norm(f, axis=1).sum() * period_s),
                               math.degrees(math.atan2(f[0, 1], f[0, 0]))))
        group = [w] if w is not None else []
    return pushes


def _base_arrays(odom: list, stamps: np.ndarray, names: tuple[str, str, str]
                 ) -> dict[str, np.ndarray]:
    """Position, orientation and body-frame linear velocity of ``odom`` at ``stamps``
    (a stamp without a message: zeros)."""
    by_stamp = {o.stamp_ns: o for o in odom}
    rows = [by_stamp.get(int(s)) for s in stamps]
    zero = (0.0, 0.0, 0.0)
    return {names[0]: np.array([o.position if o else zero for o in rows]).reshape(-1, 3),
            names[1]: np.array([o.orientation_xyzw if o else (0.0, 0.0, 0.0, 1.0)
                                for o in rows]).reshape(-1, 4),
            names[2]: np.array([o.linear if o else zero for o in rows]).reshape(-1, 3)}


def _leading(stamps: np.ndarray, odom: list) -> np.ndarray:
    """The ticks from the first up to the last that has an estimate (valid or not)."""
    have = {o.stamp_ns for o in odom}
    n = max((k + 1 for k, s in enumerate(stamps) if int(s) in have), default=0)
    return stamps[:n]


def _sides(descriptions: list[str]):
    """The leg a touchdown's foot frame is on: by the recorded URDF's geometry (any robot),
    or, in a bag without /robot_description, by the paper robot's names."""
    if descriptions:
        tree = UrdfTree(descriptions[0], '/robot_description')

        def by_geometry(frame: str):
            side = tree.side_of(frame)
            if side is None:
                raise BagError(f'/planner/touchdown names {frame!r}, which is on no leg of '
                               'the recorded /robot_description')
            return side
        return by_geometry
    sole_side = {leg.sole_frame: s for s, leg in legs(RobotConfig()).items()}

    def by_name(frame: str):
        if frame not in sole_side:
            raise BagError(f'/planner/touchdown names {frame!r}; a bag without '
                           f'/robot_description is read as the paper robot\'s (feet '
                           f'{sorted(sole_side)})')
        return sole_side[frame]
    return by_name


def load_bag_run(bag: Bag) -> BagRun:
    missing = [t for t in NEEDED if t not in bag.topics]
    if missing:
        raise BagError(f'{bag.directory} lacks {missing}: a report needs a bag of a '
                       '`biped walk` run (the recorder records them by default)')
    msgs = _read_all(bag)
    scenario = _scenario(bag, msgs[topic.SIM_SCENARIO])
    com = msgs[topic.SIM_COM]
    if len(com) < 2:
        raise BagError(f'{bag.directory}: /sim/com has {len(com)} message(s); nothing to report')
    stamps = np.array([c.stamp_ns for c in com])
    period_s = float(np.median(np.diff(stamps))) / 1e9        # of the truth (the timeline)
    joint_stamps = np.array([j.stamp_ns for j in msgs[topic.JOINT_STATES]])
    control_period_s = float(np.median(np.diff(joint_stamps))) / 1e9 \
        if joint_stamps.size > 1 else period_s
    torques = {js.stamp_ns: js.effort for js in msgs[topic.JOINT_COMMANDS]}
    n_act = len(next(iter(torques.values()))) if torques else 6
    truth_base = msgs[topic.SIM_ODOM] or msgs[topic.ODOM]
    trace = Trace(len(com))
    trace.extend_truth({
        'time_s': stamps / 1e9,
        'com_world': np.array([c.position for c in com]),
        'com_velocity_world': np.array([c.linear for c in com]),
        'torque_nm': np.array([torques.get(int(s), np.zeros(n_act)) for s in stamps]),
        **_base_arrays(truth_base, stamps, ('base_position_world', 'base_quat_xyzw',
                                            'base_velocity_body'))})
    if msgs[topic.SIM_ODOM] and msgs[topic.ODOM]:
        trace.extend_estimate(_base_arrays(msgs[topic.ODOM], _leading(stamps, msgs[topic.ODOM]),
                                           tuple(Trace.ESTIMATE)))
    touchdowns, last = [], 0.0
    side_of = _sides(msgs[topic.ROBOT_DESCRIPTION])
    for td in msgs[topic.TOUCHDOWN]:
        t = td.stamp_ns / 1e9
        touchdowns.append(Touchdown(t, side_of(td.child_frame_id), t - last,
                                    np.array(td.translation)))
        last = t
    odom = truth_base
    base_t = np.array([o.stamp_ns for o in odom]) / 1e9
    base_p = np.array([o.position for o in odom]).reshape(-1, 3)
    base_q = np.array([o.orientation_xyzw for o in odom]).reshape(-1, 4)
    fall_time = None
    for t, p, q in zip(base_t, base_p, base_q):
        if p[2] < scenario.fall_base_height_m or tilt_of_xyzw(q) > scenario.fall_tilt_rad:
            fall_time = float(t)
            break
    joints = msgs[topic.JOINT_STATES]
    names = tuple(joints[0].name) if joints else ()
    sim_time_s = (stamps[-1] - stamps[0]) / 1e9 + period_s
    result = RunResult(scenario, sim_time_s, fall_time is not None, fall_time, touchdowns,
                       _pushes(msgs[topic.SIM_PUSH], control_period_s), trace)
    descriptions = msgs[topic.ROBOT_DESCRIPTION]
    return BagRun(result, base_t, base_p, base_q, names,
                  np.array([j.stamp_ns for j in joints]) / 1e9,
                  np.array([j.position for j in joints]).reshape(len(joints), len(names)),
                  descriptions[0] if descriptions else None)
