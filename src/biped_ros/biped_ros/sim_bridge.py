"""sim_bridge node: the MuJoCo simulator behind the topics a real robot's driver would offer.

Publishes /clock, /joint_states, /imu, /odom, /foot_contact/{left,right}; applies
/joint_commands by joint name. As a simulator it also publishes what only it knows (for the
bag and the report): /sim/com (ground-truth CoM), /sim/push (the disturbance force, on the
ticks it acts) and /sim/scenario (the scenario as YAML, latched). Runs the scenario
(duration, seed, noise, push) given as ``scenario.*`` parameters, and, if ``result_path``
is set, writes the run's result there.

Timing modes (``timing_mode``):
- lockstep: publish the state of tick k, wait for the command stamped k (timeout
  ``command_timeout_s``: a clear error), step. Deterministic.
- realtime: after ``realtime_warmup_s`` of lock-step ticks (the robot's start-up, while
  the freshly started Python processes warm up), physics follows the wall clock at
  1 / control_period_s; each tick applies the newest command, as a robot would; command
  latency and missed deadlines are measured.

Safety (issue 6, docs/safety.md): commands are accepted only from ``command_source``
(header.frame_id); others, and any foreign publisher on /joint_commands, are rejected and
reported. Without a valid command (realtime: for ``command_watchdog_s``; lock-step: the wait
timed out) the bridge applies joint damping, as a robot driver would, reports an ERROR
diagnostic, keeps simulating, and leaves safe mode after ``command_recovery_s`` of valid
commands. The run ends at a fall (commanding stops; the report says when).
"""
from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from geometry_msgs.msg import TransformStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from biped_core.config import PROGRESS_PREFIX, BridgeConfig, NodeConfig, SimConfig
from biped_core.disturbance import (PushSchedule, SensorNoise, TerrainSchedule, has_fallen,
                                    obstacles)
from biped_core.errors import BipedError, StateError
from biped_core.params import flatten
from biped_core.report import summarize
from biped_core.runner import RunResult, Touchdown, Trace
from biped_core.safety import SafetySupervisor, damping_torque
from biped_core.scenario import ScenarioConfig
from biped_core.side import Side
from biped_core.sim import MujocoSim
from biped_core.state import RobotState

from . import topics
from .cdr import (clock_template, imu_template, odometry_template, read_joint_state,
                  wrench_stamped_template)
from .convert import StateEncoder, command_torques, stamp_to_ns
from .diagnostics import LoopStats
from .node_tools import StackNode, make_executor, run_node, urdf_path
from .params import declare_config


class SimBridgeNode(StackNode):
    def __init__(self) -> None:
        super().__init__('sim_bridge')
        node_cfg = declare_config(self, NodeConfig)
        self.stats_path = node_cfg.stats_path
        sim_cfg = declare_config(self, SimConfig)
        self._cfg = declare_config(self, BridgeConfig)
        self._scenario = declare_config(self, ScenarioConfig, prefix='scenario.')
        self._mode = node_cfg.timing_mode
        self._sim = MujocoSim(urdf_path(node_cfg), sim_cfg, obstacles(self._scenario.terrain))
        self._period_s = sim_cfg.control_period_s
        self._noise = SensorNoise(self._scenario.noise, self._scenario.seed,
                                  self._sim.joint_names)
        self._pushes = PushSchedule(self._scenario.push, self._period_s)
        self._terrain = TerrainSchedule(self._scenario.terrain)
        self._names = self._sim.joint_names
        self._actuated = self._sim.actuated_names
        self._actuated_index = np.array([self._names.index(n) for n in self._actuated])
        qos = topics.stream_qos(self._mode)
        self._clock_pub = self.create_publisher(Clock, topics.CLOCK, 10)
        self._joint_pub = self.create_publisher(JointState, topics.JOINT_STATES, qos)
        self._imu_pub = self.create_publisher(Imu, topics.IMU, qos)
        self._odom_pub = self.create_publisher(Odometry, topics.ODOM, qos)
        self._contact_pub = {s: self.create_publisher(WrenchStamped, topics.FOOT_CONTACT[s],
                                                      qos) for s in Side}
        self.create_subscription(JointState, topics.JOINT_COMMANDS, self._on_command,
                                 topics.command_subscription_qos(), raw=True)
        self._com_pub = self.create_publisher(Odometry, topics.SIM_COM, qos)
        self._push_pub = self.create_publisher(WrenchStamped, topics.SIM_PUSH,
                                               topics.event_qos())
        self._scenario_pub = self.create_publisher(String, topics.SIM_SCENARIO, QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._scenario_pub.publish(String(data=yaml.safe_dump(
            flatten(self._scenario), sort_keys=False)))
        self._com_msg = odometry_template(topics.ODOM_FRAME, topics.COM_FRAME)
        self._push_msg = wrench_stamped_template(topics.ODOM_FRAME)
        self._encoder = StateEncoder(self._names)
        self._clock_msg = clock_template()
        self._imu_msg = imu_template(topics.BASE_FRAME)
        self.create_subscription(TransformStamped, topics.TOUCHDOWN, self._on_touchdown,
                                 topics.event_qos())
        self._commands: dict[int, np.ndarray] = {}
        self._latest_command = np.zeros(len(self._actuated))
        self._published_at: dict[int, float] = {}
        self.latencies_s: list[float] = []
        self._touchdowns: list[Touchdown] = []
        self._last_touchdown_s = 0.0
        self.loop_stats = LoopStats(self, 'sim_bridge', deadline_s=self._period_s)
        self._torque = np.zeros(len(self._actuated))
        self._effort = np.array([self._sim.model.actuator(n).ctrlrange[1] for n in self._actuated])
        self._safety = SafetySupervisor(round(self._cfg.command_recovery_s * 1e9))
        self._safety_log: list[dict[str, Any]] = []
        self._last_command_wall = time.perf_counter()
        self._last_command_sim_s = 0.0
        self.rejected: dict[str, int] = {}
        self.foreign_publishers: set[str] = set()
        self._joint_digest = hashlib.sha256()    # of every /joint_states payload, in order

    # --- inputs ---------------------------------------------------------------------------
    def _on_command(self, data: bytes) -> None:
        try:
            msg = read_joint_state(data)
            if msg.frame_id != self._cfg.command_source:
                self._reject_source(msg.frame_id)
                return
            torque = command_torques(msg, self._actuated)
        except StateError as exc:
            self.get_logger().error(f'rejected command: {exc}')
            self.rejected['invalid'] = self.rejected.get('invalid', 0) + 1
            return
        self._last_command_wall = time.perf_counter()
        self._last_command_sim_s = self._sim.time_s
        stamp = msg.stamp_ns
        sent = self._published_at.pop(stamp, None)
        if sent is not None:
            self.latencies_s.append(time.perf_counter() - sent)
        self._commands[stamp] = torque
        self._latest_command = torque

    def _reject_source(self, source: str) -> None:
        first = source not in self.rejected
        self.rejected[source] = self.rejected.get(source, 0) + 1
        if first:
            text = (f'rejected /joint_commands from {source!r}: only '
                    f'{self._cfg.command_source!r} may command this robot')
            self.get_logger().error(text)
            self.loop_stats.fault(text)

    def _check_command_publishers(self) -> None:
        """A second publisher on /joint_commands is reported (its commands are rejected)."""
        nodes = {i.node_name for i in self.get_publishers_info_by_topic(topics.JOINT_COMMANDS)}
        for node in sorted(nodes - {self._cfg.command_source} - self.foreign_publishers):
            self.foreign_publishers.add(node)
            text = (f'second publisher on /joint_commands: node {node!r} (only '
                    f'{self._cfg.command_source!r} is accepted)')
            self.get_logger().error(text)
            self.loop_stats.fault(text)

    def _safe_torque(self, truth: RobotState) -> np.ndarray:
        v = truth.joint_velocity_radps[self._actuated_index]
        return damping_torque(v, self._cfg.safe_damping_nm_per_radps, self._effort)

    def _fault(self, cause: str, truth: RobotState) -> None:
        now = time.perf_counter()
        if self._safety.fault(cause, round(now * 1e9)):
            since_ms = (now - self._last_command_wall) * 1e3
            self._safety_log.append({
                'time_s': truth.time_s, 'entered': True, 'cause': cause,
                'ms_since_last_command': since_ms,           # wall clock
                'sim_ms_since_last_command': (truth.time_s - self._last_command_sim_s) * 1e3})
            self.get_logger().error(f'safe mode (joint damping) at t = {truth.time_s:.3f} s, '
                                    f'{since_ms:.1f} ms after the last command: {cause}')
            self.loop_stats.fault(f'safe mode: {cause}')

    def _valid(self, truth: RobotState) -> None:
        if self._safety.valid(round(time.perf_counter() * 1e9)):
            self._safety_log.append({'time_s': truth.time_s, 'entered': False,
                                     'cause': 'commands resumed'})
            self.get_logger().info(f'safe mode left at t = {truth.time_s:.3f} s')
            self.loop_stats.publish({'safe_mode': 'False'})

    def _on_touchdown(self, msg: TransformStamped) -> None:
        side = Side.LEFT if msg.child_frame_id.startswith('l_') else Side.RIGHT
        t = stamp_to_ns(msg.header.stamp) / 1e9
        p = msg.transform.translation
        self._touchdowns.append(Touchdown(t, side, t - self._last_touchdown_s,
                                          np.array([p.x, p.y, p.z])))
        self._last_touchdown_s = t

    # --- outputs --------------------------------------------------------------------------
    def publish_state(self, truth: RobotState) -> None:
        state = self._noise.measure(truth)
        stamp = state.stamp_ns
        enc = self._encoder
        joints = enc.joint_state(state, self._applied_effort())
        self._joint_digest.update(joints)
        self._published_at[stamp] = time.perf_counter()
        # what the controller waits for first, then the planner's contacts, then the rest
        self._odom_pub.publish(enc.odometry(state))
        self._joint_pub.publish(joints)
        for side in Side:
            self._contact_pub[side].publish(enc.contact(state, side))
        self._imu_pub.publish(self._imu(state))
        self._clock_pub.publish(self._clock_msg.serialize(stamp))

    def _publish_truth(self, stamp_ns: int, trace: Trace) -> None:
        """The CoM the trace recorded for this tick (what the report reads from a bag)."""
        com, velocity = trace.last_com()
        self._com_msg.set('pose', com.tolist() + [0.0, 0.0, 0.0, 1.0])
        self._com_msg.set('twist', velocity.tolist() + [0.0, 0.0, 0.0])
        self._com_pub.publish(self._com_msg.serialize(stamp_ns))

    def flush(self, timeout_s: float = 2.0) -> None:
        """Wait until every reliable subscriber (the recorder) has acknowledged."""
        for pub in (self._joint_pub, self._imu_pub, self._odom_pub, self._com_pub,
                    self._push_pub, *self._contact_pub.values()):
            pub.wait_for_all_acked(Duration(seconds=timeout_s))

    def _applied_effort(self) -> np.ndarray:
        effort = np.zeros(len(self._names))
        effort[self._actuated_index] = self._torque
        return effort

    def _imu(self, state: RobotState) -> bytes:
        t = self._imu_msg
        t.set('orientation', state.base_quat_xyzw.tolist())
        t.set('angular_velocity', state.base_angular_velocity_body.tolist())
        t.set('linear_acceleration', self._sim.imu_linear_acceleration_body().tolist())
        return t.serialize(state.stamp_ns)

    # --- the loop -------------------------------------------------------------------------
    def _peers_missing(self) -> list[str]:
        """What the first tick still waits for: every state topic matched by its consumers
        (controller and planner, plus the recorder: ``state_subscribers``), a publisher of
        the swing reference and of commands, and, with a recorder, its subscription of every
        recorded topic that has a publisher. A state published before all are matched is
        lost to them, and lock-step would start on a hole."""
        need = self._cfg.state_subscribers
        checks = [(topics.JOINT_STATES, self._joint_pub.get_subscription_count(), need),
                  (topics.ODOM, self._odom_pub.get_subscription_count(), need),
                  *((topics.FOOT_CONTACT[s], self._contact_pub[s].get_subscription_count(),
                     need - 1) for s in Side),
                  (f'{topics.SWING_REFERENCE} (publishers)',
                   self.count_publishers(topics.SWING_REFERENCE), min(need - 1, 1)),
                  (f'{topics.JOINT_COMMANDS} (publishers)',
                   self.count_publishers(topics.JOINT_COMMANDS), 1)]
        missing = [f'{topic}: {have} of {want}' for topic, have, want in checks if have < want]
        for topic in self._cfg.recorded_topics:      # the recorder subscribes as it discovers
            if self.count_publishers(topic) and not any(
                    i.node_name == topics.RECORDER_NODE
                    for i in self.get_subscriptions_info_by_topic(topic)):
                missing.append(f'{topic}: not yet subscribed by the {topics.RECORDER_NODE}')
        return missing

    def wait_for_peers(self, executor) -> None:
        deadline = time.monotonic() + self._cfg.peer_timeout_s
        while missing := self._peers_missing():
            if time.monotonic() > deadline:
                raise BipedError(
                    f'no controller/planner after {self._cfg.peer_timeout_s} s: matched '
                    f'subscribers/publishers {", ".join(missing)}')
            executor.spin_once(timeout_sec=0.05)
        settle = time.monotonic() + self._cfg.discovery_settle_s
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.05)

    def run(self, executor) -> dict[str, Any]:
        self.wait_for_peers(executor)
        scen = self._scenario
        n_ticks = round(scen.duration_s / self._period_s)
        trace = Trace(n_ticks)
        fell, fall_time = False, None
        waits: list[float] = []
        missed = 0
        wall_start = time.perf_counter()
        next_deadline = wall_start
        truth = self._sim.observe()
        self.publish_state(truth)
        warmup_ticks = round(self._cfg.realtime_warmup_s / self._period_s)
        for k in range(n_ticks):
            if self._mode == 'lockstep' or k < warmup_ticks:
                waits.append(self._wait_command(executor, truth.stamp_ns, first=k == 0))
                command = self._commands.pop(truth.stamp_ns, None)
                if command is None:
                    self._fault(f'lock-step: no command for stamp {truth.stamp_ns} ns (t = '
                                f'{truth.time_s:.3f} s) within {waits[-1]:.3f} s; is '
                                'wbos_controller running on this ROS_DOMAIN_ID?', truth)
                else:
                    self._valid(truth)
            else:
                if k == warmup_ticks:
                    next_deadline = time.perf_counter()
                next_deadline += self._period_s
                missed += self._wait_until(executor, next_deadline)
                command = self._latest_command
                silent_s = time.perf_counter() - self._last_command_wall
                if silent_s > self._cfg.command_watchdog_s:
                    self._fault(f'no valid command for {silent_s * 1e3:.1f} ms (watchdog '
                                f'{self._cfg.command_watchdog_s * 1e3:.0f} ms)', truth)
                else:
                    self._valid(truth)
            self._torque = self._safe_torque(truth) if self._safety.safe or command is None \
                else command
            if k % 1000 == 0:
                self._check_command_publishers()
            self._forget_before(truth.stamp_ns)
            push = self._pushes.force_at(self._sim.tick)
            self._sim.step(self._torque, push)
            if push is not None:
                self._push_msg.set('wrench', list(push) + [0.0, 0.0, 0.0])
                self._push_pub.publish(self._push_msg.serialize(truth.stamp_ns))
            following = self._sim.observe()
            self._terrain.update(self._sim, following)
            if k + 1 < n_ticks:
                self.publish_state(following)     # the controller starts on it now,
            trace.record_truth(truth.time_s, self._sim, self._torque)   # we book-keep
            self._publish_truth(truth.stamp_ns, trace)
            self.loop_stats.tick(waits[-1] if waits else 0.0)
            if self._sim.tick % 1000 == 0:
                print(f'{PROGRESS_PREFIX} {self._sim.time_s:.3f}', flush=True)
            if not fell and has_fallen(truth, scen):
                fell, fall_time = True, truth.time_s
                self.get_logger().error(f'fall detected at t = {fall_time:.3f} s')
                if self._cfg.stop_on_fall:
                    break
            truth = following
        wall = time.perf_counter() - wall_start
        result = RunResult(scen, self._sim.time_s, fell, fall_time, list(self._touchdowns),
                           self._pushes.applied(), trace)
        report = summarize(result)
        report['timing'] = self._timing(wall, waits, missed, trace.ticks)
        report['joint_states_sha256'] = self._joint_digest.hexdigest()
        report['safety'] = {'events': self._safety_log, 'safe_at_end': self._safety.safe,
                            'rejected_commands': dict(self.rejected),
                            'foreign_publishers': sorted(self.foreign_publishers)}
        if self._cfg.result_path:
            path = Path(self._cfg.result_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            result.save(path.with_suffix('.npz'))
            path.write_text(json.dumps(report, indent=2) + '\n')
        return report

    def _wait_command(self, executor, stamp: int, first: bool = False) -> float:
        """Wait for the command of ``stamp`` (``command_timeout_s``; in safe mode only
        ``safe_wait_s``; the first command ``peer_timeout_s``: it also waits for controller
        and planner to discover each other, which the bridge cannot see and which can take
        seconds on a loaded machine); returns the time waited. The caller checks whether it
        came."""
        start = time.perf_counter()
        timeout = self._cfg.safe_wait_s if self._safety.safe else self._cfg.command_timeout_s
        if first:
            timeout = max(timeout, self._cfg.peer_timeout_s)
        deadline = start + timeout
        while stamp not in self._commands:
            now = time.perf_counter()
            if now > deadline:
                break
            executor.spin_once(timeout_sec=deadline - now)
        return time.perf_counter() - start

    def _forget_before(self, stamp: int) -> None:
        """Late commands of past ticks are not kept, nor publications unanswered for 1 s
        (a latency above 1 s is counted as a missed command, not measured)."""
        _drop_oldest(self._commands, stamp)
        _drop_oldest(self._published_at, stamp - 1_000_000_000)

    def _wait_until(self, executor, deadline: float) -> int:
        """Process messages until the wall-clock deadline; 1 if it was already missed."""
        now = time.perf_counter()
        if now > deadline + self._period_s:
            return 1
        while now < deadline:
            executor.spin_once(timeout_sec=max(0.0, deadline - now))
            now = time.perf_counter()
        return 0

    def _timing(self, wall: float, waits: list[float], missed: int, ticks: int
                ) -> dict[str, Any]:
        lat = np.array(self.latencies_s) if self.latencies_s else np.zeros(0)
        w = np.array(waits) if waits else np.zeros(0)
        return {
            'mode': self._mode, 'wall_time_s': wall, 'ticks': ticks,
            'real_time_factor': (ticks * self._period_s / wall) if wall > 0 else None,
            'missed_deadlines': missed, 'missed_deadline_rate': missed / ticks if ticks else None,
            'command_latency_s': ({'p50': float(np.percentile(lat, 50)),
                                   'p99': float(np.percentile(lat, 99)),
                                   'max': float(lat.max()), 'count': int(lat.size)}
                                  if lat.size else None),
            'lockstep_wait_s': ({'p50': float(np.percentile(w, 50)),
                                 'p99': float(np.percentile(w, 99))} if w.size else None),
        }


def _drop_oldest(book: dict[int, Any], before: int) -> None:
    """Remove entries with stamps < ``before`` from a dict filled in stamp order (dicts keep
    insertion order): only the front is looked at, O(removed) per tick."""
    while book:
        oldest = next(iter(book))
        if oldest >= before:
            return
        del book[oldest]


def spin_bridge(node: SimBridgeNode) -> None:
    executor = make_executor()
    executor.add_node(node)
    report = node.run(executor)
    node.flush()
    node.get_logger().info(
        f'done: {report["sim_time_s"]:.1f} s simulated, fell={report["fell"]}, '
        f'steps={report["steps"]}, real-time factor '
        f'{report["timing"]["real_time_factor"]:.2f}')


def main(args: list[str] | None = None) -> int:
    return run_node('sim_bridge', SimBridgeNode, spin_bridge, args)


if __name__ == '__main__':
    raise SystemExit(main())
