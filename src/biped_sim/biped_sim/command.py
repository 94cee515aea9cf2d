"""The scenario's velocity command over time (``command.*``): what an operator's /cmd_vel
says at each moment, and the windows in which its tracking is measured.

A constant command (``vx_mps``, ``vy_mps``) starts at ``start_time_s``; a profile is a list of
steps: from ``profile_time_s[i]`` on, the command is (``profile_vx_mps[i]``,
``profile_vy_mps[i]``). The planner ramps between them (biped_core.velocity).
"""
from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from biped_core.errors import ConfigError
from biped_core.quaternion import yaws_of_xyzw

from .scenario import CommandConfig


@dataclass(frozen=True)
class CommandSchedule:
    times_s: tuple[float, ...]             # step times, increasing
    vx_mps: tuple[float, ...]
    vy_mps: tuple[float, ...]
    settle_s: float

    @classmethod
    def from_config(cls, config: CommandConfig) -> CommandSchedule:
        times, vx, vy = config.profile_time_s, config.profile_vx_mps, config.profile_vy_mps
        if not (len(times) == len(vx) == len(vy)):
            raise ConfigError(f'command.profile_time_s, profile_vx_mps and profile_vy_mps need '
                              f'one value per step; got {len(times)}, {len(vx)} and {len(vy)}')
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ConfigError(f'command.profile_time_s must increase; got {list(times)}')
        if times and (config.vx_mps or config.vy_mps):
            raise ConfigError(f'command: a profile ({len(times)} steps) and a constant command '
                              f'(vx_mps {config.vx_mps:g}, vy_mps {config.vy_mps:g}) at once; '
                              'give one of them')
        if not times and (config.vx_mps or config.vy_mps):
            times, vx, vy = (config.start_time_s,), (config.vx_mps,), (config.vy_mps,)
        return cls(tuple(times), tuple(vx), tuple(vy), config.settle_s)

    @property
    def active(self) -> bool:
        """Any command at all (else the robot keeps its station, the paper's walk)."""
        return bool(self.times_s)

    def at(self, time_s: float) -> tuple[float, float]:
        """The commanded (vx, vy) [m/s] at ``time_s``."""
        i = bisect.bisect_right(self.times_s, time_s) - 1
        return (0.0, 0.0) if i < 0 else (self.vx_mps[i], self.vy_mps[i])

    def sample(self, times_s: np.ndarray) -> np.ndarray:
        """(N, 2) commands at ``times_s``."""
        table = np.array([(0.0, 0.0), *zip(self.vx_mps, self.vy_mps)])
        return table[np.searchsorted(self.times_s, times_s, side='right')]

    def settled(self, times_s: np.ndarray) -> np.ndarray:
        """Mask of the times at least ``settle_s`` after the last change of the command."""
        changes = np.array((0.0, *self.times_s))
        last = changes[np.searchsorted(self.times_s, times_s, side='right')]
        return times_s - last >= self.settle_s


STRIDE_S = 0.4          # velocities are averaged over one stride (two steps) for the figure


def heading_velocity(arrays: dict[str, np.ndarray]) -> np.ndarray:
    """(N, 2) true CoM velocity in the heading frame (x along the torso's yaw) [m/s]."""
    v = arrays['com_velocity_world']
    yaw = yaws_of_xyzw(arrays['base_quat_xyzw'])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], axis=1)


def velocity_tracking(arrays: dict[str, np.ndarray], schedule: CommandSchedule
                      ) -> dict | None:
    """How the true CoM velocity followed the command (heading frame), over the settled
    ticks (``settle_s`` after each change, biped_sim.command): ``steady_error_mps`` is the
    norm of the mean velocity error there, and each command step gets its mean velocity.
    None without a command."""
    t = arrays['time_s']
    if not schedule.active or t.size == 0:
        return None
    command, actual = schedule.sample(t), heading_velocity(arrays)
    settled = schedule.settled(t)
    error = actual[settled] - command[settled]
    steps = []
    bounds = (*schedule.times_s, np.inf)
    for i, start in enumerate(schedule.times_s):
        window = settled & (t >= start) & (t < bounds[i + 1])
        mean = actual[window].mean(axis=0).tolist() if window.any() else None
        steps.append({'from_s': start, 'command_mps': [schedule.vx_mps[i], schedule.vy_mps[i]],
                      'settled_ticks': int(window.sum()), 'mean_velocity_mps': mean,
                      'error_mps': (None if mean is None else float(np.hypot(
                          mean[0] - schedule.vx_mps[i], mean[1] - schedule.vy_mps[i])))})
    return {'frame': 'heading (x along the torso yaw)', 'settle_s': schedule.settle_s,
            'settled_ticks': int(settled.sum()),
            'steady_error_mps': (float(np.linalg.norm(error.mean(axis=0))) if error.size
                                 else None),
            'steps': steps}
