"""The simulator bridge's loop with its ordinary ticks compiled (biped_native._sim
SimDriverTick; ``message_path: compiled``).

The loop is DriverNode.run's (biped_ros.driver_node), and a tick is Python's exactly as there
whenever it is not an ordinary one; an ordinary tick (a command there, no safe mode, no push,
no rising box, no statistics or progress line due) is one call: the newest command applied
for the periods due, the trace's rows, the next state sensed, encoded and published, its
latency clock started. /joint_commands come to a compiled slot (biped_native._paths
CommandSlot) through a compiled stream the executor drains (:class:`CommandStream`): Python
sees only what it must explain (a refused command, a new publisher). What the call leaves to
Python it says in bits: the truth's topics due (/sim/com, /sim/odom), a fall.

Python's tick is the specification: a lock-step run is the same run, bit for bit, either way
(test_dds.py). Where the compiled tick cannot run a scenario's ordinary ticks (the joint
a sensing or actuation delay, an operator on /cmd_vel: ScenarioSim.compiled_tick_ready),
the bridge runs Python's loop and says why.
"""
from __future__ import annotations

import time

import numpy as np

from biped_core.errors import ConfigError
from biped_core.sensors import SensorFrame
from biped_core.side import Side

from .bridge_timing import Lockstep, Realtime, SlotCommands, Spin, SpinUntil
from .driver_node import DriverNode
from .sources import rcl_module


def unavailable(node: DriverNode) -> str:
    """'' when the bridge's ordinary ticks can be compiled, else why not. ``node``: the
    simulator bridge (biped_ros.sim_bridge.SimBridgeNode, which imports this module)."""
    if not node.compiled:
        return 'message_path: python'
    try:
        rcl_module()
    except ConfigError as exc:
        return str(exc)
    if node.operator.schedule.active:
        return 'an operator on /cmd_vel (command.*)'
    kind = type(node)
    if kind.subscribe_commands is not DriverNode.subscribe_commands or \
            kind.make_state_publisher is not DriverNode.make_state_publisher:
        return 'its own command intake or sensor topics'
    return node.sim.compiled_tick_ready


class CommandStream:
    """/joint_commands into the compiled slot, as a stream of the executor's compiled loop
    (biped_ros.executor.TakeExecutor: ``biped_stream``). The first message and any of
    another publisher come here (STREAM_SOURCE): the driver's intake reads it as always
    (CommandIntake: the authority, the reports); a valid command makes its publisher the
    stream's source and goes to the slot. A command the slot refuses (STREAM_REFUSED) is
    read by the intake too, which says why."""

    def __init__(self, node: DriverNode, slot, subscription) -> None:
        self._node = node
        self.slot = slot
        self._rcl = rcl = rcl_module()
        put, address = slot.sink
        self._stream = rcl.Stream(put, address, 0, 1)     # put status 1: never (no frames)
        subscription.biped_stream = (self, 0)

    def stream(self, index: int):
        return self._stream

    def on_event(self, index: int, event: int) -> None:
        stream, rcl = self._stream, self._rcl
        if event == rcl.STREAM_REFUSED:
            data = stream.data
            if self._node.intake.read(data) is not None:
                self._node.report_error(
                    f'the compiled command slot refused a command (status {stream.status}) '
                    'that the reference accepts: a bug, please report it')
        elif event == rcl.STREAM_SOURCE:
            data = stream.data
            if self._node.intake.read(data) is not None:
                stream.set_source(stream.gid)
                self.slot.put(data)

    def after_take(self) -> None:
        """(the slot is read at each tick)"""


class CompiledLoop:
    """DriverNode.run for the simulator bridge with the ordinary ticks compiled."""

    def __init__(self, node: DriverNode, slot) -> None:
        self._node = node
        self.slot = slot
        self.commands = SlotCommands(slot)
        self.tick = None
        self._truth = np.zeros(0)

    def _build(self) -> None:
        """The compiled tick, once the bridge knows what it publishes (before_start)."""
        from biped_sim.plant import compiled_sim
        node, sim = self._node, self._node.sim
        m = compiled_sim()
        period, reader = sim.plant.period
        imu, noise = sim.sensors.imu, sim.noise
        state_out = node.state_out
        peek, published, slot = self.slot.functions
        encode, encoder = state_out.native.encode_function
        publish, outbox = state_out.outbox.publish_function
        self._truth = np.zeros(reader.size)
        self._m = m
        self.tick = m.SimDriverTick(
            period, reader, sim.sensors.resolution_rad, imu.enabled, imu.hold_ticks,
            imu.state, imu.constants, imu.held_values, imu.counters, imu.draws,
            noise.enabled, *noise.stds, noise.draws, noise.counters, self._truth,
            node.effort_nm, node.actuated_index.tolist(), [peek, published, encode, publish],
            [slot, encoder, outbox], round(node.period_s * 1e9),
            node.safety.watchdog.timeout_ns, isinstance(node.timing, Realtime),
            node.clock_every, node.truth_out.every, node.truth_out.base_every,
            node.stop_on_fall, state_out.clock_flag)
        node.loop_stats.attach(self.tick)

    def _sync(self) -> None:
        """Before a Python tick: what the compiled intake and tick did, where Python's
        tick reads it (the watchdog's feed, the last command's times, the digest)."""
        node, slot = self._node, self.slot
        if slot.count:
            realtime = isinstance(node.timing, Realtime)
            node.safety.feed(slot.received_ns if realtime else slot.stamp_ns)
            node.book.last_command_wall_s = slot.received_ns / 1e9
            node.book.last_command_sim_s = slot.stamp_ns / 1e9
        if self.tick is not None:
            node.digest(self.tick.take_digest())

    def frame(self) -> SensorFrame:
        """The state the compiled tick sensed last, as Python's tick reads it."""
        v = np.array(self.tick.frame)
        n = len(self._node.hardware.joint_names)
        feet = self._node.sim.plant.feet
        forces = {side: v[10 + 2 * n + 3 * k:13 + 2 * n + 3 * k] for k, side in enumerate(feet)}
        return SensorFrame(self._node.sim.plant.stamp_ns, v[0:4], v[4:7], v[7:10],
                           v[10:10 + n], v[10 + n:10 + 2 * n],
                           {s: forces[s] for s in Side})

    def finish(self) -> None:
        """After the loop: the latencies and the digest the compiled parts kept."""
        self._sync()
        self._node.book.latencies_s.extend(self.slot.take_latencies())

    def run(self, spin: Spin, spin_until: SpinUntil | None) -> float:
        """DriverNode.run (its loop and its Python tick), the ordinary ticks compiled;
        returns the loop's wall time [s]."""
        node = self._node
        timing = node.timing
        if isinstance(timing, Realtime):
            timing.spin_until = spin_until
        lockstep = isinstance(timing, Lockstep)
        node.before_start(spin)
        self._build()
        fast, sim, safety = self.tick, node.sim, node.safety
        plant, index = sim.plant, node.actuated_index
        not_ordinary = self._m.TICK_NOT_ORDINARY
        fell, com, base = self._m.TICK_FELL, self._m.TICK_COM, self._m.TICK_BASE
        start = time.perf_counter()
        frame = node.sense_and_publish()
        python_at = node.python_tick_at()
        frame_stale = False
        while node.running():
            due = timing.due(spin, plant.stamp_ns, safety.supervisor.safe)
            result = not_ordinary
            if due.fresh or not (lockstep or due.warm):      # else no command: Python's
                tick = plant.tick
                node.pace(spin, tick + due.periods)
                result = fast.run(tick, due.now_ns, due.periods, python_at, sim.truth_values)
            if result != not_ordinary:
                if sim.after_compiled(fast.ticks_done, self._truth, fast.fall_tick) and \
                        result & fell:
                    node.log_fall(sim.fall_time_s)
                if result & com:
                    node.publish_com(fast.take_com_ticks())
                if result & base:
                    node.publish_truth_base()
                frame_stale = True
                continue
            # Python's tick (DriverNode.run's)
            self._sync()
            if frame_stale:
                frame, frame_stale = self.frame(), False
            answer = timing.answer_for(due)
            decision = safety.decide(answer.now_ns, answer.command_nm,
                                     frame.joint_velocity_radps[index], answer.missing)
            node.report_safety(decision, frame.time_s)
            node.effort_nm[index] = decision.torque_nm
            work = time.perf_counter()
            if decision.safe:
                node.hardware.hold_safe(decision.torque_nm, answer.periods)
            else:
                node.hardware.write(decision.torque_nm, answer.periods)
            if node.publishing():
                frame = node.sense_and_publish()
            node.loop_stats.tick(time.perf_counter() - work)
            node.after_tick()
            fast.blocked = safety.supervisor.safe or bool(safety.authority.impostor)
            python_at = node.python_tick_at()
        self.finish()
        return time.perf_counter() - start
