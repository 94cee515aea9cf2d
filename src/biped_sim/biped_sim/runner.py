"""The core runner: the scenario simulator, the state estimator and the walking stack in one
process, no ROS.

    while the scenario runs:
        frame = sim.sense()               (biped_sim.scenario_sim: what the sensors read)
        state = estimator.update(frame)   (biped_core.estimator; or the true base, for
                                           comparison: ``sensing.ground_truth``)
        planner.command(scenario command)  (an operator's /cmd_vel; biped_sim.command)
        cycle = stack.cycle(state)        (biped_core.stack: the one control cycle)
        sim.act(cycle.command.torque_nm)
An invalid estimate, or a fault of the controller or planner (an error, or the guard
entering safe mode), ends the run and is reported; a fall ends it too. The DDS graph runs
the same cycle across processes (the estimator a node of its own), so a lock-step DDS run
equals this one bit for bit (test_dds.py).

``message_path``: ``compiled`` (the default) runs the cycle on the nodes' compiled message
paths (biped_sim.paths_cycle: the estimator, the planner and the controller each one
compiled call, as in the DDS graph); ``python`` runs biped_core's stack and estimator (the
reference, with whatever backends the configuration names; ``on_cycle`` needs it). The two
are equal bit for bit (test_core_paths.py).
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

from biped_core.config import EstimatorConfig, WalkingConfig
from biped_core.errors import BipedError, ConfigError
from biped_core.estimator import StateEstimator
from biped_core.model import RobotModel
from biped_core.robot import RobotConfig
from biped_core.side import Side
from biped_core.stack import Cycle, WalkingStack
from biped_core.state import RobotState

from .command import CommandSchedule
from .config import SimConfig
from .paths_cycle import PathsCycle
from .scenario import ScenarioConfig
from .scenario_sim import ScenarioSim
from .trace import RunResult, Touchdown

PROGRESS_EVERY_TICKS = 1000
MESSAGE_PATHS = ('compiled', 'python')


class CoreLoop:
    def __init__(self, urdf_path: Path, sim: SimConfig, walking: WalkingConfig,
                 scenario: ScenarioConfig, record_trace: bool = True,
                 estimator: EstimatorConfig | None = EstimatorConfig(),
                 robot: RobotConfig | None = None, message_path: str = 'compiled') -> None:
        """``estimator``: the filter's configuration, or None to give the stack the
        simulator's true floating base (``sensing.ground_truth``). The stack's model carries
        the scenario's ``model_error``; the simulated robot does not. ``robot``: the names
        of the URDF's legs and feet (biped_core.robot; the paper's robot by default).
        ``message_path``: compiled (every backend must be) or python (module docstring)."""
        if message_path not in MESSAGE_PATHS:
            raise ConfigError(f'message_path {message_path!r}: one of {", ".join(MESSAGE_PATHS)}')
        self.scenario = scenario
        self.sim = ScenarioSim(urdf_path, sim, scenario, record_trace, robot)
        model = RobotModel(urdf_path, scenario.model_error, robot)
        self.stack = WalkingStack(model, walking)
        self.estimator = None if estimator is None else StateEstimator(model, estimator)
        self._record = record_trace
        self.command = CommandSchedule.from_config(scenario.command)
        self.message_path = message_path
        self.paths = PathsCycle(model, walking, self.estimator) \
            if message_path == 'compiled' else None

    def run(self, on_progress: Callable[[float], None] | None = None,
            on_cycle: Callable[[RobotState, Cycle], None] | None = None) -> RunResult:
        """Until the scenario's end, a fall or a fault. ``on_progress(simulated seconds)``
        every simulated second; ``on_cycle(state, cycle)`` after every cycle (what a test or
        a benchmark records; the Python cycle's)."""
        if self.paths is not None:
            if on_cycle is not None:
                raise ConfigError('on_cycle sees the Python cycle\'s objects: run the core '
                                  'loop with message_path=\'python\'')
            return self._run_paths(on_progress)
        sim, stack = self.sim, self.stack
        operator = self.command if self.command.active else None
        touchdowns: list[Touchdown] = []
        fault = None
        while not sim.done and not sim.fell:
            frame = sim.sense()
            if self.estimator is None:
                state = sim.true_base(frame)
            else:
                estimate = self.estimator.update(frame)
                if not estimate.valid:
                    fault = f't = {frame.time_s:.3f} s: state estimate invalid: {estimate.cause}'
                    break
                state = estimate.state
                if self._record:
                    sim.trace.record_estimate(state)
            if operator is not None:
                stack.planner.command(*operator.at(state.time_s), state.stamp_ns)
            try:
                cycle = stack.cycle(state)
            except BipedError as exc:
                fault = f't = {state.time_s:.3f} s: {exc}'
                break
            command = cycle.command
            if command.safe:
                fault = f't = {state.time_s:.3f} s: {command.cause}'
                break
            if on_cycle is not None:
                on_cycle(state, cycle)
            plan = cycle.plan
            if plan.touchdown and plan.last_swing_duration_s is not None:
                touchdowns.append(Touchdown(state.time_s, plan.stance_side,
                                            plan.last_swing_duration_s, plan.stance_foot_world))
            sim.act(command.torque_nm)
            if self._record:
                self._record_internals(cycle)
            if on_progress is not None and sim.plant.tick % PROGRESS_EVERY_TICKS == 0:
                on_progress(sim.plant.time_s)
        return sim.result(touchdowns, fault)

    def _run_paths(self, on_progress: Callable[[float], None] | None) -> RunResult:
        """run() on the compiled paths: the same steps, each stage one compiled call."""
        sim, cycle = self.sim, self.paths
        operator = self.command if self.command.active else None
        ground_truth, record = self.estimator is None, self._record
        touchdowns: list[Touchdown] = []
        fault = None
        while not sim.done and not sim.fell:
            frame = sim.sense()
            stamp = frame.stamp_ns
            if operator is not None:
                cycle.command(*operator.at(stamp / 1e9), stamp)
            cause = cycle.cycle(frame, sim.true_base(frame) if ground_truth else None)
            if record and not ground_truth and cycle.estimated:
                sim.trace.record_estimate_values(*cycle.estimate())
            if cause:
                fault = f't = {stamp / 1e9:.3f} s: {cause}'
                break
            landed = cycle.touchdown(stamp / 1e9)
            if landed is not None:
                touchdowns.append(landed)
            sim.act(cycle.torque_nm)
            if record:
                sim.trace.record_internals(*cycle.internals())
            if on_progress is not None and sim.plant.tick % PROGRESS_EVERY_TICKS == 0:
                on_progress(sim.plant.time_s)
        return sim.result(touchdowns, fault)

    def _record_internals(self, cycle: Cycle) -> None:
        out = cycle.command.control
        self.sim.trace.record_internals(out.stance_side is Side.LEFT, out.task_error,
                                        out.saturated, out.condition_number)
