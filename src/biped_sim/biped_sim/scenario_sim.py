"""The simulated robot in a scenario: what the core runner and the simulator bridge node share.

One tick of the plant side, in this order:
    frame = sim.sense()       terrain updated (the box may rise), the sensors read (the
                              scenario's joint noise, the IMU and encoder models of
                              biped_sim.sensing), delivered ``delay.sensing_ms`` late
    ...                       the estimator and controller answer (in-process, or over DDS)
    sim.act(torque_nm)        the push of this tick, one physics period with the torque of
                              ``delay.actuation_ms`` ago, the trace, the fall check (on the
                              true state at the start of the tick)
Time is the simulator's own (integer nanosecond stamps). Nothing the simulator knows beyond
the sensor frame (the true base state, terrain, pushes, the true CoM) reaches the
controller: reports read it from the trace, the bridge publishes it under /sim/.
"""
from __future__ import annotations

import dataclasses
from collections import deque
from pathlib import Path

import numpy as np

from biped_core.errors import BipedError, ConfigError
from biped_core.robot import RobotConfig
from biped_core.sensors import SensorFrame
from biped_core.state import RobotState

from .config import SimConfig
from .disturbance import PushSchedule, SensorNoise, TerrainSchedule, has_fallen, obstacles
from .plant import BASE_VALUES, MujocoSim
from .scenario import ScenarioConfig
from .sensing import Sensors
from .trace import RunResult, Touchdown, Trace


def delay_ticks(name: str, delay_ms: float, control_period_s: float) -> int:
    ticks = delay_ms / (control_period_s * 1e3)
    if abs(ticks - round(ticks)) > 1e-6:
        raise ConfigError(f'{name} = {delay_ms:g} ms is not a whole number of control periods '
                          f'({control_period_s * 1e3:g} ms)')
    return round(ticks)


def with_friction(config: SimConfig, scale: float) -> SimConfig:
    contact = config.contact
    return dataclasses.replace(config, contact=dataclasses.replace(
        contact, friction=contact.friction * scale,
        torsional_friction_m=contact.torsional_friction_m * scale))


class ScenarioSim:
    def __init__(self, urdf_path: Path, config: SimConfig, scenario: ScenarioConfig,
                 record_trace: bool = True, robot: RobotConfig | None = None) -> None:
        """``robot``: the names of the URDF's legs and feet (the paper's robot by default)."""
        self.scenario = scenario
        period = config.control_period_s
        self.plant = MujocoSim(urdf_path, with_friction(config, scenario.friction_scale),
                               obstacles(scenario.terrain), robot)
        self.noise = SensorNoise(scenario.noise, scenario.seed, self.plant.joint_names)
        self.sensors = Sensors(config.imu, config.encoder, period, scenario.seed,
                               len(self.plant.joint_names))
        sensing = delay_ticks('delay.sensing_ms', scenario.delay.sensing_ms, period)
        actuation = delay_ticks('delay.actuation_ms', scenario.delay.actuation_ms, period)
        self._frames: deque[SensorFrame] = deque(maxlen=sensing + 1)
        n = len(self.plant.actuated_names)
        self._torques: deque[np.ndarray] = deque([np.zeros(n)] * actuation,
                                                 maxlen=actuation + 1)
        self.pushes = PushSchedule(scenario.push, config.control_period_s)
        self.terrain = TerrainSchedule(scenario.terrain)
        self.n_ticks = round(scenario.duration_s / config.control_period_s)
        # without a trace (a soak), memory stays flat; the preallocated one grows by design
        self.trace = Trace(self.n_ticks if record_trace else 0)
        self._record = record_trace
        self.plant.set_fall(scenario.fall_base_height_m, scenario.fall_tilt_rad)
        if record_trace:
            self.plant.record_into(self.trace.truth_columns())
        self._truth: RobotState | None = None
        self._truth_values = np.zeros(0)       # its values, as the compiled period reads them
        self._truth_stamp_ns = 0
        self.fell = False
        self.fall_time_s: float | None = None

    @property
    def done(self) -> bool:
        """The scenario's duration has been simulated."""
        return self.plant.tick >= self.n_ticks

    @property
    def truth(self) -> RobotState:
        """The ground-truth state of this tick (sensed last)."""
        if self._truth is None:
            if not self._truth_values.size:
                raise BipedError('ScenarioSim.truth before the first sense()')
            # a copy: the values may be a buffer the compiled tick writes again
            self._truth = self.plant.state_of(self._truth_values.copy(), self._truth_stamp_ns)
        return self._truth

    @property
    def truth_values(self) -> np.ndarray:
        """The true state sensed last, as values (MujocoSim.observe_values's layout)."""
        return self._truth_values

    def truth_base_values(self) -> tuple[np.ndarray, int]:
        """The true floating base sensed last, without building the state: position (world),
        orientation (x, y, z, w), linear and angular velocity (body), 13 values (a view), and
        its stamp [ns]."""
        if not self._truth_values.size:
            raise BipedError('ScenarioSim.truth_base_values before the first sense()')
        return self._truth_values[:BASE_VALUES], self._truth_stamp_ns

    @property
    def time_s(self) -> float:
        """The time of the state sensed last [s] (the truth's, without building it)."""
        return self._truth_stamp_ns / 1e9

    def sense(self) -> SensorFrame:
        """What the robot's sensors deliver this tick (stamped with this tick): the true
        state read, the terrain updated, the noise, IMU and encoder models applied, compiled
        (:meth:`sense_reference`'s values to the bit)."""
        plant = self.plant
        values = self._truth_values = plant.observe_values()
        self._truth, self._truth_stamp_ns = None, plant.stamp_ns
        if self.terrain.waiting(self.time_s):
            self.terrain.update(plant, self.truth)
        measured = self.noise.measure_values(values, len(plant.joint_names))
        return self._deliver(self.sensors.read_values(self._truth_stamp_ns, measured,
                                                      plant.feet))

    @property
    def compiled_tick_ready(self) -> str:
        """'' when the bridge's compiled tick (biped_native._sim.SimDriverTick) can run this
        scenario's ordinary ticks, else why not (what only the Python tick does)."""
        if self._frames.maxlen != 1 or self._torques.maxlen != 1:
            return 'a sensing or actuation delay'
        if not self._record:
            return 'no trace'
        return ''

    def python_tick_at(self, tick: int) -> int:
        """From ``tick`` on, the first tick whose period or sensing is the Python tick's: a
        push acts (PushSchedule.force_at counts it), the box may rise (TerrainSchedule), the
        run ends."""
        at = self.n_ticks
        start, end = self.pushes.ticks_range
        if tick < end:
            at = min(at, start)
        terrain = self.terrain.first_tick(self.plant.period_ns)
        if terrain is not None:
            at = min(at, terrain)
        return at

    def after_compiled(self, ticks: int, truth_values: np.ndarray, fall_tick: int) -> bool:
        """After the compiled tick stepped ``ticks`` periods and sensed the state now in
        ``truth_values`` (``fall_tick`` >= 0: the tick whose state fell): the plant's tick,
        the trace's rows, the truth and the fall, as act and sense leave them. True when the
        fall is new."""
        self.plant.advance(ticks)
        if self._record:
            self.trace.ticks += ticks
        self._truth_values, self._truth = truth_values, None
        self._truth_stamp_ns = self.plant.stamp_ns
        if fall_tick >= 0 and not self.fell:
            self.fell, self.fall_time_s = True, fall_tick * self.plant.period_ns / 1e9
            return True
        return False

    def sense_reference(self) -> SensorFrame:
        """:meth:`sense` with the state, the noise and the sensors in Python (the
        specification of the compiled sensing)."""
        truth = self.plant.observe_reference()
        self.terrain.update(self.plant, truth)
        self._truth, self._truth_stamp_ns = truth, truth.stamp_ns
        self._truth_values = np.concatenate([
            truth.base_position_world, truth.base_quat_xyzw, truth.base_linear_velocity_body,
            truth.base_angular_velocity_body, truth.joint_position_rad,
            truth.joint_velocity_radps, *(truth.foot_force_sole[s] for s in self.plant.feet)])
        frame = self.sensors.read(self.noise.measure(truth),
                                  self.plant.imu_linear_acceleration_body())
        return self._deliver(frame)

    def _deliver(self, frame: SensorFrame) -> SensorFrame:
        """The frame of ``delay.sensing_ms`` ago, stamped with this tick."""
        self._frames.append(frame)
        delivered = self._frames[0]
        if delivered is not frame:
            delivered = dataclasses.replace(delivered, stamp_ns=frame.stamp_ns)
        return delivered

    def true_base(self, frame: SensorFrame) -> RobotState:
        """The comparison state (``sensing.ground_truth``): the true floating base of this
        tick with the frame's joints and contact forces."""
        t = self.truth
        return RobotState(frame.stamp_ns, t.base_position_world, t.base_quat_xyzw,
                          t.base_linear_velocity_body, t.base_angular_velocity_body,
                          frame.joint_position_rad, frame.joint_velocity_radps,
                          frame.foot_force_sole)

    def act(self, torque_nm: np.ndarray) -> np.ndarray | None:
        """Send the torque; apply the one sent ``delay.actuation_ms`` ago for one control
        period. Returns the push force applied during it (world frame [N]) or None."""
        push, applied = self._period_inputs(torque_nm)
        time_s = self.time_s
        self.plant.step(applied, push)
        # the trace's row and the fall check (Trace.record_truth, has_fallen), compiled
        trace = self.trace
        fallen = self.plant.finish(trace.ticks if self._record else -1, time_s,
                                   self._truth_values)
        if self._record:
            trace.ticks += 1
        if fallen and not self.fell:
            self.fell, self.fall_time_s = True, time_s
        return push

    def _period_inputs(self, torque_nm: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """(this tick's push, the torque sent ``delay.actuation_ms`` ago) for the period
        after the state sensed last; ``torque_nm`` joins the delay line."""
        if not self._truth_values.size:
            raise BipedError('ScenarioSim.act before the first sense()')
        self._torques.append(np.asarray(torque_nm, dtype=float))
        return self.pushes.force_at(self.plant.tick), self._torques[0]

    def act_reference(self, torque_nm: np.ndarray) -> np.ndarray | None:
        """:meth:`act` in Python (MujocoSim.step_reference, Trace.record_truth, has_fallen):
        the specification of the compiled period."""
        push, applied = self._period_inputs(torque_nm)
        truth = self.truth
        self.plant.step_reference(applied, push)
        if self._record:
            self.trace.record_truth(truth, self.plant, applied)
        if not self.fell and has_fallen(truth, self.scenario):
            self.fell, self.fall_time_s = True, truth.time_s
        return push

    def result(self, touchdowns: list[Touchdown] | None, fault: str | None = None) -> RunResult:
        return RunResult(self.scenario, self.plant.time_s, self.fell, self.fall_time_s,
                         touchdowns, self.pushes.applied(), self.trace, fault)
