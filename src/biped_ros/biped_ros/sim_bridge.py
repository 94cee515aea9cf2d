"""sim_bridge node: the scenario simulator behind the topics a robot's driver offers.

Publishes what a driver publishes (biped_ros.driver_io: /joint_states, /foot_contact/*,
/imu, /clock: what the robot senses, no /odom) and applies /joint_commands by joint name.
As a simulator it also publishes what only it knows, for bags and reports
(biped_ros.sim_truth: /sim/odom, /sim/com, /sim/push, /sim/scenario); it reads
nothing but /joint_commands (the planner's touchdowns, the steps, are the bag's). The scenario
(``scenario.*``) runs in biped_sim.ScenarioSim, the simulator the core runner uses; the
timing policy (``timing_mode``) is biped_ros.bridge_timing; the loop, the commands and
the safety (whom it obeys, the watchdog, the safe command) are biped_ros.driver_node's, as
for any driver (docs/safety.md): the simulator is its hardware (:class:`SimHardware`). At
the end it writes the run's result to ``result_path`` (JSON, and the trace as .npz).
"""
from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from biped_core.robot import RobotConfig
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_sim.config import SimConfig
from biped_sim.report import summarize, write_run
from biped_sim.scenario import ScenarioConfig
from biped_sim.scenario_sim import ScenarioSim
from biped_wire import names

from biped_core.safety import command_source_name
from biped_wire.paths import module as paths_module

from . import graph, node_specs, sim_compiled, topics
from .bridge_timing import Headroom, Lockstep, Realtime, SlotCommands
from .command_graph import CommandGraph
from .diagnostics import in_slack
from .driver_node import DriverNode
from .executor import TakeExecutor
from .node_config import HEADROOM_PREFIX, PROGRESS_PREFIX, RESULT_PREFIX, BridgeConfig
from .node_tools import run_node, urdf_path
from .operator import OperatorPublisher
from .params import declare_config
from .recorder_pace import RecorderPace
from .sim_truth import SimTruthPublisher

PROGRESS_TICKS = 1000        # a progress line (and a check of the command's publishers)


class SimHardware:
    """The simulated robot behind the driver boundary (biped_ros.driver_node.Hardware): its
    sensors read by ScenarioSim, its torques applied for one physics period each, and what
    only the simulator knows of each period published (``node.truth_out``)."""

    def __init__(self, node: 'SimBridgeNode', sim: ScenarioSim) -> None:
        self._node, self.sim = node, sim
        plant = sim.plant
        self.joint_names, self.actuated_names = plant.joint_names, plant.actuated_names
        self.sole_frames = {s: plant.legs[s].sole_frame for s in Side}
        self.effort_limit_nm = np.array([plant.model.actuator(n).ctrlrange[1]
                                         for n in self.actuated_names])

    def read(self) -> SensorFrame:
        plant = self.sim.plant
        self._node.operator.publish(plant.tick, plant.time_s)  # first: it applies to it
        return self.sim.sense()

    def write(self, torque_nm: np.ndarray, periods: int = 1) -> None:
        """``periods`` > 1: the loop came late (real time): the elapsed periods, the command
        held (as a motor holds it); each sensed, too late to be published."""
        self._step(torque_nm)
        for _ in range(periods - 1):
            if not self._node.running():
                break
            self.sim.sense()
            self._step(torque_nm)

    hold_safe = write             # the simulated robot's safe state is the damping alone

    def _step(self, torque_nm: np.ndarray) -> None:
        """One physics period with ``torque_nm`` from the state sensed last."""
        sim, plant = self.sim, self.sim.plant
        time_s, tick, stamp_ns = sim.time_s, plant.tick, plant.stamp_ns   # the state's
        push = sim.act(torque_nm)
        self._node.loop_stats.kernel(plant.step_seconds)           # MuJoCo's steps
        if sim.fall_time_s == time_s:
            self._node.get_logger().error(f'fall detected at t = {time_s:.3f} s')
        self._node.truth_out.publish(tick, stamp_ns, sim.trace.last_com, push)


class SimBridgeNode(DriverNode):
    def __init__(self) -> None:
        super().__init__('sim_bridge')
        node_cfg = self.node_config
        sim_cfg = declare_config(self, SimConfig)
        self._cfg = declare_config(self, BridgeConfig)
        self._peers = node_specs.peers(self._cfg.start_after)     # a bad name: an error now
        scenario = declare_config(self, ScenarioConfig, prefix='scenario.')
        robot = declare_config(self, RobotConfig, prefix='robot.')
        self.sim = ScenarioSim(urdf_path(node_cfg), sim_cfg, scenario, robot=robot)
        mode = self._mode = node_cfg.timing_mode
        self._lockstep_streams = node_cfg.lockstep_streams
        commander = self.safety_config.command_source
        period_s = sim_cfg.control_period_s
        self.operator = OperatorPublisher(self, scenario.command, period_s)
        # the ordinary ticks compiled (biped_ros.sim_compiled), where they can be: its
        # command slot is then where the timing finds the commands
        self.compiled_why = sim_compiled.unavailable(self)
        slot = None if self.compiled_why else paths_module().CommandSlot(
            list(self.sim.plant.actuated_names),
            command_source_name(self.safety_config.command_source,
                                self.safety_config.command_token))
        commands = self.commands if slot is None else SlotCommands(slot)
        timing = (Lockstep(self._cfg, commands, self.book, commander)
                  if mode == 'lockstep' else
                  Realtime(self._cfg, commands, self.book, commander, period_s,
                           self._say_headroom))
        self.truth_out = SimTruthPublisher(self, scenario, topics.stream_qos(
            mode, node_cfg.lockstep_streams), self._cfg.truth_every)
        self.attach(SimHardware(self, self.sim), period_s, timing,
                    topics.stream_qos(mode, self._lockstep_streams))
        self._loop = None
        if slot is not None:
            sim_compiled.CommandStream(self, slot, self.command_subscription)
            self._loop = sim_compiled.CompiledLoop(self, slot)
        else:
            self.get_logger().info(f'ordinary ticks in Python: {self.compiled_why}')
        self.clock_every = self._cfg.clock_every
        self.stop_on_fall = self._cfg.stop_on_fall
        self._command_graph = CommandGraph(self.safety.authority)
        self._pace = (RecorderPace(self, self._cfg.recorder_lag_s, self._cfg.recorder_timeout_s)
                      if mode == 'lockstep' and self._cfg.recorder_lag_s > 0.0 else None)
        self._spin = None
        self._joint_digest = hashlib.sha256()    # of every /joint_states payload, in order
        # each whole second (the nodes' statistics come at phases of their own: LoopStats)
        self._next_progress = PROGRESS_TICKS

    def command_accepted(self, stamp_ns: int, torque_nm: np.ndarray) -> None:
        self.book.answered(stamp_ns, self.sim.plant.time_s)
        self.commands.put('command', stamp_ns, torque_nm)

    # --- what the compiled loop leaves to Python (biped_ros.sim_compiled) ---------------------
    def state_published(self, stamp_ns: int) -> None:
        if self._loop is None:
            super().state_published(stamp_ns)
        else:                        # the compiled slot books the latency
            self._loop.slot.published(stamp_ns, time.monotonic_ns())

    def python_tick_at(self) -> int:
        """The next tick that is Python's: the scenario's (a push, the box) or a progress
        line's."""
        return min(self.sim.python_tick_at(self.sim.plant.tick), self._next_progress)

    def pace(self, spin, tick: int) -> None:
        """Lock-step: the recorder's pace, before the state of ``tick`` is published."""
        if self._pace is not None:
            self._pace.wait(spin, tick * self.sim.plant.period_ns)

    def log_fall(self, time_s: float) -> None:
        self.get_logger().error(f'fall detected at t = {time_s:.3f} s')

    def publish_com(self, ticks) -> None:
        """/sim/com of ``ticks`` (their trace rows), after the compiled tick stepped them."""
        trace, period_ns = self.sim.trace, self.sim.plant.period_ns
        for tick in ticks:
            self.truth_out.publish(tick, tick * period_ns, lambda k=tick: trace.com_at(k), None)

    def publish_truth_base(self) -> None:
        sim = self.sim
        self.truth_out.publish_base(sim.truth_base_values, sim.plant.tick)

    def digest(self, joint_states: bytes) -> None:
        """/joint_states payloads published (in order) into the run's digest."""
        self._joint_digest.update(joint_states)

    def _say_headroom(self, headroom: Headroom) -> None:
        """Before the robot walks on the wall clock: whether this computer has the margin."""
        text = headroom.text()
        if headroom.margin > 0.0:
            self.get_logger().info(text)
        else:
            self.get_logger().warning(text)
        print(f'{HEADROOM_PREFIX} {text}', flush=True)

    # --- the driver loop's hooks (biped_ros.driver_node) ------------------------------------
    def sense_and_publish(self) -> SensorFrame:
        self.pace(self._spin, self.sim.plant.tick)   # before the tick's clock starts
        return super().sense_and_publish()

    def publish_state(self, frame: SensorFrame) -> None:
        clock = self.sim.plant.tick % self._cfg.clock_every == 0
        sim = self.sim
        self.truth_out.publish_base(sim.truth_base_values, sim.plant.tick)   # first: a relay
        self._joint_digest.update(self.state_out.publish(frame, self.effort_nm, clock))

    def before_start(self, spin) -> None:
        self._spin = spin
        self.wait_for_peers(spin)
        if self._truth_read_live():
            self.truth_out.base_every = 1

    def running(self) -> bool:
        sim = self.sim
        return not (sim.done or (sim.fell and self._cfg.stop_on_fall))

    def publishing(self) -> bool:
        return not self.sim.done

    def after_tick(self) -> None:
        if self.sim.plant.tick >= self._next_progress:
            self._next_progress += PROGRESS_TICKS
            in_slack(self, self._progress(self.sim.plant.time_s))

    def _progress(self, time_s: float):
        def progress() -> None:
            self._check_command_publishers()
            print(f'{PROGRESS_PREFIX} {time_s:.3f}', flush=True)
        return progress

    def wait_for_peers(self, spin) -> None:
        """A commander (a publisher of /joint_commands), and every node of ``start_after``
        attached: its topics (biped_ros.node_specs) in the graph, and each of this driver's
        topics it reads matched: a sample sent before that is lost to it, and lock-step
        would start on a hole. The driver knows the nodes by name only."""
        own = {p.topic_name: p for p in self.publishers}
        needs = [graph.at_least(f'{names.JOINT_COMMANDS} (publishers)',
                                lambda: self.count_publishers(names.JOINT_COMMANDS), 1),
                 graph.peers_attached(self, self._peers, own)]
        graph.wait_for(spin, needs, self._cfg.peer_timeout_s, self._cfg.discovery_settle_s,
                       'peers (start_after: ' + ', '.join(self._cfg.start_after) + ')')

    def _truth_read_live(self) -> bool:
        """/sim/odom read as a state (the state estimator as a ground-truth relay,
        sensing.ground_truth): then every tick. Its other readers (the recorder, robot_tf,
        a viewer) take it every ``truth_every`` ticks: off the control path."""
        return any(i.node_name == names.ESTIMATOR_NODE
                   for i in self.get_subscriptions_info_by_topic(names.SIM_ODOM))

    def run(self, spin, spin_until=None) -> dict[str, Any]:
        """The scenario, tick by tick (DriverNode's loop, its ordinary ticks compiled where
        they can be: biped_ros.sim_compiled); the run's result."""
        if self._loop is not None:
            return self._result(self._loop.run(spin, spin_until))
        return self._result(super().run(spin, spin_until))

    def _check_command_publishers(self) -> None:
        """A second publisher on /joint_commands is reported (its commands are rejected);
        two endpoints named as the commander hold the robot safe."""
        infos = self.get_publishers_info_by_topic(names.JOINT_COMMANDS)
        graph = self._command_graph
        for node in graph.new_foreign({i.node_name for i in infos}):
            self.report_error(f'second publisher on /joint_commands: node {node!r} (only '
                              f'{graph.authority.source!r} is accepted)')
        claim = graph.claimants(sum(i.node_name == graph.authority.source for i in infos))
        if claim:
            self.report_error(claim)

    def _result(self, wall_s: float) -> dict[str, Any]:
        result = self.sim.result(None)     # the planner's touchdowns are the bag's
        authority = self.safety.authority
        extra = {'timing': self.book.summary(self._mode, wall_s, result.trace.ticks,
                                             self.period_s, self._cfg.missed_limit),
                 'joint_states_sha256': self._joint_digest.hexdigest(),
                 'safety': {'events': self.safety_log,
                            'safe_at_end': self.safety.supervisor.safe,
                            'rejected_commands': dict(authority.rejected),
                            'foreign_publishers': sorted(self._command_graph.foreign)},
                 'recorder_pace': None if self._pace is None else self._pace.summary(),
                 'ordinary_ticks': 'compiled' if self._loop is not None else
                 f'python ({self.compiled_why})'}
        summary = {**summarize(result), **extra}
        # the result first on stdout: whoever started the run has it even when the disk is
        # full; then the files (the trace is what a report without a bag is drawn from)
        print(f'{RESULT_PREFIX} {json.dumps(summary)}', flush=True)
        if self._cfg.result_path:
            try:
                return write_run(Path(self._cfg.result_path), result, extra)
            except OSError as exc:
                self.get_logger().error(f'the run\'s result not written to '
                                        f'{self._cfg.result_path}: {exc.strerror}')
        return summary


def spin_bridge(nodes: list) -> None:
    """Run the scenario with the bridge in ``nodes`` (alone, or composed with the others:
    biped_ros.container), spinning every node of the process while it waits."""
    # the take executor even alone: its spin_until wakes once per real-time tick; the
    # planner's callbacks last in each pass (the command first: it is on the clock)
    executor = TakeExecutor()
    for n in sorted(nodes, key=lambda n: n.get_name() == 'foot_placement_planner'):
        executor.add_node(n)
    node = next(n for n in nodes if isinstance(n, SimBridgeNode))
    report = node.run(lambda timeout_s: executor.spin_once(timeout_sec=timeout_s),
                      executor.spin_until)
    node.state_out.flush()
    node.truth_out.flush()
    node.get_logger().info(
        f'done: {report["sim_time_s"]:.1f} s simulated, fell={report["fell"]}, real-time '
        f'factor '
        f'{report["timing"]["real_time_factor"]:.2f}')


def main(args: list[str] | None = None) -> int:
    return run_node('sim_bridge', SimBridgeNode, spin_bridge, args)


if __name__ == '__main__':
    raise SystemExit(main())
