"""The nodes' compiled message paths (biped_native ``_paths``): one call per message.

Profiled in a running container, the Python around the kernels (decoding, the stamp
synchronizer, the checks, the state and output dataclasses, encoding) cost the control
process several times the kernels themselves (docs/realtime.md). With the compiled backends
(the default) the estimator and the controller hand each message's CDR bytes to one compiled
object that decodes it, synchronizes it by stamp, checks it, runs the kernel and encodes
the reply; the node keeps the wiring, the parameters, the logs and the diagnostics. The
Python of biped_core and biped_wire.cdr stays the reference (the numpy backends run it), and
``test/test_native_paths.py`` holds the two to the same bytes.

Failures whose message prints arrays as numpy does are detected by the compiled path and
explained here by the reference (RobotState.validate, SensorFrame.check and the guard's own
functions), so a message names a field exactly as the reference does.
"""
from __future__ import annotations

import numpy as np

from biped_core.compiled import gains, native
from biped_core.config import ControllerConfig
from biped_core.errors import BipedError, ConfigError
from biped_core.dynamics import BodyKinematics
from biped_core.estimator import StateEstimator
from biped_core.model import RobotModel
from biped_core.planner import SwingReference
from biped_core.guarded import check_swing_reference
from biped_core.safety import unsafe_torque
from biped_core.sensors import SensorFrame
from biped_core.side import Side
from biped_core.state import RobotState
from biped_core.tasks import TASK_NAMES

try:
    from biped_native import _paths
except ImportError as exc:          # not built: reported when asked for
    _paths, _IMPORT_ERROR = None, exc
else:
    _IMPORT_ERROR = None


def module():
    """biped_native._paths, or ConfigError saying how to build it."""
    native('the compiled message path')         # built, and against this Pinocchio
    if _paths is None:
        raise ConfigError(f'the compiled message path needs biped_native._paths, which is not '
                          f'installed ({_IMPORT_ERROR}); run `make setup`')
    return _paths


def wanted(message_path: str, backend_key: str, backend: str) -> bool:
    """Whether a node runs its compiled message path: ``message_path`` compiled, which runs
    the compiled kernel, so ``backend`` must be compiled too (else a ConfigError naming
    both: no silent fall-back to the reference)."""
    if message_path != 'compiled':
        return False
    if backend != 'compiled':
        raise ConfigError(f"message_path 'compiled' runs the compiled kernel, but {backend_key} "
                          f"is {backend!r}; set message_path: python to run the {backend} "
                          'reference')
    return True


def controller_path(model: RobotModel, config: ControllerConfig, commander: str,
                    timing_mode: str, introspection_every: int, status_names):
    m = module()
    cfg = m.ControllerPathConfig()
    cfg.joint_names = list(model.joint_names)
    cfg.actuated = [int(i) for i in model.actuated_index]
    cfg.actuated_names = list(model.actuated_names)
    cfg.commander = commander
    cfg.task_names = list(TASK_NAMES)
    cfg.status_names = list(status_names)
    cfg.lockstep = timing_mode == 'lockstep'
    cfg.planner_timeout_ns = round(config.safety.planner_timeout_s * 1e9)
    cfg.recovery_ns = round(config.safety.recovery_time_s * 1e9)
    cfg.damping_nm_per_radps = config.safe_damping_nm_per_radps
    cfg.introspection_every = introspection_every
    cfg.swing_names = [model.contact_frame_name[s] for s in Side]
    path = m.ControllerPath(model.model.saveToString(), model.contact_frame_id[Side.LEFT],
                            model.contact_frame_id[Side.RIGHT], model.limits.effort_nm, cfg)
    path.configure(gains(config))
    return path


def estimator_path(model: RobotModel, estimator: StateEstimator, timing_mode: str):
    m = module()
    cfg = m.EstimatorPathConfig()
    cfg.joint_names = list(model.joint_names)
    cfg.actuated = [int(i) for i in model.actuated_index]
    lower, upper = estimator.limits.bounds()
    cfg.lower, cfg.upper = lower.tolist(), upper.tolist()
    cfg.lockstep = timing_mode == 'lockstep'
    config = estimator.config
    cfg.max_gap_s = config.max_gap_s
    cfg.divergence_nis = config.divergence_nis
    cfg.divergence_time_s = config.divergence_time_s
    cfg.slip_limit = config.slip_limit
    return m.EstimatorPath(model.model.saveToString(), model.contact_frame_id[Side.LEFT],
                           model.contact_frame_id[Side.RIGHT], estimator.native_params(), cfg)


def planner_path(model: RobotModel, timing_mode: str, target_every: int = 1):
    """``target_every``: the foot target with every n-th plan (the fast tick's)."""
    m = module()
    cfg = m.PlannerPathConfig()
    cfg.target_every = target_every
    cfg.joint_names = list(model.joint_names)
    cfg.actuated = [int(i) for i in model.actuated_index]
    cfg.lockstep = timing_mode == 'lockstep'
    cfg.swing_names = [model.contact_frame_name[s] for s in Side]
    return m.PlannerPath(model.model.saveToString(), model.contact_frame_id[Side.LEFT],
                         model.contact_frame_id[Side.RIGHT], cfg)


def planner_inputs(path, n_joints: int) -> tuple[RobotState, BodyKinematics]:
    """The planner path's decoded frame as the planner takes it (fresh arrays)."""
    v, b = np.array(path.state_values), np.array(path.body_values)
    n = n_joints
    feet = {Side.LEFT: v[13 + 2 * n:16 + 2 * n], Side.RIGHT: v[16 + 2 * n:19 + 2 * n]}
    state = RobotState(path.stamp_ns, v[0:3], v[3:7], v[7:10], v[10:13], v[13:13 + n],
                       v[13 + n:13 + 2 * n], feet)
    return state, BodyKinematics(b[0:3], b[3:6], {Side.LEFT: b[6:9], Side.RIGHT: b[9:12]})


def state_of(values: np.ndarray, stamp_ns: int, n_joints: int) -> RobotState:
    """The controller path's state (``state_values``) as the reference's RobotState."""
    v = np.array(values)
    return RobotState(stamp_ns, v[0:3], v[3:7], v[7:10], v[10:13], v[13:13 + n_joints],
                      v[13 + n_joints:13 + 2 * n_joints], {})


def explain_controller(path, status: int, n_joints: int, effort_limit_nm: np.ndarray) -> str:
    """The reference's message for a check the controller path refused (EXPLAIN_*)."""
    m = module()
    try:
        if status == m.EXPLAIN_STATE:
            state_of(path.state_values, path.stamp_ns, n_joints).validate(n_joints)
        elif status == m.EXPLAIN_REFERENCE:
            p = np.array(path.plan_values)
            check_swing_reference(SwingReference(path.stamp_ns, Side.LEFT, p[:3], p[3:]))
        elif status == m.EXPLAIN_TORQUE:
            return unsafe_torque(np.array(path.torque), effort_limit_nm)
    except BipedError as exc:
        return str(exc)
    return (f'the compiled controller path refused the state of stamp {path.stamp_ns} '
            f'(check {status}) but the reference accepts it: a bug, please report it')


def explain_frame(path, stamp_ns: int, n_joints: int, estimator: StateEstimator) -> str:
    """The reference's message for a sensor frame the estimator path refused."""
    v = np.array(path.frame_values)
    n = n_joints
    frame = SensorFrame(stamp_ns, v[0:4], v[4:7], v[7:10], v[10:10 + n], v[10 + n:10 + 2 * n],
                        {Side.LEFT: v[10 + 2 * n:13 + 2 * n],
                         Side.RIGHT: v[13 + 2 * n:16 + 2 * n]})
    try:
        frame.check(estimator.limits)
    except BipedError as exc:
        return str(exc)
    return (f'the compiled estimator path refused the sensor frame of stamp {stamp_ns} but '
            'the reference accepts it: a bug, please report it')
