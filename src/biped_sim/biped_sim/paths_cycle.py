"""The walking stack's cycle on the nodes' compiled message paths (biped_wire.paths), for the
core runner: the state estimator's, the foot placement planner's and the WBOS controller's
paths, fed as the nodes feed them in lock-step, with no middleware between them.

    frame_k -> the sensor messages (the bridge's encoder)
            -> estimator path -> /odom_k (or the true base's, sensing.ground_truth)
            -> planner path   -> the plan of state k
            -> controller path: state k with the plan of k - 1 (the first: its own)
            -> /joint_commands_k -> the torque

The same order as biped_core.stack.WalkingStack.cycle (the controller answers with the
previous state's plan), so a compiled core run equals the Python one bit for bit
(test_core_paths.py), and both equal a lock-step DDS run. What the paths refuse is explained
by the reference (biped_wire.paths.explain_*), in the reference's words.
"""
from __future__ import annotations

import numpy as np

from biped_core.compiled import Layout, native
from biped_core.config import WalkingConfig
from biped_core.estimator import StateEstimator
from biped_core.model import RobotModel
from biped_core.planner_compiled import kernel_params, plan_layout
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_core.state import RobotState
from biped_core.velocity import VelocityCommand
from biped_wire import names, paths
from biped_wire.convert import StateEncoder

from .trace import Touchdown

COMMANDER = 'core_runner'              # /joint_commands header.frame_id of this cycle
NEVER = 2 ** 31 - 1                    # ticks between introspection messages: none


class PathsCycle:
    """One control cycle per sensor frame, compiled; ``cycle`` returns '' or the fault."""

    def __init__(self, model: RobotModel, walking: WalkingConfig,
                 estimator: StateEstimator | None) -> None:
        """``estimator``: the reference estimator whose configuration the estimator path
        runs (and which explains a frame it refuses), or None for the true base."""
        for key, backend in (('backend', walking.controller.backend),
                             ('planner_backend', walking.planner.planner_backend),
                             ('kalman_backend', estimator.config.kalman_backend
                              if estimator is not None else 'compiled')):
            paths.wanted('compiled', key, backend)
        m = paths.module()
        self._m, self._model, self._estimator = m, model, estimator
        self._n = len(model.joint_names)
        self._estimator_path = None if estimator is None else \
            paths.estimator_path(model, estimator, 'lockstep')
        self._planner = paths.planner_path(model, 'lockstep')
        self._planner.use_planner(kernel_params(walking.planner))
        # no /wbos/* introspection: the runner reads the kernel's values (internals())
        self._controller = paths.controller_path(model, walking.controller, COMMANDER,
                                                 'lockstep', NEVER, ('',) * 7)
        self._sensors = m.SensorEncoder(list(model.joint_names), names.BASE_FRAME,
                                        model.sole_frame_name[Side.LEFT],
                                        model.sole_frame_name[Side.RIGHT])
        self._truth = StateEncoder(model.joint_names)
        self._commands = m.CommandReader(list(model.actuated_names))
        self.velocity = VelocityCommand(walking.planner.velocity)
        self._plan = plan_layout()
        self._kernel = Layout(native('controller backend').WBOS_OUT)
        self.estimated = False                 # the last cycle got as far as a state
        # the paths' output buffers live as long as the paths, at fixed addresses: their
        # views (and the views' slices) are taken once and read every cycle
        state, plan = self._planner.state_values, self._planner.plan_values
        self._estimate_views = (state[0:3], state[3:7], state[7:10])
        self._plan_values, ankles = plan, self._planner.body_values
        self._ankles = {Side.LEFT: ankles[6:9], Side.RIGHT: ankles[9:12]}
        out, o = self._controller.kernel_values, self._kernel
        self._kernel_values, self._task_error = out, out[o.error]
        self._torque = self._commands.torque
        self._cycle = m.CoreCycle(self._sensors, self._estimator_path, self._planner,
                                  self._controller, self._commands,
                                  [int(i) for i in model.actuated_index])

    def command(self, vx_mps: float, vy_mps: float, stamp_ns: int) -> None:
        """An operator's velocity command (as FootPlacementPlanner.command)."""
        self.velocity.request(vx_mps, vy_mps, stamp_ns)

    def cycle(self, frame: SensorFrame, true_base: RobotState | None = None) -> str:
        """One frame through the paths: '' (``torque_nm`` is the command) or why there is
        no command (the estimate is invalid, the controller refused: its safe mode).
        ``true_base``: the state to use instead of the estimate (no estimator). One compiled
        call (biped_native CoreCycle) but for what Python says in words, and the velocity
        command, which is followed from the planner's first state on."""
        m, velocity, stamp = self._m, self.velocity, frame.stamp_ns
        started = self._planner.planning
        command = velocity.update(stamp) if started else None
        forces = frame.foot_force_sole
        stage = self._cycle.run(
            stamp, frame.imu_orientation_xyzw, frame.imu_angular_velocity_body,
            frame.imu_linear_acceleration_body, frame.joint_position_rad,
            frame.joint_velocity_radps, forces[Side.LEFT], forces[Side.RIGHT],
            None if true_base is None else self._truth.odometry(true_base),
            command.vx_mps if started else 0.0, command.vy_mps if started else 0.0)
        self.estimated = stage not in (m.CYCLE_EXPLAIN_FRAME, m.CYCLE_INVALID)
        if stage == m.CYCLE_DONE:
            return ''
        if stage == m.CYCLE_START:                 # the first state: it limits the command
            velocity.limit_to_reach(self._planner.start_plan())
            command = velocity.update(stamp)
            stage = self._cycle.finish(command.vx_mps, command.vy_mps)
            if stage == m.CYCLE_DONE:
                return ''
        return self._cause(stage)

    def _cause(self, stage: int) -> str:
        """The words of a stage that gave no command (the reference's where it explains)."""
        m = self._m
        estimator, controller = self._estimator_path, self._controller
        if stage == m.CYCLE_EXPLAIN_FRAME:
            estimator.reject(paths.explain_frame(estimator, estimator.stamp_ns, self._n,
                                                 self._estimator))
            stage = m.CYCLE_INVALID
        if stage == m.CYCLE_INVALID:
            return f'state estimate invalid: {estimator.cause}'
        if stage == m.CYCLE_NO_PLAN:
            return f'no plan: {self._cycle.problem}'
        if stage == m.CYCLE_EXPLAIN_CONTROL:
            controller.reject(paths.explain_controller(controller, self._cycle.status,
                                                       self._n, self._model.limits.effort_nm))
        return controller.cause

    @property
    def controller_kernel_s(self) -> float:
        """The WBOS kernel's own time in the last cycle [s] (the path's timer)."""
        return self._controller.kernel_time_s

    @property
    def estimator_kernel_s(self) -> float:
        """The estimator update's own time in the last cycle [s] (0 on the true base)."""
        return 0.0 if self._estimator_path is None else self._estimator_path.kernel_time_s

    @property
    def torque_nm(self) -> np.ndarray:
        """The last command's torque (a fresh array: the simulator may queue it)."""
        return self._torque.copy()

    def touchdown(self, time_s: float) -> Touchdown | None:
        """The touchdown of the last cycle's plan, if it had one."""
        values, o = self._plan_values, self._plan
        if not values[o.touchdown]:
            return None
        stance = Side.LEFT if values[o.stance_left] else Side.RIGHT
        return Touchdown(time_s, stance, float(values[o.last_swing]),
                         self._ankles[stance].copy())

    def estimate(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The floating base of the last cycle's state (``estimated``: there was one):
        position, quaternion, linear velocity (body frame), as the planner decoded it."""
        return self._estimate_views

    def internals(self) -> tuple[bool, np.ndarray, bool, float]:
        """The controller's stance side (left?), task error, saturation and condition
        number of the last cycle."""
        out, o = self._kernel_values, self._kernel
        return (self._controller.stance_is_left, self._task_error, bool(out[o.saturated]),
                float(out[o.cond]))
