"""Safe mode: what the controller and a robot driver command when their inputs are bad,
stale or missing (docs/safety.md).

The safe command is joint damping, tau = -d * q_dot, clipped to the effort limits, and zero
for any joint whose velocity is not finite. Zero torque would let the legs fold at full
speed; damping makes the robot sit down slowly, and it is computable from the joint
velocities alone (a driver has them even when the controller is gone). A
:class:`SafetySupervisor` holds the mode: any fault enters it at once; it is left only after
valid input has been seen continuously for ``recovery_s``. Time is passed in (stamps, or a
driver's monotonic clock), never read here, so a lock-step run is reproducible.

Two users: :class:`GuardedController` (the controller's side: checks its inputs and its own
torque) and :class:`DriverSafety` (a driver's side: whom it obeys, a watchdog on the
commands, the safe command while they are missing).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .config import ControllerConfig, DriverSafetyConfig
from .controller import ControlOutput, WbosController
from .dynamics import BodyKinematics
from .errors import BipedError, ControlError, StateError
from .model import RobotModel
from .planner import SwingReference
from .state import RobotState, any_non_finite


def damping_torque(joint_velocity_radps: np.ndarray, damping_nm_per_radps: float,
                   effort_limit_nm: np.ndarray) -> np.ndarray:
    """Safe-mode torque [N m]: -d q_dot, clipped to +-limit; 0 where q_dot is not finite."""
    v = np.asarray(joint_velocity_radps, dtype=float)
    limit = np.asarray(effort_limit_nm, dtype=float)
    if v.shape != limit.shape:
        return np.zeros(limit.shape)
    tau = np.where(np.isfinite(v), -damping_nm_per_radps * np.nan_to_num(v), 0.0)
    return np.clip(tau, -limit, limit)


def command_is_safe(torque_nm: np.ndarray, effort_limit_nm: np.ndarray) -> bool:
    """A command may be sent: right size, finite, within the limits. (This runs every tick:
    one reduction instead of three; a NaN makes the max NaN, which fails the comparison.)"""
    t = np.asarray(torque_nm, dtype=float)
    return t.shape == np.shape(effort_limit_nm) and \
        bool(float(np.max(np.abs(t) - effort_limit_nm)) <= 0.0)


@dataclass
class SafetyEvent:
    time_ns: int
    entered: bool                 # True: entered safe mode; False: left it
    cause: str


@dataclass
class SafetySupervisor:
    """NORMAL <-> SAFE with a recovery time. ``fault`` and ``valid`` take the current time."""

    recovery_ns: int
    safe: bool = False
    cause: str = ''
    events: list[SafetyEvent] = field(default_factory=list)
    _valid_since_ns: int | None = None

    def fault(self, cause: str, now_ns: int) -> bool:
        """Enter (or stay in) safe mode; True if this call entered it."""
        self._valid_since_ns = None
        entered = not self.safe
        if entered:
            self.events.append(SafetyEvent(now_ns, True, cause))
        self.safe, self.cause = True, cause
        return entered

    def valid(self, now_ns: int) -> bool:
        """Valid input seen now; True if this call left safe mode."""
        if not self.safe:
            return False
        if self._valid_since_ns is None:
            self._valid_since_ns = now_ns
        if now_ns - self._valid_since_ns < self.recovery_ns:
            return False
        self.safe, self._valid_since_ns = False, None
        self.events.append(SafetyEvent(now_ns, False, f'valid input for '
                                       f'{self.recovery_ns / 1e9:.3f} s after: {self.cause}'))
        self.cause = ''
        return True


class Watchdog:
    """Expires when ``feed`` has not been called for ``timeout_ns``."""

    def __init__(self, timeout_ns: int) -> None:
        self.timeout_ns = timeout_ns
        self.last_ns: int | None = None

    def feed(self, now_ns: int) -> None:
        self.last_ns = now_ns

    def expired(self, now_ns: int) -> bool:
        return self.last_ns is not None and now_ns - self.last_ns > self.timeout_ns

    def age_ns(self, now_ns: int) -> int | None:
        return None if self.last_ns is None else now_ns - self.last_ns


@dataclass(slots=True)
class GuardedOutput:
    stamp_ns: int
    torque_nm: np.ndarray            # what to send: WBOS torque, or the safe torque
    safe: bool
    cause: str                       # why safe ('' when not)
    entered: bool                    # this tick entered safe mode
    left: bool                       # this tick left it
    control: ControlOutput | None    # the WBOS output when it was computed

    @property
    def kinematics(self) -> BodyKinematics | None:
        """CoM and ankle points of the state, when the controller computed them."""
        return None if self.control is None else self.control.body


class GuardedController:
    """The WBOS controller behind input checks and the safe mode.

    Checked every tick: the stamp moves forward, the state is finite, of the right size,
    with a unit quaternion (RobotState.validate), a swing reference exists, is finite and not
    older than ``planner_timeout_s`` (planner silent), and the WBOS torque is finite and
    within the limits. Any failure commands the damping torque and enters safe mode, left
    after ``recovery_time_s`` of valid input. Whatever happens, the torque returned is finite
    and within the effort limits.
    """

    def __init__(self, model: RobotModel, config: ControllerConfig) -> None:
        self.controller = WbosController(model, config)
        safety = config.safety
        self._limit = model.limits.effort_nm
        self._damping = safety.damping_nm_per_radps
        self._planner_timeout_ns = round(safety.planner_timeout_s * 1e9)
        self._n_joints = len(model.joint_names)
        self._actuated = np.array([model.joint_names.index(n) for n in model.actuated_names])
        self.supervisor = SafetySupervisor(round(safety.recovery_time_s * 1e9))
        self._last_stamp_ns: int | None = None

    def safe_torque(self, joint_velocity_radps: np.ndarray | None) -> np.ndarray:
        v = None if joint_velocity_radps is None else np.asarray(joint_velocity_radps, float)
        if v is None or v.shape != (self._n_joints,):
            return np.zeros(self._limit.shape)
        return damping_torque(v[self._actuated], self._damping, self._limit)

    def reject(self, stamp_ns: int, cause: str,
               joint_velocity_radps: np.ndarray | None = None) -> GuardedOutput:
        """An input that could not even be decoded: safe torque."""
        entered = self.supervisor.fault(cause, stamp_ns)
        return GuardedOutput(stamp_ns, self.safe_torque(joint_velocity_radps), True, cause,
                             entered, False, None)

    def compute(self, state: RobotState, reference: SwingReference | None) -> GuardedOutput:
        stamp = state.stamp_ns
        try:
            self._check(state, reference)
            out = self.controller.compute(state, reference)
            if not command_is_safe(out.torque_nm, self._limit):
                raise ControlError(unsafe_torque(out.torque_nm, self._limit))
        except BipedError as exc:
            return self.reject(stamp, str(exc), state.joint_velocity_radps)
        finally:
            if self._last_stamp_ns is None or stamp > self._last_stamp_ns:
                self._last_stamp_ns = stamp
        left = self.supervisor.valid(stamp)
        if self.supervisor.safe:
            return GuardedOutput(stamp, self.safe_torque(state.joint_velocity_radps), True,
                                 self.supervisor.cause, False, False, out)
        return GuardedOutput(stamp, out.torque_nm, False, '', False, left, out)

    def _check(self, state: RobotState, reference: SwingReference | None) -> None:
        last = self._last_stamp_ns
        if last is not None and state.stamp_ns <= last:
            raise StateError(f'state stamp {state.stamp_ns} ns does not move forward (last '
                             f'{last} ns): stale or reordered input')
        state.validate(self._n_joints)
        if reference is None:
            raise StateError('no swing reference from the planner yet')
        age = state.stamp_ns - reference.stamp_ns
        if age > self._planner_timeout_ns:
            raise StateError(f'planner silent: the newest swing reference is {age / 1e6:.1f} '
                             f'ms older than the state (limit '
                             f'{self._planner_timeout_ns / 1e6:.1f} ms)')
        check_swing_reference(reference)


def check_swing_reference(reference: SwingReference) -> None:
    """Raise StateError naming a swing reference field that is not 3 finite values."""
    position, velocity = reference.swing_position_world, reference.swing_velocity_world
    if np.shape(position) == (3,) and np.shape(velocity) == (3,) and \
            not any_non_finite(np.concatenate((position, velocity))):
        return
    for name in ('swing_position_world', 'swing_velocity_world'):
        value = getattr(reference, name)
        if np.shape(value) != (3,) or not np.all(np.isfinite(value)):
            raise StateError(f'swing reference {name} must be 3 finite values, got {value}')


def unsafe_torque(torque_nm: np.ndarray, effort_limit_nm: np.ndarray) -> str:
    """Why a torque may not be sent (command_is_safe refused it)."""
    return f'WBOS torque {torque_nm} is not finite or exceeds the limits {effort_limit_nm}'


class CommandAuthority:
    """Only one node commands the robot: commands are accepted from ``source`` alone (the
    commander names itself in the message, e.g. ``header.frame_id``). Every other source is
    counted; other nodes seen publishing commands are kept as ``foreign``. Not security
    (SROS2 is): it stops an accidental second commander."""

    def __init__(self, source: str, token: str = '') -> None:
        self.source = source
        self.token = token
        self._expected = f'{source}/{token}' if token else source
        self.rejected: dict[str, int] = {}
        self.foreign: set[str] = set()
        self.impostor = ''           # why the robot is held safe: two claim to be the source
        self._claimed = False

    def accepts(self, source: str) -> bool:
        if source == self._expected:
            return True
        self.rejected[source] = self.rejected.get(source, 0) + 1
        return False

    def invalid(self) -> None:
        """A command that could not be used (malformed, wrong joints, not finite)."""
        self.rejected['invalid'] = self.rejected.get('invalid', 0) + 1

    def first_rejection(self, source: str) -> bool:
        """True on the first rejected command of ``source`` (report it once)."""
        return self.rejected.get(source, 0) == 1

    def new_foreign(self, publishers: set[str]) -> list[str]:
        """Publishers of the command topic other than the source, not reported before."""
        new = sorted(publishers - {self.source} - self.foreign)
        self.foreign.update(new)
        return new

    def claimants(self, count: int) -> str:
        """``count`` publisher endpoints are named as the source: more than one is reported
        (the text returned, once per episode). Without a token it also holds the robot in its
        safe state while it lasts (which one commands cannot be told); with a token the
        impostor's commands are rejected anyway, and a killed controller's endpoint, which
        lingers in the graph for its lease after a restart, must not stop the robot."""
        if count <= 1:
            self.impostor, self._claimed = '', False
            return ''
        if self._claimed:
            return ''
        self._claimed = True
        text = (f'{count} publishers of /joint_commands are named {self.source!r}: another '
                'stack in this ROS domain, an impostor, or a restarted controller\'s old '
                'endpoint')
        self.impostor = '' if self.token else text
        return text + ('' if not self.impostor else ': safe mode while it lasts')


@dataclass(slots=True)
class DriverOutput:
    torque_nm: np.ndarray            # what the actuators get: the command, or damping
    safe: bool
    cause: str                       # why safe ('' when not)
    entered: bool                    # this tick entered safe mode
    left: bool                       # this tick left it


class DriverSafety:
    """A robot driver's side of safety, the same for the simulator bridge and hardware.

    Each tick the driver passes its clock and the command it has (None when the command it
    waited for did not come). Safe mode, with joint damping, is entered when there is no
    command or the last valid one is older than ``command_watchdog_s`` (shorter gaps keep
    the last command: a passive-foot biped falls in damping, so a latency spike must not
    trip it), and left after ``command_recovery_s`` of valid commands. The clock is the
    driver's: simulated time in lock-step (reproducible), a monotonic clock in real time.
    """

    def __init__(self, config: DriverSafetyConfig, effort_limit_nm: np.ndarray) -> None:
        self.config = config
        self.authority = CommandAuthority(config.command_source, config.command_token)
        self.watchdog = Watchdog(round(config.command_watchdog_s * 1e9))
        self.supervisor = SafetySupervisor(round(config.command_recovery_s * 1e9))
        self._limit = np.asarray(effort_limit_nm, dtype=float)

    def feed(self, now_ns: int) -> None:
        """A valid command arrived at ``now_ns``."""
        self.watchdog.feed(now_ns)

    def decide(self, now_ns: int, command_nm: np.ndarray | None,
               joint_velocity_radps: np.ndarray, missing: str = 'no command') -> DriverOutput:
        """The torque to apply now. ``command_nm`` None: the expected command is missing
        (``missing`` says why); ``joint_velocity_radps`` of the actuated joints."""
        cause = missing if command_nm is None else self.authority.impostor
        if not cause and self.watchdog.expired(now_ns):
            age_ms = (self.watchdog.age_ns(now_ns) or 0) / 1e6
            cause = (f'no valid command for {age_ms:.1f} ms (watchdog '
                     f'{self.watchdog.timeout_ns / 1e6:.0f} ms)')
        if cause:
            entered, left = self.supervisor.fault(cause, now_ns), False
        else:
            entered, left = False, self.supervisor.valid(now_ns)
        if self.supervisor.safe:
            return DriverOutput(damping_torque(joint_velocity_radps,
                                               self.config.safe_damping_nm_per_radps,
                                               self._limit),
                                True, self.supervisor.cause, entered, left)
        return DriverOutput(np.asarray(command_nm, dtype=float), False, '', entered, left)
