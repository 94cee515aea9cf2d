"""A robot driver of this stack: one node around a small hardware boundary (docs/driver.md).

    Hardware: what a robot, the simulator or a test plant implements
        joint_names, actuated_names    every joint (model order), the actuated ones
        effort_limit_nm                the actuated joints' limits (the safe command's clip)
        read() -> SensorFrame          this tick's IMU, encoders and contacts, stamped alike
        write(torque_nm, periods)      the actuated joints' torques from now on; a simulator
                                       steps ``periods`` control periods with them
        hold_safe(torque_nm, periods)  the same, in the safe state (joint damping); a robot
                                       adds what its safe state needs (brakes, a drive's own
                                       damping)

:class:`DriverNode` owns the rest, written once for every driver: the sensor topics
(driver_io.StatePublisher), /joint_commands (driver_io.CommandIntake: K1-K4), the safety
(biped_core.safety.DriverSafety: whom to obey, the watchdog, the safe command) and what it
says about it, the loop statistics, and the loop:

    state = read(); publish(state)
    until the run is over:
        answer = timing.answer(...)         (biped_ros.bridge_timing: the command for the
                                             state, the driver clock, the periods due)
        decision = safety.decide(answer)
        write(decision) or hold_safe(decision)
        state = read(); publish(state)

A driver subclasses it, attaches its hardware and timing (:meth:`DriverNode.attach`) and may
add to the hooks (:meth:`before_start`, :meth:`publish_state`, :meth:`after_tick`,
:meth:`running`, :meth:`command_accepted`, :meth:`make_state_publisher`,
:meth:`subscribe_commands`). The driver knows nothing of the planner or the
recorder.
"""
from __future__ import annotations

import time
from typing import Any, Protocol

import numpy as np
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState

from biped_core.config import DriverSafetyConfig
from biped_core.safety import DriverOutput, DriverSafety
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_core.sync import StampSync, TimingPolicy
from biped_wire import names

from . import topics
from .bridge_timing import LatencyBook, Lockstep, Realtime, Spin, SpinUntil
from .diagnostics import LoopStats
from .driver_io import CommandIntake, StatePublisher
from .node_config import MessagePathConfig, NodeConfig
from .node_tools import StackNode
from .params import declare_config


class Hardware(Protocol):
    """The robot behind a driver (module docstring)."""

    joint_names: tuple[str, ...]
    actuated_names: tuple[str, ...]
    sole_frames: dict[Side, str]          # each foot's force sensor frame (the robot file's)
    effort_limit_nm: np.ndarray

    def read(self) -> SensorFrame: ...

    def write(self, torque_nm: np.ndarray, periods: int = 1) -> None: ...

    def hold_safe(self, torque_nm: np.ndarray, periods: int = 1) -> None: ...


class DriverNode(StackNode):
    """The driver loop and everything around it but the hardware (module docstring)."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.node_config = declare_config(self, NodeConfig)
        self.stats_path = self.node_config.stats_path
        self.realtime = self.node_config.realtime
        self.safety_config = declare_config(self, DriverSafetyConfig)
        self.compiled = declare_config(self, MessagePathConfig).message_path == 'compiled'
        self.book = LatencyBook()
        self.commands = StampSync(TimingPolicy(self.node_config.timing_mode), ('command',))
        self.safety_log: list[dict[str, Any]] = []
        self._last_error_s = 0.0                 # report_error's throttle
        self.timing: Lockstep | Realtime | None = None
        self.state_out: StatePublisher | None = None

    def attach(self, hardware: Hardware, period_s: float | None,
               timing: Lockstep | Realtime | None, state_qos: QoSProfile | None = None,
               publish_state: bool = True) -> None:
        """The driver around ``hardware``: its safety, its command subscription and (with
        ``publish_state``) its sensor topics; ``timing`` paces :meth:`run`. A driver that
        ticks on another loop's events (the ros2_control adapter: ``period_s`` and
        ``timing`` None, no state published) needs only the hardware's write and
        hold_safe."""
        self.hardware = hardware
        self.period_s = period_s
        self.timing = timing
        self.safety = DriverSafety(self.safety_config, hardware.effort_limit_nm)
        self.actuated_index = np.array([hardware.joint_names.index(n)
                                        for n in hardware.actuated_names])
        self.effort_nm = np.zeros(len(hardware.joint_names))
        self.loop_stats = LoopStats(self, self.get_name(), **(
            {} if period_s is None else {'deadline_s': period_s}))
        self.intake = CommandIntake(self.safety.authority, hardware.actuated_names,
                                    self.report_error, self.compiled)
        if publish_state:
            self.state_out = self.make_state_publisher(hardware.joint_names, state_qos)
        self.subscribe_commands()

    def make_state_publisher(self, joint_names: tuple[str, ...],
                             qos: QoSProfile | None) -> StatePublisher:
        """The sensor topics (hook: a driver that publishes other names or QoS)."""
        return StatePublisher(self, joint_names, self.hardware.sole_frames,
                              self.node_config.timing_mode, qos=qos, compiled=self.compiled)

    def subscribe_commands(self) -> None:
        """/joint_commands (hook: a driver that takes its commands otherwise)."""
        self.command_subscription = self.create_subscription(
            JointState, names.JOINT_COMMANDS, self._on_command,
            topics.command_subscription_qos(), raw=True)

    def realtime_timing(self, commander: str, **config: Any) -> Realtime:
        """The wall-clock timing of a robot: no lock-step warm-up (``config``: BridgeConfig
        fields)."""
        from .node_config import BridgeConfig
        return Realtime(BridgeConfig(**{'realtime_warmup_s': 0.0, **config}), self.commands,
                        self.book, commander, self.period_s)

    # --- the clock and the commands -----------------------------------------------------------
    def clock_ns(self, stamp_ns: int) -> int:
        """The driver clock when a command of ``stamp_ns`` arrives (the watchdog's)."""
        return time.monotonic_ns() if self.timing is None else self.timing.clock_ns(stamp_ns)

    def _on_command(self, data: bytes) -> None:
        got = self.intake.read(data)
        if got is None:
            return
        stamp_ns, torque = got
        self.safety.feed(self.clock_ns(stamp_ns))
        self.command_accepted(stamp_ns, torque)

    def command_accepted(self, stamp_ns: int, torque_nm: np.ndarray) -> None:
        """A valid command (hook): the timing takes it."""
        self.book.answered(stamp_ns, stamp_ns / 1e9)
        self.commands.put('command', stamp_ns, torque_nm)

    # --- the loop -------------------------------------------------------------------------------
    def run(self, spin: Spin, spin_until: SpinUntil | None = None) -> float:
        """The loop (module docstring) until :meth:`running` is false; returns its wall time
        [s]. ``spin(timeout_s)`` serves the process's nodes while the driver waits;
        ``spin_until(deadline_s)`` serves them and sleeps to a wall-clock deadline in one
        wake-up (biped_ros.executor)."""
        if isinstance(self.timing, Realtime):
            self.timing.spin_until = spin_until
        self.before_start(spin)
        hardware, safety, index = self.hardware, self.safety, self.actuated_index
        start = time.perf_counter()
        frame = self.sense_and_publish()
        while self.running():
            answer = self.timing.answer(spin, frame.stamp_ns, safety.supervisor.safe)
            decision = safety.decide(answer.now_ns, answer.command_nm,
                                     frame.joint_velocity_radps[index], answer.missing)
            self.report_safety(decision, frame.time_s)
            self.effort_nm[index] = decision.torque_nm
            self.book.forget_before(frame.stamp_ns)
            work = time.perf_counter()
            if decision.safe:
                hardware.hold_safe(decision.torque_nm, answer.periods)
            else:
                hardware.write(decision.torque_nm, answer.periods)
            if self.publishing():
                frame = self.sense_and_publish()   # its consumers start on it now
            self.loop_stats.tick(time.perf_counter() - work)   # the driver's own work
            self.after_tick()
        return time.perf_counter() - start

    def sense_and_publish(self) -> SensorFrame:
        frame = self.hardware.read()
        self.state_published(frame.stamp_ns)
        self.publish_state(frame)
        return frame

    def state_published(self, stamp_ns: int) -> None:
        """The state of ``stamp_ns`` is being published now (its command's latency clock)."""
        self.book.published(stamp_ns)

    # --- hooks ----------------------------------------------------------------------------------
    def before_start(self, spin: Spin) -> None:
        """Before the first state (e.g. wait for the consumers)."""

    def publish_state(self, frame: SensorFrame) -> None:
        self.state_out.publish(frame, self.effort_nm)

    def running(self) -> bool:
        """Whether the loop goes on (a robot: until shutdown)."""
        return True

    def publishing(self) -> bool:
        """Whether the state after a write is read and published."""
        return self.running()

    def after_tick(self) -> None:
        """After each tick's work (e.g. progress)."""

    # --- what the driver says -----------------------------------------------------------------
    def report_safety(self, decision: DriverOutput, time_s: float) -> None:
        """Safe mode entered (ERROR, with the time since the last command) or left (INFO),
        each in :attr:`safety_log`."""
        if decision.entered:
            since_ms = (time.perf_counter() - self.book.last_command_wall_s) * 1e3
            self.safety_log.append({
                'time_s': time_s, 'entered': True, 'cause': decision.cause,
                'ms_since_last_command': since_ms,                       # wall clock
                'sim_ms_since_last_command': (time_s - self.book.last_command_sim_s) * 1e3})
            self.report_error(f'safe mode (joint damping) at t = {time_s:.3f} s, '
                              f'{since_ms:.1f} ms after the last command: {decision.cause}')
        elif decision.left:
            self.safety_log.append({'time_s': time_s, 'entered': False,
                                    'cause': 'commands resumed'})
            self.get_logger().info(f'safe mode left at t = {time_s:.3f} s')
            self.loop_stats.publish({'safe_mode': 'False'})

    def report_error(self, text: str) -> None:
        """An ERROR in the log and /diagnostics; a rejected command at most once a second."""
        now = time.monotonic()
        if now - self._last_error_s < 1.0 and \
                text.startswith('rejected command'):
            return
        self._last_error_s = now
        self.get_logger().error(text)
        self.loop_stats.fault(text)
