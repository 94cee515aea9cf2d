"""The core runner on the compiled message paths (message_path: compiled, biped_sim.paths_cycle)
equals the core runner on biped_core's Python stack (message_path: python, the reference)
bit for bit: every trace array (truth, estimate, the controller's internals), the
touchdowns, a fall and a fault with its words, on the estimate and on the true base."""
from __future__ import annotations

import numpy as np
import pytest

from biped_cli.stack import load_stack_config
from biped_core.compiled import available
from biped_core.errors import ConfigError
from biped_core.params import build
from biped_core.resources import default_config, default_urdf
from biped_sim.runner import CoreLoop
from biped_sim.scenario import ScenarioConfig

pytestmark = pytest.mark.skipif(not available(), reason='biped_native is not built '
                                '(`make setup`); only the Python cycle runs')

STACK = load_stack_config(default_config())


def run(message_path: str, duration_s: float, ground_truth: bool = False, **scenario):
    loop = CoreLoop(default_urdf(), STACK.sim, STACK.walking,
                    build(ScenarioConfig, {'duration_s': duration_s, **scenario}),
                    estimator=None if ground_truth else STACK.estimator,
                    message_path=message_path)
    return loop.run()


def assert_same(duration_s: float, ground_truth: bool = False, **scenario):
    python = run('python', duration_s, ground_truth, **scenario)
    compiled = run('compiled', duration_s, ground_truth, **scenario)
    a, b = python.trace.arrays(), compiled.trace.arrays()
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name
    assert [(t.time_s, t.side, t.swing_duration_s, t.position_world.tobytes())
            for t in python.touchdowns] == \
        [(t.time_s, t.side, t.swing_duration_s, t.position_world.tobytes())
         for t in compiled.touchdowns]
    assert (python.fell, python.fall_time_s, python.fault, python.sim_time_s) == \
        (compiled.fell, compiled.fall_time_s, compiled.fault, compiled.sim_time_s)
    return compiled


def test_a_commanded_pushed_walk_with_noise_is_the_same_to_the_bit():
    out = assert_same(4.0, **{'noise.enabled': True, 'push.enabled': True,
                              'push.time_s': 2.5, 'push.impulse_Ns': 8.0,
                              'command.profile_time_s': [0.5, 1.5, 3.0],
                              'command.profile_vx_mps': [0.3, 0.0, -0.2],
                              'command.profile_vy_mps': [0.0, 0.2, 0.0]})
    assert not out.fell and out.fault is None and len(out.touchdowns) >= 15
    assert out.trace.arrays()['estimate_position_world'].shape[0] == 4000


def test_on_the_true_base_and_with_delays_the_same_to_the_bit():
    out = assert_same(2.0, ground_truth=True, **{'delay.actuation_ms': 2.0,
                                                 'delay.sensing_ms': 1.0})
    assert not out.fell and out.fault is None


@pytest.mark.parametrize('ground_truth, impulse_Ns, direction_deg, cause', [
    (False, 40.0, 0.0, 'state estimate invalid'),
    (True, 30.0, 90.0, 'no torque within the effort limits keeps the stance foot pushing')])
def test_a_fault_ends_both_at_the_same_tick_in_the_same_words(ground_truth, impulse_Ns,
                                                              direction_deg, cause):
    out = assert_same(3.0, ground_truth, **{'push.enabled': True, 'push.time_s': 0.5,
                                            'push.impulse_Ns': impulse_Ns,
                                            'push.direction_deg': direction_deg})
    assert cause in out.fault and not out.fell


def test_a_fall_is_the_same():
    out = assert_same(3.0, ground_truth=True, **{'push.enabled': True, 'push.time_s': 0.5,
                                                 'push.impulse_Ns': 40.0,
                                                 'push.direction_deg': 0.0})
    assert out.fell and out.fault is None


def test_the_compiled_cycle_needs_compiled_backends_and_says_which():
    import dataclasses
    walking = dataclasses.replace(STACK.walking, controller=dataclasses.replace(
        STACK.walking.controller, backend='numpy'))
    with pytest.raises(ConfigError, match="backend is 'numpy'"):
        CoreLoop(default_urdf(), STACK.sim, walking, build(ScenarioConfig, {}),
                 estimator=STACK.estimator)
    with pytest.raises(ConfigError, match="message_path 'paths': one of compiled, python"):
        CoreLoop(default_urdf(), STACK.sim, STACK.walking, build(ScenarioConfig, {}),
                 message_path='paths')
    loop = CoreLoop(default_urdf(), STACK.sim, STACK.walking,
                    build(ScenarioConfig, {'duration_s': 0.01}))
    with pytest.raises(ConfigError, match='on_cycle'):
        loop.run(on_cycle=lambda state, cycle: None)


def test_the_compiled_cycle_records_the_estimate_it_was_given():
    out = run('compiled', 1.0)
    trace = out.trace.arrays()
    error = np.abs(trace['estimate_position_world'] - trace['base_position_world']).max()
    assert 0.0 < error < 0.01        # an estimate: near the truth, not the truth


def test_the_core_runner_follows_the_nodes_message_path():
    """`biped walk --mode core --set message_path=python` runs the reference cycle, as the
    nodes would; the default, the compiled one."""
    assert STACK.core_message_path == 'compiled'
    python = load_stack_config(default_config(), {'message_path': 'python'})
    assert python.core_message_path == 'python'


def test_a_frame_beyond_its_sensor_range_is_refused_in_the_references_words():
    """The estimator path refuses it; the reference explains (SensorFrame.check's words)."""
    stack = load_stack_config(default_config(), {'foot_force_range_n': 50.0})
    faults = []
    for message_path in ('python', 'compiled'):
        loop = CoreLoop(default_urdf(), stack.sim, stack.walking,
                        build(ScenarioConfig, {'duration_s': 1.0}), estimator=stack.estimator,
                        message_path=message_path)
        faults.append(loop.run().fault)
    assert faults[0] == faults[1] and 'beyond the sensor range 50' in faults[1]
