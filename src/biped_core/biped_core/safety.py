"""Safe mode: what the controller and a robot driver command when their inputs are bad,
stale or missing (docs/safety.md).

The safe command is joint damping, tau = -d * q_dot, clipped to the effort limits, and zero
for any joint whose velocity is not finite. Zero torque would let the legs fold at full
speed; damping makes the robot sit down slowly, and it is computable from the joint
velocities alone (a driver has them even when the controller is gone). A
:class:`SafetySupervisor` holds the mode: any fault enters it at once; it is left only after
valid input has been seen continuously for ``recovery_s``. Time is passed in (stamps, or a
driver's monotonic clock), never read here, so a lock-step run is reproducible.

Two users: the controller's side, biped_core.guarded (it checks its inputs and its own
torque), and :class:`DriverSafety` here (a driver's side: whom it obeys, a watchdog on the
commands, the safe command while they are missing). This module needs neither the
controller nor the planner: a driver's safety loads no WBOS.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .config import DriverSafetyConfig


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


def unsafe_torque(torque_nm: np.ndarray, effort_limit_nm: np.ndarray) -> str:
    """Why a torque may not be sent (command_is_safe refused it)."""
    return f'WBOS torque {torque_nm} is not finite or exceeds the limits {effort_limit_nm}'


def command_source_name(source: str, token: str = '') -> str:
    """What a command of ``source`` names itself (its header.frame_id): the source, with its
    token when there is one."""
    return f'{source}/{token}' if token else source


class CommandAuthority:
    """Only one node commands the robot: commands are accepted from ``source`` alone (the
    commander names itself in the message, e.g. ``header.frame_id``). Every other source is
    counted. Not security (SROS2 is): it stops an accidental second commander. What the
    middleware's graph shows (other publishers, two endpoints named as the source) is the
    driver's to watch (biped_ros.driver_io.CommandGraph), which calls :meth:`hold`."""

    def __init__(self, source: str, token: str = '') -> None:
        self.source = source
        self.token = token
        self._expected = command_source_name(source, token)
        self.rejected: dict[str, int] = {}
        self.impostor = ''           # why the robot is held safe: two claim to be the source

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

    def hold(self, cause: str) -> None:
        """Hold the robot safe while ``cause`` lasts ('' releases it): the driver's view of
        the graph says more than one commander claims to be the source (biped_ros.driver_io
        CommandGraph), and which one commands cannot be told."""
        self.impostor = cause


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
