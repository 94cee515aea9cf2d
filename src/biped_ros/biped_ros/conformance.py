"""The conformance kit's node: attaches to a running driver, observes its topics and probes
it for a bounded time, then judges the observations against the driver contract
(biped_wire.contract, docs/driver.md).

The probe, on the wall clock from the first /joint_states: commanded (the kit answers every
state with a constant torque, as the controller would, stamped with the state), malformed
(each state answered first with an invalid command, then the valid one), foreign (first a
command of another commander, then the valid one), commanded, stopped (no command: the
driver's watchdog must apply joint damping), resumed. In lock-step the driver waits for each
command, so the kit is its commander (start the kit first; the bridge with
``start_after: []``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

from biped_core.errors import BipedError, StateError
from biped_core.model import RobotModel
from biped_core.robot import RobotConfig
from biped_core.side import Side
from biped_wire import names
from biped_wire.cdr import joint_state_template, read_imu, read_joint_state, read_wrench_stamped
from biped_wire.contract import STATE_TOPICS, Observations, Sample, Verdict, judge

from . import realtime, topics
from .node_config import RealtimeConfig


@dataclass(frozen=True)
class KitConfig:
    timing: str = 'realtime'
    duration_s: float = 5.0             # the probe, not counting the stopped phase
    wait_s: float = 30.0                # for the driver's first /joint_states
    period_s: float = 0.001
    command_source: str = 'wbos_controller'
    watchdog_s: float = 0.03
    command_timeout_s: float = 2.0      # lock-step: the driver's wait before safe mode
    damping_nm_per_radps: float = 5.0
    rate_fraction: float = 0.95         # S3: at least this share of the control rate
    slack_s: float | None = None        # W1: the damping this long after the watchdog at most
    priority: int = 80                  # SCHED_FIFO of the kit, the commander: the controller's


# the share of the probe each phase takes, in order (the stopped phase is timed apart)
PHASES = (('commanded', 0.4), ('malformed', 0.15), ('foreign', 0.15), ('commanded_again', 0.1))
COMMAND_NM = np.array([0.5, -0.4, 0.3, -0.5, 0.4, -0.3])     # distinct from any damping
PROBE_NM = np.array([7.0, 7.0, 7.0, 7.0, 7.0, 7.0])


class ConformanceNode(Node):
    def __init__(self, config: KitConfig, model: RobotModel) -> None:
        super().__init__('conformance_kit')
        self.cfg = config
        self.model = model
        actuated = list(model.actuated_names)
        qos = topics.stream_subscription_qos(config.timing)
        self.samples: dict[str, list[Sample]] = {t: [] for t in STATE_TOPICS}
        self.create_subscription(JointState, names.JOINT_STATES, self._on_joints, qos,
                                 raw=True)
        self.create_subscription(Imu, names.IMU, self._on_imu, qos, raw=True)
        for side, topic in names.FOOT_CONTACT.items():
            self.create_subscription(WrenchStamped, topic,
                                     lambda d, t=topic: self._on_contact(t, d), qos, raw=True)
        self._pub = self.create_publisher(JointState, names.JOINT_COMMANDS,
                                          topics.command_qos(config.timing))
        self._valid = joint_state_template(config.command_source, actuated, 0, 0, 6)
        self._valid.set('effort', COMMAND_NM.tolist())
        self._foreign = joint_state_template('conformance_intruder', actuated, 0, 0, 6)
        self._foreign.set('effort', PROBE_NM.tolist())
        self._malformed = joint_state_template(config.command_source, actuated[:5] + ['bogus'],
                                               0, 0, 6)
        self._malformed.set('effort', [float('nan')] * 6)
        self.phase = 'waiting'
        self.probes: dict[str, tuple[float, float]] = {}
        self.undecodable = 0

    # --- receiving ----------------------------------------------------------------------
    def _on_joints(self, data: bytes) -> None:
        now = time.monotonic()
        try:
            m = read_joint_state(data)
        except StateError:
            self.undecodable += 1
            return
        values = np.concatenate([m.position, m.velocity])
        self.samples[names.JOINT_STATES].append(Sample(
            m.stamp_ns, now, m.frame_id, tuple(m.name), values, m.position, m.velocity,
            m.effort))
        self._answer(m.stamp_ns)

    def _on_imu(self, data: bytes) -> None:
        try:
            m = read_imu(data)
        except StateError:
            self.undecodable += 1
            return
        self.samples[names.IMU].append(Sample(m.stamp_ns, time.monotonic(), m.frame_id, (),
                                              np.array(m.orientation_xyzw + m.angular_velocity
                                                       + m.linear_acceleration)))

    def _on_contact(self, topic: str, data: bytes) -> None:
        try:
            m = read_wrench_stamped(data)
        except StateError:
            self.undecodable += 1
            return
        self.samples[topic].append(Sample(m.stamp_ns, time.monotonic(), m.frame_id, (),
                                          np.array(m.force + m.torque)))

    def _answer(self, stamp_ns: int) -> None:
        """What a controller would send for this state, in the phase the probe is in."""
        phase = self.phase
        if phase in ('stopped', 'waiting_done', 'done'):
            return
        if phase == 'malformed':
            self._pub.publish(self._malformed.serialize(stamp_ns))
        elif phase == 'foreign':
            self._pub.publish(self._foreign.serialize(stamp_ns))
        self._pub.publish(self._valid.serialize(stamp_ns))

    # --- the probe ----------------------------------------------------------------------
    def run(self, spin) -> Observations:
        cfg = self.cfg
        deadline = time.monotonic() + cfg.wait_s
        self.phase = 'commanded'                    # answer the first states at once
        while not self.samples[names.JOINT_STATES]:
            if time.monotonic() > deadline:
                raise BipedError(f'no /joint_states within {cfg.wait_s:.0f} s: is the driver '
                                 'running on this ROS_DOMAIN_ID?')
            spin(0.05)
        if cfg.timing == 'realtime':
            self._settle(spin)
        for name, share in PHASES:
            self.phase = name
            begin = time.monotonic()
            end = begin + share * cfg.duration_s
            self._spin_until(spin, end)
            # judged from a little after the phase began: the first states after a change
            # still report the command of before (the driver applies the newest it has)
            self.probes[name] = (begin + min(0.25 * share * cfg.duration_s, 0.5), end)
        self.phase = 'stopped'
        stopped = time.monotonic()
        hold = (cfg.command_timeout_s + 1.0 if cfg.timing == 'lockstep'
                else max(0.3, 5 * cfg.watchdog_s))
        self._spin_until(spin, stopped + hold)
        self.phase = 'resumed'
        resumed = time.monotonic()
        self._spin_until(spin, resumed + 0.1 * cfg.duration_s)
        self.phase = 'done'
        self._spin_until(spin, time.monotonic() + 0.1)
        return Observations(
            cfg.timing, cfg.period_s, self.model.joint_names, self.model.actuated_names,
            tuple(self.model.sole_frame_name[s] for s in Side), cfg.damping_nm_per_radps,
            cfg.watchdog_s, cfg.command_timeout_s,
            np.asarray(self.model.limits.effort_nm, dtype=float), self.samples, COMMAND_NM,
            PROBE_NM, self.probes, stopped, resumed, cfg.rate_fraction, cfg.slack_s)

    def _settle(self, spin, window_s: float = 0.2, limit_s: float = 10.0) -> None:
        """Until the driver's stamps advance with the wall clock (a driver may start with
        a warm-up, as the simulator bridge does), at most ``limit_s``."""
        joints = self.samples[names.JOINT_STATES]
        give_up = time.monotonic() + limit_s
        while time.monotonic() < give_up:
            first = joints[-1]
            self._spin_until(spin, time.monotonic() + window_s)
            last = joints[-1]
            wall = last.arrival_s - first.arrival_s
            if wall > 0 and (last.stamp_ns - first.stamp_ns) / 1e9 >= 0.9 * wall:
                return

    @staticmethod
    def _spin_until(spin, end: float) -> None:
        while (now := time.monotonic()) < end:
            spin(min(0.05, end - now))


def run_kit(config: KitConfig, urdf: str, robot: RobotConfig | None = None,
            args: list[str] | None = None) -> list[Verdict]:
    """Attach, probe, judge, for the robot of ``urdf`` (``robot``: its names, biped_core.robot;
    the paper's by default). rclpy is initialised and shut down here."""
    from rclpy.experimental import EventsExecutor
    rclpy.init(args=args)
    try:
        node = ConformanceNode(config, RobotModel(urdf, robot=robot))
        if config.priority:
            # scheduled as the controller it stands in for: a kit delayed by a busy machine
            # drops states from its sensor-data queue and answers late, which is not the
            # driver's doing (a warning, and normal scheduling, where it is not permitted)
            applied = realtime.apply(RealtimeConfig(priority=config.priority, lock_memory=False,
                                                    cpu_latency_us=-1), node.get_name())
            for warning in applied.warnings:
                node.get_logger().warning(warning)
        executor = EventsExecutor()
        executor.add_node(node)
        observations = node.run(lambda timeout: executor.spin_once(timeout_sec=timeout))
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return judge(observations)
