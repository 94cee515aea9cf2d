"""The compiled planner (biped_core.planner_compiled, biped_native planner_kernel.cpp) equals
the Python planner (biped_core.planner, the reference) to the bit, on every tick of closed-
loop walks: velocity commands forward, sideways and back (the H-LIP step, the station point,
the ramp), a push that makes the step-width limit and eq. (10)'s reach clip and carries the
robot beyond the station term's near zone, the paper's
sensor noise. Both planners are driven side by side inside the walk, with the same states,
kinematics and commands; the Python one's plan drives the robot."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from biped_cli.stack import load_stack_config
from biped_core.compiled import available
from biped_core.config import PlannerConfig
from biped_core.errors import ConfigError
from biped_core.params import build
from biped_core.planner import FootPlacementPlanner, PlannerOutput, step_width
from biped_core.planner_compiled import CompiledPlanner, planner_for
from biped_core.resources import default_config, default_urdf
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig

pytestmark = pytest.mark.skipif(not available(), reason='biped_native is not built '
                                '(`make setup`); the Python planner is the one in use')

FIELDS = [f.name for f in dataclasses.fields(PlannerOutput)]


class Twins:
    """Both planners on the same inputs; every output compared field by field, bit for bit."""

    def __init__(self, model, config: PlannerConfig) -> None:
        self.reference = FootPlacementPlanner(model, config)
        self.compiled = CompiledPlanner(model, config)
        self.velocity = self.reference.velocity
        self.ticks = self.clipped = self.touchdowns = 0

    def command(self, vx_mps: float, vy_mps: float, stamp_ns: int) -> None:
        self.reference.command(vx_mps, vy_mps, stamp_ns)
        self.compiled.command(vx_mps, vy_mps, stamp_ns)

    def update(self, state, body=None):
        want = self.reference.update(state, body)
        got = self.compiled.update(state, body)
        for name in FIELDS:
            a, b = getattr(want, name), getattr(got, name)
            if isinstance(a, np.ndarray):
                assert a.tobytes() == b.tobytes(), (state.stamp_ns, name, a, b)
            else:
                assert a == b and type(a) is type(b), (state.stamp_ns, name, a, b)
        self.ticks += 1
        self.clipped += want.target_clipped
        self.touchdowns += want.touchdown
        return want


def walk_twins(duration_s: float, **scenario) -> Twins:
    stack = load_stack_config(default_config())
    loop = CoreLoop(default_urdf(), stack.sim, stack.walking,
                    build(ScenarioConfig, {'duration_s': duration_s, **scenario}),
                    record_trace=False, estimator=stack.estimator, message_path='python')
    twins = Twins(loop.stack.model, stack.walking.planner)
    loop.stack.planner = twins
    result = loop.run()
    assert not result.fell and result.fault is None, result.fault
    return twins


def test_every_tick_of_a_commanded_walk_is_the_same_to_the_bit():
    twins = walk_twins(6.0, **{'command.profile_time_s': [0.5, 2.0, 3.5, 5.0],
                               'command.profile_vx_mps': [0.3, 0.0, -0.2, 0.0],
                               'command.profile_vy_mps': [0.0, 0.2, 0.0, -0.15]})
    assert twins.ticks == 6000 and twins.touchdowns >= 25


def test_every_tick_of_a_pushed_walk_with_noise_is_the_same_to_the_bit(monkeypatch):
    """The push (12 N s to the right, walking) makes the step-width limit and eq. (10)'s
    reach clip the target (the reach counted in the reference's projection)."""
    reach, station = FootPlacementPlanner._reachable, FootPlacementPlanner._station
    projected, far = [], []

    def counted(self, rx, ry, torso):
        out = reach(self, rx, ry, torso)
        projected.append(out[2])
        return out

    def counted_station(self, ax, ay):
        far.append(ax * ax + ay * ay > self._config.placement.station_near_m ** 2)
        return station(self, ax, ay)
    monkeypatch.setattr(FootPlacementPlanner, '_reachable', counted)
    monkeypatch.setattr(FootPlacementPlanner, '_station', counted_station)
    twins = walk_twins(3.0, **{'push.enabled': True, 'push.time_s': 1.0,
                               'push.impulse_Ns': 12.0, 'push.direction_deg': -90.0,
                               'noise.enabled': True})
    assert twins.ticks == 3000 and twins.clipped > sum(projected) > 50
    assert sum(far) > 100          # the push carried the robot past station_near_m


def test_the_step_width_saturation_is_the_same_function():
    rng = np.random.default_rng(0)
    from biped_core.compiled import native
    kernel = native('planner backend')
    for demanded, least, margin in rng.uniform([-0.3, 0.0, -0.01], [0.3, 0.2, 0.1], (2000, 3)):
        assert kernel.step_width(demanded, least, margin) == step_width(demanded, least, margin)


def test_the_backend_is_chosen_by_the_config(robot):
    assert isinstance(planner_for(robot, PlannerConfig()), CompiledPlanner)
    assert isinstance(planner_for(robot, build(PlannerConfig, {'planner_backend': 'python'})),
                      FootPlacementPlanner)
    with pytest.raises(ConfigError, match='backend'):
        build(PlannerConfig, {'planner_backend': 'numba'})
