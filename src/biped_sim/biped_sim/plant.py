"""Headless MuJoCo simulator: ``sim.step(torque)`` advances one control period.

The simulator knows the terrain; nothing it knows reaches the controller or planner except
through :meth:`observe` (the measured state, as a robot's sensors and estimator give it).
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from biped_core.errors import ConfigError, StateError
from biped_core.quaternion import rotation_matrix_xyzw, wxyz_to_xyzw
from biped_core.robot import RobotConfig, legs
from biped_core.side import Side
from biped_core.state import RobotState, any_non_finite

from .config import SimConfig
from .plant_model import IMU_ACCELEROMETER, Box, build_spec, foot_geom_name


def compiled_sim():
    """biped_native._sim (the compiled sensing), or ConfigError saying how to build it."""
    try:
        from biped_native import _sim
    except ImportError as exc:
        raise ConfigError(f'the simulator reads its state through biped_native._sim, which is '
                          f'not installed ({exc}); run `make setup`') from exc
    if _sim.MJ_VERSION_HEADER != mujoco.mjVERSION_HEADER:
        raise ConfigError(f'biped_native._sim was built against MuJoCo headers '
                          f'{_sim.MJ_VERSION_HEADER}, this mujoco is '
                          f'{mujoco.mjVERSION_HEADER}; run `make setup` to rebuild it')
    return _sim


def mujoco_library() -> str:
    """The libmujoco the `mujoco` module loads (its wheel ships it beside the module): the
    compiled physics period calls its functions."""
    found = sorted(Path(mujoco.__file__).parent.glob('libmujoco.so*'))
    if len(found) != 1:
        raise ConfigError(f'expected one libmujoco.so* beside {mujoco.__file__}, found '
                          f'{[f.name for f in found]}')
    return str(found[0])


NO_PUSH = np.zeros(0)
BASE_VALUES = 13       # observe_values's floating base: position, xyzw, linear, angular


def transpose_times(rotation: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """R^T v, each component summed left to right in doubles (numpy's matmul may use fused
    multiply-adds that differ by CPU; this is the same on every machine, and the compiled
    read does exactly this)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation.tolist()
    x, y, z = vector.tolist()
    return np.array([r00 * x + r10 * y + r20 * z, r01 * x + r11 * y + r21 * z,
                     r02 * x + r12 * y + r22 * z])


class MujocoSim:
    def __init__(self, urdf_path: Path, config: SimConfig,
                 obstacles: tuple[Box, ...] = (), robot: RobotConfig | None = None) -> None:
        self.config = config
        self.robot = robot = robot if robot is not None else RobotConfig()
        self.legs = legs(robot)
        self.spec = build_spec(urdf_path, config, obstacles, robot)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.joint_names = tuple(m.joint(i).name for i in range(1, m.njnt))
        self._qpos_adr = np.array([m.jnt_qposadr[m.joint(n).id] for n in self.joint_names])
        self._dof_adr = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.joint_names])
        self.actuated_names = robot.actuated_joints
        self._actuator_ids = np.array([m.actuator(n).id for n in self.actuated_names])
        self._foot_geom = {s: m.geom(foot_geom_name(s)).id for s in Side}
        self._foot_body = {s: m.body(self.legs[s].foot_body).id for s in Side}
        self._foot_bodies = np.array(list(self._foot_body.values()))      # same order
        self._base_body = m.body(robot.base_frame).id
        self._accelerometer = m.sensor(IMU_ACCELEROMETER).id
        self._period_ns = round(config.control_period_s * 1e9)
        self._tick = 0
        self._reader = compiled_sim().PlantReader(
            m._address, self.data._address, self._qpos_adr.tolist(), self._dof_adr.tolist(),
            self._foot_bodies.tolist(), mujoco_library(),
            int(m.sensor_adr[self._accelerometer]))
        self._period = compiled_sim().PlantPeriod(
            m._address, self.data._address, mujoco_library(), self._actuator_ids.tolist(),
            self._base_body, config.physics.substeps)
        self.observed = np.zeros(0)     # the values of the last observe()
        self.reset()

    @property
    def tick(self) -> int:
        """Control ticks since reset."""
        return self._tick

    @property
    def stamp_ns(self) -> int:
        return self._tick * self._period_ns

    @property
    def time_s(self) -> float:
        return self.stamp_ns / 1e9

    @property
    def period_ns(self) -> int:
        return self._period_ns

    def reset(self) -> RobotState:
        """Standing pose of SimConfig.initial with both soles on the ground, at rest."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self._tick = 0
        init = self.config.initial
        for side in Side:
            leg = self.legs[side]
            # the right hip roll mirrors the left's (both axes along +x, REP 103)
            roll = init.hip_roll_rad if side is Side.LEFT else -init.hip_roll_rad
            for joint, angle in zip(leg.actuated, (roll, init.hip_pitch_rad, init.knee_rad)):
                d.qpos[m.jnt_qposadr[m.joint(joint).id]] = angle
            # Foot flat: a passive ankle pitch (the first passive joint) cancels the leg's pitch.
            for joint in leg.passive[:1]:
                d.qpos[m.jnt_qposadr[m.joint(joint).id]] = -(init.hip_pitch_rad + init.knee_rad)
        d.qpos[0:3] = [0.0, 0.0, 1.0]
        d.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        mujoco.mj_kinematics(m, d)
        lowest = min(self._lowest_point(s) for s in Side)
        d.qpos[2] -= lowest
        mujoco.mj_forward(m, d)
        return self.observe()

    def _lowest_point(self, side: Side) -> float:
        gid = self._foot_geom[side]
        radius = self.model.geom_size[gid][0]
        half = self.model.geom_size[gid][1]
        axis = self.data.geom_xmat[gid].reshape(3, 3)[:, 2]
        center = self.data.geom_xpos[gid]
        return float(center[2] - abs(axis[2]) * half - radius)

    def step(self, torque_nm: np.ndarray, push_force_world: np.ndarray | None = None) -> None:
        """Apply actuated torques (the robot's actuated_joints order) for one control period, and
        optionally a world force on the torso's centre of mass during that period (compiled:
        biped_native._sim.PlantPeriod, :meth:`step_reference`'s to the bit)."""
        torque = np.ascontiguousarray(torque_nm, dtype=float)
        push = NO_PUSH if push_force_world is None else \
            np.ascontiguousarray(push_force_world, dtype=float)
        if torque.ndim != 1 or not self._period.step(torque, push):
            raise StateError(f'torque must be {len(self._actuator_ids)} finite values, got '
                             f'{torque_nm}')
        self._tick += 1

    def advance(self, ticks: int) -> None:
        """``ticks`` periods stepped by the bridge's compiled tick (biped_native._sim
        SimDriverTick, on this plant's period)."""
        self._tick += ticks

    @property
    def period(self):
        """The compiled period (biped_native._sim.PlantPeriod) and reader (PlantReader)."""
        return self._period, self._reader

    @property
    def step_seconds(self) -> float:
        """How long the last period's MuJoCo steps took [s] (the simulator's kernel)."""
        return self._period.step_s

    def step_reference(self, torque_nm: np.ndarray,
                       push_force_world: np.ndarray | None = None) -> None:
        """:meth:`step` in Python (the specification of the compiled period)."""
        torque_nm = np.asarray(torque_nm, dtype=float)
        if torque_nm.shape != (len(self._actuator_ids),) or any_non_finite(torque_nm):
            raise StateError(f'torque must be {len(self._actuator_ids)} finite values, got '
                             f'{torque_nm}')
        self.data.ctrl[self._actuator_ids] = torque_nm
        if push_force_world is not None:
            self.data.xfrc_applied[self._base_body, :3] = push_force_world
        for _ in range(self.config.physics.substeps):
            mujoco.mj_step(self.model, self.data)
        if push_force_world is not None:
            self.data.xfrc_applied[self._base_body] = 0.0
        self._tick += 1

    def set_fall(self, base_height_m: float, tilt_rad: float) -> None:
        """What :meth:`finish` calls a fall (the scenario's fall_base_height_m, fall_tilt_rad)."""
        self._period.set_fall(base_height_m, tilt_rad)

    def record_into(self, columns: tuple[np.ndarray, ...]) -> None:
        """The trace's truth columns (biped_sim.trace.Trace.truth_columns) :meth:`finish`
        writes."""
        self._period.attach(*columns)

    def finish(self, row: int, truth_time_s: float, truth_values: np.ndarray) -> bool:
        """After :meth:`step`: the trace's row ``row`` (Trace.record_truth; none when
        negative) from the true state observed before the step (``truth_values``, the
        :attr:`observed` of that observe) and the CoM after it; whether that state has
        fallen (disturbance.has_fallen)."""
        return self._period.finish(row, truth_time_s, truth_values)

    def foot_forces_sole(self) -> dict[Side, np.ndarray]:
        """Contact force of the environment on each foot, in its sole frame [N].

        ``cfrc_ext`` (filled by mj_rnePostConstraint) is the external wrench on each body,
        [torque, force] in world orientation; the feet touch nothing but the environment, and
        the sole frame has the foot body's orientation (URDF ``*_sole_fixed`` has no rotation).
        """
        mujoco.mj_rnePostConstraint(self.model, self.data)
        bodies = self._foot_bodies
        rotation_world_sole = self.data.xmat[bodies].reshape(-1, 3, 3)
        force_world = self.data.cfrc_ext[bodies, 3:6]
        return {side: transpose_times(r, f) for side, r, f in
                zip(self._foot_body, rotation_world_sole, force_world)}

    def observe(self) -> RobotState:
        """Ground-truth state (MuJoCo conventions converted in biped_core.quaternion): read
        by biped_native._sim, whose arithmetic is :meth:`observe_reference`'s to the bit."""
        return self.state_of(self.observe_values())

    def observe_values(self) -> np.ndarray:
        """:meth:`observe`'s values in one compiled call (mj_rnePostConstraint included):
        base position 3, quaternion xyzw 4, body linear and angular velocity 3 + 3, joint
        positions and velocities n + n, the feet's forces 3 each (sole frames, the order of
        :attr:`feet`), the accelerometer's reading 3 (:meth:`imu_linear_acceleration_body`);
        also :attr:`observed`."""
        v = self.observed = self._reader.observe()
        return v

    @property
    def feet(self) -> tuple[Side, ...]:
        """The sides in the order of the observed values' forces."""
        return tuple(self._foot_body)

    def state_of(self, v: np.ndarray, stamp_ns: int | None = None) -> RobotState:
        """The RobotState of :meth:`observe_values`'s values ``v``, stamped ``stamp_ns`` (by
        default this tick's)."""
        n = len(self._qpos_adr)
        stamp_ns = self.stamp_ns if stamp_ns is None else stamp_ns
        b = BASE_VALUES
        return RobotState(stamp_ns, v[0:3], v[3:7], v[7:10], v[10:b],
                          v[b:b + n], v[b + n:b + 2 * n],
                          dict(zip(self._foot_body, (v[b + 2 * n:b + 3 + 2 * n],
                                                     v[b + 3 + 2 * n:b + 6 + 2 * n]))))

    def observe_reference(self) -> RobotState:
        """:meth:`observe` in numpy and Python (the specification of the compiled read)."""
        qpos, qvel = self.data.qpos, self.data.qvel     # (each access builds a view)
        quat_xyzw = wxyz_to_xyzw(qpos[3:7])
        # from qpos, not xmat: after mj_step, xmat still holds the pre-step pose
        rotation = rotation_matrix_xyzw(quat_xyzw)
        return RobotState(
            stamp_ns=self._tick * self._period_ns,
            base_position_world=qpos[0:3].copy(),
            base_quat_xyzw=quat_xyzw,
            base_linear_velocity_body=transpose_times(rotation, qvel[0:3]),
            base_angular_velocity_body=qvel[3:6].copy(),
            joint_position_rad=qpos[self._qpos_adr],          # (fancy indexing copies)
            joint_velocity_radps=qvel[self._dof_adr],
            foot_force_sole=self.foot_forces_sole())

    def raise_obstacle(self, index: int, by_m: float) -> None:
        """Move obstacle ``index`` up by ``by_m`` (static geoms may move between steps; the
        model is built with the mid-phase check off so the moved box collides, sim_model)."""
        gid = self.model.geom(f'obstacle_{index}').id
        self.model.geom_pos[gid, 2] += by_m

    def foot_lowest_point_m(self, side: Side) -> float:
        """Height of the foot's lowest point [m] (as of the last physics step's forward
        pass, like the contact forces)."""
        return self._lowest_point(side)

    def imu_linear_acceleration_body(self) -> np.ndarray:
        """Accelerometer at the torso origin, torso frame, gravity included [m/s^2] (as of
        the last physics step's forward pass)."""
        adr = self.model.sensor_adr[self._accelerometer]
        return self.data.sensordata[adr:adr + 3].copy()

    def com_world(self) -> np.ndarray:
        """Whole-body CoM from MuJoCo (ground truth, for reports) [m]."""
        return self.data.subtree_com[self._base_body].copy()

    def com_velocity_world(self) -> np.ndarray:
        """Whole-body CoM velocity from MuJoCo (ground truth, for reports) [m/s]."""
        mujoco.mj_subtreeVel(self.model, self.data)
        return self.data.subtree_linvel[self._base_body].copy()
