"""state_estimator node: what the robot senses in, the floating-base state out.

Subscribes /imu, /joint_states, /foot_contact/{left,right} (one sensor frame per stamp,
biped_core.sync); publishes /odom (base pose in odom, twist in base_link, with the filter's
covariances) at the rate of its inputs, stamped with them: the /odom the controller and the
planner consume. The filter is biped_core.estimator (docs/estimator.md).

Bad input (a non-finite, out-of-range, stale or out-of-order field) and a diverging
estimate publish /odom marked invalid (pose and twist covariance[0] = -1, the ROS
convention for "not available"), an ERROR diagnostic naming the cause, and an ERROR log; the
controller then commands its safe state (biped_wire.convert.StateDecoder rejects an invalid
/odom).

It also publishes the URDF on /robot_description (std_msgs/String, transient local, as
robot_state_publisher does), so RViz or Foxglove can load the robot.

``sensing.ground_truth`` (simulation only, for comparison): /odom relays the simulator's
true base state /sim/odom, stamped as it is, and the sensors are not read.
"""
from __future__ import annotations

import re
import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from biped_core.config import EstimatorConfig, ModelErrorConfig
from biped_core.robot import RobotConfig
from biped_core.errors import BipedError
from biped_core.estimator import Estimate, StateEstimator
from biped_core.model import RobotModel
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_core.sync import Frame, StampSync, TimingPolicy
from biped_wire import names
from biped_wire.cdr import odometry_template, read_imu, read_joint_state, read_wrench_stamped
from biped_wire import paths
from biped_wire.convert import StateDecoder

from . import topics
from .diagnostics import LoopStats
from .node_config import MessagePathConfig, EstimatorNodeConfig
from .managed import ManagedStackNode
from .node_tools import run_node, spin_events, urdf_path
from .params import declare_config
from .synced import Input, NativeInputs, SyncedInputs

INVALID_COVARIANCE = -1.0          # covariance[0] of an estimate not to be used
_NUMBERS = re.compile(r'-?\d+(\.\d+)?(e-?\d+)?')
_IDENTITY_POSE = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]


class EstimateEncoder:
    """An Estimate as serialized nav_msgs/Odometry: pose covariance = the position block
    (world) of the filter, orientation block 0 (not estimated by the filter: the IMU's);
    twist covariance = the velocity block (base_link); invalid: both covariance[0] = -1."""

    def __init__(self) -> None:
        self._t = odometry_template(names.ODOM_FRAME, names.BASE_FRAME)
        self._pose_cov = np.zeros((6, 6))
        self._twist_cov = np.zeros((6, 6))

    def encode(self, stamp_ns: int, estimate: Estimate) -> bytes:
        t, state = self._t, estimate.state
        if state is None:
            t.set('pose', _IDENTITY_POSE)
            t.set('twist', [0.0] * 6)
        else:
            t.set('pose', state.base_position_world.tolist() + state.base_quat_xyzw.tolist())
            t.set('twist', state.base_linear_velocity_body.tolist()
                  + state.base_angular_velocity_body.tolist())
        pose_cov, twist_cov = self._pose_cov, self._twist_cov
        if estimate.valid:
            pose_cov[:3, :3] = estimate.position_covariance
            twist_cov[:3, :3] = estimate.velocity_covariance_body
        else:
            pose_cov[:] = 0.0
            twist_cov[:] = 0.0
            pose_cov[0, 0] = twist_cov[0, 0] = INVALID_COVARIANCE
        t.set('pose_covariance', pose_cov.ravel().tolist())
        t.set('twist_covariance', twist_cov.ravel().tolist())
        return t.serialize(stamp_ns)


class StateEstimatorNode(ManagedStackNode):
    """A managed node (biped_ros.managed): inactive, it publishes /odom marked invalid."""

    def __init__(self) -> None:
        super().__init__(names.ESTIMATOR_NODE)

    def configure(self) -> None:
        node_cfg = self.node_cfg
        config = declare_config(self, EstimatorConfig)
        model_error = declare_config(self, ModelErrorConfig, prefix='model_error.')
        own = declare_config(self, EstimatorNodeConfig)
        mode = node_cfg.timing_mode
        self.loop_stats = LoopStats(self, names.ESTIMATOR_NODE)
        sub_qos = topics.stream_subscription_qos(mode, node_cfg.lockstep_streams)
        self.ground_truth = own.sensing.ground_truth
        self._path = None
        if self.ground_truth:
            self.get_logger().warning('sensing.ground_truth: /odom relays the simulator\'s '
                                      'true base state (/sim/odom); not for a robot')
            self.create_subscription(Odometry, names.SIM_ODOM, self._relay, sub_qos, raw=True)
            return
        model = RobotModel(urdf_path(node_cfg), model_error,
                           declare_config(self, RobotConfig, prefix='robot.'))
        self._model = model
        self._estimator = StateEstimator(model, config)
        self._decoder = StateDecoder(model.joint_names)
        self._encoder = EstimateEncoder()
        self._cause = ''
        self._slips = 0
        inputs = [Input(Imu, names.IMU, 'imu', read_imu, sub_qos),
                  Input(JointState, names.JOINT_STATES, 'joints', read_joint_state, sub_qos),
                  *(Input(WrenchStamped, names.FOOT_CONTACT[side], side.value,
                          read_wrench_stamped, sub_qos) for side in Side)]
        # message_path compiled: the whole message path in biped_native (biped_wire.paths)
        path_cfg = declare_config(self, MessagePathConfig)
        message_path = path_cfg.message_path
        self._compiled_ticks = path_cfg.compiled_ticks
        if paths.wanted(message_path, 'kalman_backend', config.kalman_backend):
            self._native = paths.module()
            self._path = paths.estimator_path(model, self._estimator, mode)
            self.inputs = NativeInputs(self, self._path, inputs, self._tick_native,
                                       on_wait=self.loop_stats.warn,
                                       on_foreign=self.loop_stats.fault)
        else:
            self.inputs = SyncedInputs(
                self, StampSync(TimingPolicy(mode), ('imu', 'joints', *(s.value for s in Side))),
                inputs, self._tick, on_wait=self.loop_stats.warn, on_foreign=self.loop_stats.fault)

    def create_publishers(self) -> None:
        mode = self.node_cfg.timing_mode
        self._odom_pub = self.create_publisher(
            Odometry, names.ODOM, topics.stream_qos(mode, self.node_cfg.lockstep_streams))
        self._description = self.create_publisher(String, names.ROBOT_DESCRIPTION,
                                                  topics.LATCHED_ONCE)
        self._description.publish(String(data=urdf_path(self.node_cfg).read_text()))
        if self._path is not None and self._compiled_ticks:
            self.loop_stats.attach(self.inputs.tick_compiled([self._odom_pub],
                                                             self._tick_native))

    def compiled_ticks_allowed(self) -> bool:
        """While the estimate is valid (its change is said by Python)."""
        return not self._cause

    def _relay(self, data: bytes) -> None:
        if self.active:
            self._odom_pub.publish(data)

    def _tick(self, frame: Frame) -> None:
        if not self._publishing:                    # configured, never activated yet
            return
        start = time.perf_counter()
        estimate = self._estimate(frame) if self.active else \
            self._estimator.reject(frame.stamp_ns, 'estimator inactive (lifecycle)')
        self._odom_pub.publish(self._encoder.encode(frame.stamp_ns, estimate))
        self._report(frame.stamp_ns, estimate.cause, estimate.slipped)
        stats = self.loop_stats              # the diagnostic's values: once a publish, not a tick
        stats.tick(time.perf_counter() - start,
                   {'valid': str(estimate.valid), 'nis': f'{estimate.nis:.2f}',
                    'slips': str(self._slips), 'cause': estimate.cause} if stats.due else None)

    def _tick_native(self, status: int | None = None) -> bool:
        """Every frame the compiled path has: the same steps as _tick (the reference
        explains a frame it refuses); ``status``: of a frame the compiled tick ticked
        (NativeInputs.tick_compiled), finished here. Returns whether it acted on one."""
        path, acted = self._path, False
        while True:
            if status is None:
                if not self._publishing:            # configured, never activated yet
                    if not path.skip():
                        return acted
                    continue
                status = path.tick(self.active)
                if status == self._native.TICK_NONE:
                    return acted
            acted = True
            if status != self._native.TICK_DONE:
                path.reject(paths.explain_frame(path, path.stamp_ns,
                                                len(self._model.joint_names),
                                                self._estimator))
            self._odom_pub.publish(path.odom)
            slipped = tuple(s for k, s in enumerate(Side) if path.slipped(k))
            self._report(path.stamp_ns, path.cause, slipped)
            stats = self.loop_stats
            stats.kernel(path.kernel_time_s)
            stats.tick(path.compute_time_s, None if not stats.due else {
                'valid': str(path.valid), 'nis': f'{path.nis:.2f}', 'slips': str(self._slips),
                'cause': path.cause})
            status = None

    def _estimate(self, frame: Frame) -> Estimate:
        msgs = frame.items
        try:
            position, velocity = self._decoder.joints(msgs['joints'])
        except BipedError as exc:          # names or sizes wrong: no frame to estimate from
            return self._estimator.reject(frame.stamp_ns, f'/joint_states: {exc}')
        imu = msgs['imu']
        return self._estimator.update(SensorFrame(
            stamp_ns=frame.stamp_ns,
            imu_orientation_xyzw=np.array(imu.orientation_xyzw),
            imu_angular_velocity_body=np.array(imu.angular_velocity),
            imu_linear_acceleration_body=np.array(imu.linear_acceleration),
            joint_position_rad=position, joint_velocity_radps=velocity,
            foot_force_sole={side: np.array(msgs[side.value].force) for side in Side}))

    def _report(self, stamp_ns: int, cause: str, slipped: tuple[Side, ...]) -> None:
        """One ERROR per new kind of cause (log and diagnostic; the numbers in a cause do
        not make it new), one INFO when valid again; a WARN per slip."""
        for side in slipped:
            self._slips += 1
            self.get_logger().warning(
                f'{side.value} foot slipped at stamp {stamp_ns} (released: it anchors again '
                f'after contact_settle_s; {self._slips} slips so far)', throttle_duration_sec=1.0)
        kind = _NUMBERS.sub('#', cause) if cause else ''
        if kind and kind != self._cause:
            self.get_logger().error(f'estimate invalid at stamp {stamp_ns}: {cause}')
            self.loop_stats.fault(f'estimate invalid: {cause}')
        elif not kind and self._cause:
            self.get_logger().info(f'estimate valid again at stamp {stamp_ns}')
            self.loop_stats.publish({'valid': 'True'})
        if kind != self._cause:
            self._cause = kind
            self.ticks_changed()


def main(args: list[str] | None = None) -> int:
    return run_node(names.ESTIMATOR_NODE, StateEstimatorNode, spin_events, args)


if __name__ == '__main__':
    raise SystemExit(main())
