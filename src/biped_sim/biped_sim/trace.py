"""What a simulated run leaves: the per-tick trace, the touchdowns, the pushes, the outcome.

:class:`RunResult` is what reports and figures read (biped_sim.report, biped_cli.report.figures),
whether the run was the core runner's, the simulator bridge's (its .npz) or rebuilt from a
bag (biped_cli.report.bag_run).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biped_core.side import Side
from biped_core.state import RobotState

from .disturbance import Push
from .plant import MujocoSim
from .scenario import ScenarioConfig


@dataclass(frozen=True)
class Touchdown:
    time_s: float
    side: Side                   # the foot that landed
    swing_duration_s: float
    position_world: np.ndarray   # (3,) ankle point of the landed foot (planner's estimate)


class Trace:
    """Per-tick record in preallocated arrays: ground truth from the simulator (time, CoM,
    torque, the floating base) and, where the estimator and controller run in the same
    process, the estimated base and the controller's internals.

    Preallocated on purpose: a list of small numpy arrays per tick puts millions of objects
    under the garbage collector on a 300 s run, and its collections then cost more than
    the controller.
    """

    TRUTH = {'time_s': (), 'com_world': (3,), 'com_velocity_world': (3,), 'torque_nm': (6,),
             'base_position_world': (3,), 'base_quat_xyzw': (4,),
             'base_velocity_body': (3,)}
    INTERNALS = {'stance_is_left': (), 'task_error': (6,), 'saturated': (),
                 'condition_number': ()}
    ESTIMATE = {'estimate_position_world': (3,), 'estimate_quat_xyzw': (4,),
                'estimate_velocity_body': (3,)}

    def __init__(self, capacity: int) -> None:
        self._data = {name: np.zeros((capacity, *shape)) for name, shape in
                      {**self.TRUTH, **self.INTERNALS, **self.ESTIMATE}.items()}
        self.ticks = 0
        self.internal_ticks = 0
        self.estimate_ticks = 0

    def record_truth(self, truth: RobotState, plant: MujocoSim, torque_nm: np.ndarray) -> None:
        """What the simulator knows: time, CoM position and velocity, applied torque, the
        true floating base."""
        k = self.ticks
        d = self._data
        d['time_s'][k] = truth.time_s
        d['com_world'][k] = plant.com_world()
        d['com_velocity_world'][k] = plant.com_velocity_world()
        d['torque_nm'][k] = torque_nm
        d['base_position_world'][k] = truth.base_position_world
        d['base_quat_xyzw'][k] = truth.base_quat_xyzw
        d['base_velocity_body'][k] = truth.base_linear_velocity_body
        self.ticks += 1

    def record_estimate(self, state: RobotState) -> None:
        """The floating base the controller was given this tick (the estimate)."""
        self.record_estimate_values(state.base_position_world, state.base_quat_xyzw,
                                    state.base_linear_velocity_body)

    def record_estimate_values(self, position_world: np.ndarray, quat_xyzw: np.ndarray,
                               velocity_body: np.ndarray) -> None:
        """record_estimate of the three arrays."""
        k = self.estimate_ticks
        d = self._data
        d['estimate_position_world'][k] = position_world
        d['estimate_quat_xyzw'][k] = quat_xyzw
        d['estimate_velocity_body'][k] = velocity_body
        self.estimate_ticks += 1

    def truth_columns(self) -> tuple[np.ndarray, ...]:
        """The arrays record_truth writes, in TRUTH's order (the compiled period writes them:
        MujocoSim.finish)."""
        return tuple(self._data[name] for name in self.TRUTH)

    def record_internals(self, stance_is_left: bool, task_error: np.ndarray,
                         saturated: bool, condition_number: float) -> None:
        k = self.internal_ticks
        d = self._data
        d['stance_is_left'][k] = stance_is_left
        d['task_error'][k] = task_error
        d['saturated'][k] = saturated
        d['condition_number'][k] = condition_number
        self.internal_ticks += 1

    def extend_truth(self, arrays: dict[str, np.ndarray]) -> None:
        """Load recorded truth (e.g. the bridge's .npz) into an empty trace."""
        n = len(arrays['time_s'])
        for name in self.TRUTH:
            self._data[name][:n] = arrays[name]
        self.ticks = n

    def extend_estimate(self, arrays: dict[str, np.ndarray]) -> None:
        """Load recorded estimates (one per truth tick, e.g. from a bag's /odom)."""
        n = len(arrays['estimate_position_world'])
        for name in self.ESTIMATE:
            self._data[name][:n] = arrays[name]
        self.estimate_ticks = n

    @property
    def time_s(self) -> np.ndarray:
        return self._data['time_s'][:self.ticks]

    def last_com(self) -> tuple[np.ndarray, np.ndarray]:
        """(com_world, com_velocity_world) of the last recorded tick (views; do not modify)."""
        return self.com_at(self.ticks - 1)

    def com_at(self, row: int) -> tuple[np.ndarray, np.ndarray]:
        """(com_world, com_velocity_world) of row ``row`` (views; do not modify)."""
        return self._data['com_world'][row], self._data['com_velocity_world'][row]

    def arrays(self) -> dict[str, np.ndarray]:
        out = {name: self._data[name][:self.ticks] for name in self.TRUTH}
        out.update({name: self._data[name][:self.internal_ticks] for name in self.INTERNALS})
        out.update({name: self._data[name][:self.estimate_ticks] for name in self.ESTIMATE})
        out['stance_is_left'] = out['stance_is_left'].astype(bool)
        out['saturated'] = out['saturated'].astype(bool)
        return out


@dataclass(frozen=True)
class RunResult:
    scenario: ScenarioConfig
    sim_time_s: float
    fell: bool
    fall_time_s: float | None
    # the planner's touchdowns; None where whoever made the result does not know them (a
    # driver's: the planner publishes them on /planner/touchdown, which the bag records)
    touchdowns: list[Touchdown] | None
    pushes: list[Push]
    trace: Trace
    fault: str | None = None     # a controller/planner error that ended the run early

    def save(self, path: Path) -> None:
        """The trace and touchdowns as one .npz (what :func:`load_run` reads back)."""
        tds = self.touchdowns or []
        unknown = {'touchdowns_unknown': np.array(True)} if self.touchdowns is None else {}
        np.savez_compressed(
            path, **self.trace.arrays(), **unknown,
            touchdown_time_s=np.array([td.time_s for td in tds]),
            touchdown_swing_s=np.array([td.swing_duration_s for td in tds]),
            touchdown_is_left=np.array([td.side is Side.LEFT for td in tds], dtype=bool),
            touchdown_position_world=np.array([td.position_world for td in tds]).reshape(-1, 3))


def load_run(path: Path, scenario: ScenarioConfig, sim_time_s: float, fell: bool,
             fall_time_s: float | None) -> RunResult:
    """A RunResult from :meth:`RunResult.save`'s file (e.g. the bridge's, for figures)."""
    data = np.load(path)
    trace = Trace(len(data['time_s']))
    trace.extend_truth(data)
    trace.extend_estimate(data)
    touchdowns = None if 'touchdowns_unknown' in data else [
        Touchdown(float(t), Side.LEFT if left else Side.RIGHT, float(d), p)
        for t, d, left, p in zip(data['touchdown_time_s'], data['touchdown_swing_s'],
                                 data['touchdown_is_left'], data['touchdown_position_world'])]
    return RunResult(scenario, sim_time_s, fell, fall_time_s, touchdowns, [], trace)
