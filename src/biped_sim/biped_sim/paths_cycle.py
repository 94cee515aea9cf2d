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
        self._effort = np.zeros(self._n)
        self.estimated = False                 # the last cycle got as far as a state

    def command(self, vx_mps: float, vy_mps: float, stamp_ns: int) -> None:
        """An operator's velocity command (as FootPlacementPlanner.command)."""
        self.velocity.request(vx_mps, vy_mps, stamp_ns)

    def cycle(self, frame: SensorFrame, true_base: RobotState | None = None) -> str:
        """One frame through the paths: '' (``torque`` is the command) or why there is no
        command (the estimate is invalid, the controller refused: its safe mode).
        ``true_base``: the state to use instead of the estimate (no estimator)."""
        m, sensors = self._m, self._sensors
        forces = frame.foot_force_sole
        sensors.encode(frame.stamp_ns, frame.imu_orientation_xyzw,
                       frame.imu_angular_velocity_body, frame.imu_linear_acceleration_body,
                       frame.joint_position_rad, frame.joint_velocity_radps, self._effort,
                       forces[Side.LEFT], forces[Side.RIGHT])
        joints, left, right = sensors.joints, sensors.contact(0), sensors.contact(1)
        self.estimated = False
        estimator = self._estimator_path
        if estimator is None:
            odom = self._truth.odometry(true_base)
        else:
            for stream, data in enumerate((sensors.imu, joints, left, right)):
                estimator.put(stream, data)
            if estimator.tick(True) != m.TICK_DONE:
                estimator.reject(paths.explain_frame(estimator, estimator.stamp_ns, self._n,
                                                     self._estimator))
            if not estimator.valid:
                return f'state estimate invalid: {estimator.cause}'
            odom = estimator.odom
        planner = self._planner
        for stream, data in enumerate((joints, odom, left, right)):
            planner.put(stream, data)
        stamp = planner.next()
        problem = planner.decode()
        self.estimated = True
        if problem:
            return f'no plan: {problem}'
        if not planner.planning:
            self.velocity.limit_to_reach(planner.start_plan())
        command = self.velocity.update(stamp)
        controller = self._controller
        controller.put(2, planner.plan(command.vx_mps, command.vy_mps))
        controller.put(0, joints)
        controller.put(1, odom)
        status = controller.tick(True, '')
        if status != m.TICK_DONE:
            controller.reject(paths.explain_controller(controller, status, self._n,
                                                       self._model.limits.effort_nm))
        if controller.safe:
            return controller.cause
        self._commands.read(controller.command)
        self._effort[self._model.actuated_index] = self._commands.torque
        return ''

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
        return np.array(self._commands.torque)

    def touchdown(self, time_s: float) -> Touchdown | None:
        """The touchdown of the last cycle's plan, if it had one."""
        values, o = self._planner.plan_values, self._plan
        if not values[o.touchdown]:
            return None
        stance = Side.LEFT if values[o.stance_left] else Side.RIGHT
        ankles = self._planner.body_values
        foot = np.array(ankles[6:9] if stance is Side.LEFT else ankles[9:12])
        return Touchdown(time_s, stance, float(values[o.last_swing]), foot)

    def estimate(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The floating base of the last cycle's state (``estimated``: there was one):
        position, quaternion, linear velocity (body frame), as the planner decoded it."""
        s = self._planner.state_values
        return s[0:3], s[3:7], s[7:10]

    def internals(self) -> tuple[bool, np.ndarray, bool, float]:
        """The controller's stance side (left?), task error, saturation and condition
        number of the last cycle."""
        out, o = self._controller.kernel_values, self._kernel
        return (self._controller.stance_is_left, out[o.error], bool(out[o.saturated]),
                float(out[o.cond]))
