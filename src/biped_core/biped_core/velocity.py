"""Velocity commands for the foot placement planner (/cmd_vel; docs/planner.md).

A command (vx, vy) [m/s] is in the heading frame: x forward along the torso's yaw, y to its
left. This robot has no hip yaw, so it cannot turn: angular z is ignored, and the heading is
wherever the gait's slow yaw drift takes it (the command turns with it).

What the planner follows, each tick, from the last request:
    limit    to [-max_backward, max_forward] x [-max_sideways, max_sideways], and to the speed
             whose steps stay in the reachable space of eq. (10) (reported when it clips)
    timeout  a request older than ``timeout_s`` (state stamps) counts as a stop
    ramp     toward it at ``max_accel_mps2`` per axis
Time comes from the stamps passed in only. Once the command followed has reached its target
it is steady: every later update returns it unchanged until the request goes stale, which a
compiled tick can follow without calling update (:meth:`steady`, :meth:`followed`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .config import VelocityConfig
from .errors import StateError


@dataclass(frozen=True, slots=True)
class Steady:
    """The command update() returns at every stamp until the request goes stale."""
    vx_mps: float
    vy_mps: float
    received_ns: int | None     # the request's stamp; None: it never goes stale (none, or stale)
    timeout_ns: float           # stale at a stamp more than this after received_ns


@dataclass(frozen=True, slots=True)
class CommandStatus:
    vx_mps: float          # the command followed this tick (heading frame)
    vy_mps: float
    clipped: str           # '' or what the limits changed in the last request
    stale: bool            # the last request is older than the timeout (a stop)


class VelocityCommand:
    def __init__(self, config: VelocityConfig) -> None:
        self._cfg = config
        self._reach_mps = math.inf
        self._raw = (0.0, 0.0)                  # the last request as sent
        self._requested = (0.0, 0.0)            # ... within the limits
        self._clipped = ''                      # ... and what the limits changed
        self._received_ns: int | None = None
        self._vx = self._vy = 0.0
        self._last_ns: int | None = None
        self._status: CommandStatus | None = None

    @property
    def request_mps(self) -> tuple[float, float]:
        """The last request as sent (linear x, y) [m/s]."""
        return self._raw

    def limit_to_reach(self, speed_mps: float) -> None:
        """The largest speed whose steps the reachable space of eq. (10) allows [m/s]."""
        self._reach_mps = speed_mps
        self._limit()

    def request(self, vx_mps: float, vy_mps: float, stamp_ns: int) -> None:
        """A command received at ``stamp_ns`` (the stamp of the state it arrived with)."""
        for name, value in (('linear.x', vx_mps), ('linear.y', vy_mps)):
            if not math.isfinite(value):
                raise StateError(f'cmd_vel.{name} = {value} is not finite; the last command '
                                 'stays in force')
        raw = (float(vx_mps), float(vy_mps))
        if raw != self._raw:                    # a repeated command only refreshes its stamp
            self._raw = raw
            self._limit()
        self._received_ns = stamp_ns

    def _limit(self) -> None:
        """The request within the limits, and what they changed ('' if nothing)."""
        cfg, reach = self._cfg, self._reach_mps
        vx, vy = self._raw
        forward, backward = min(cfg.max_forward_mps, reach), min(cfg.max_backward_mps, reach)
        sideways = min(cfg.max_sideways_mps, reach)
        lx = min(max(vx, -backward), forward)
        ly = min(max(vy, -sideways), sideways)
        notes = []
        if lx != vx:
            notes.append(f'linear.x {vx:+.3f} -> {lx:+.3f} m/s (allowed [{-backward:+.3f}, '
                         f'{forward:+.3f}])')
        if ly != vy:
            notes.append(f'linear.y {vy:+.3f} -> {ly:+.3f} m/s (allowed [{-sideways:+.3f}, '
                         f'{sideways:+.3f}])')
        self._requested, self._clipped = (lx, ly), '; '.join(notes)

    def steady(self) -> Steady | None:
        """After :meth:`update`: the command it will return unchanged at every later stamp
        until the request goes stale (while no request or limit comes), or None while it
        ramps."""
        status = self._status
        if status is None:
            return None
        received = self._received_ns
        target = (0.0, 0.0) if status.stale or received is None else self._requested
        if (self._vx, self._vy) != target:
            return None
        return Steady(self._vx, self._vy, None if status.stale else received,
                      self._cfg.timeout_s * 1e9)

    def followed(self, stamp_ns: int) -> None:
        """The steady command was followed through ``stamp_ns`` without update() (a compiled
        tick): the ramp's clock goes on from there."""
        if self._last_ns is None or stamp_ns > self._last_ns:
            self._last_ns = stamp_ns

    def update(self, stamp_ns: int) -> CommandStatus:
        """The command to follow at ``stamp_ns``."""
        cfg = self._cfg
        received = self._received_ns
        stale = received is not None and (stamp_ns - received) > cfg.timeout_s * 1e9
        target = (0.0, 0.0) if stale or received is None else self._requested
        dt = 0.0 if self._last_ns is None else max(stamp_ns - self._last_ns, 0) / 1e9
        self._last_ns = stamp_ns
        step = cfg.max_accel_mps2 * dt
        self._vx += min(max(target[0] - self._vx, -step), step)
        self._vy += min(max(target[1] - self._vy, -step), step)
        last = self._status                     # immutable: the same one while unchanged
        if last is None or last.vx_mps != self._vx or last.vy_mps != self._vy or \
                last.stale is not stale or last.clipped is not self._clipped:
            last = self._status = CommandStatus(self._vx, self._vy, self._clipped, stale)
        return last
