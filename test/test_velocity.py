"""Velocity commands (/cmd_vel): the command follower (limits, ramp, timeout), the
scenario's schedule, the H-LIP step of the planner, and closed-loop tracking on the estimate
with the paper's sensor noise (core runner; over DDS in test_velocity_dds.py)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from biped_cli.stack import load_stack_config
from biped_core.config import PlannerConfig, VelocityConfig
from biped_core.errors import ConfigError, StateError
from biped_core.model import GRAVITY_MPS2
from biped_core.params import build
from biped_core.planner import FootPlacementPlanner
from biped_core.resources import default_config, default_urdf
from biped_core.side import Side
from biped_core.velocity import VelocityCommand
from biped_sim.command import CommandSchedule, heading_velocity, velocity_tracking
from biped_sim.plant import MujocoSim
from biped_sim.report import summarize
from biped_sim.runner import CoreLoop
from biped_sim.scenario import CommandConfig, ScenarioConfig

MS = 1_000_000


def follower(**overrides) -> VelocityCommand:
    return VelocityCommand(build(VelocityConfig, overrides))


# --- the command follower -------------------------------------------------------------------
def test_the_command_ramps_at_the_acceleration_limit():
    cmd = follower(max_accel_mps2=0.25, timeout_s=10.0)
    cmd.update(0)
    cmd.request(0.3, -0.1, 0)
    status = [cmd.update(k * MS) for k in range(1, 2001)]          # 2 s of 1 ms ticks
    vx = np.array([s.vx_mps for s in status])
    assert vx[399] == pytest.approx(0.1, abs=1e-9)                  # 0.4 s x 0.25 m/s^2
    assert np.all(np.diff(vx) <= 0.25e-3 + 1e-12) and vx[-1] == pytest.approx(0.3)
    assert status[-1].vy_mps == pytest.approx(-0.1) and not status[-1].clipped


def test_a_command_beyond_the_limits_is_clipped_and_says_so():
    cmd = follower(max_forward_mps=0.6, max_sideways_mps=0.4, max_accel_mps2=10.0, timeout_s=10.0)
    cmd.request(0.9, -0.5, 0)
    status = [cmd.update(k * MS) for k in range(200)][-1]
    assert (status.vx_mps, status.vy_mps) == pytest.approx((0.6, -0.4))
    assert 'linear.x +0.900 -> +0.600' in status.clipped and 'allowed [-0.400, +0.600]' \
        in status.clipped
    assert 'linear.y -0.500 -> -0.400' in status.clipped
    cmd.request(-0.9, 0.0, 200 * MS)                                 # backward has its own
    assert cmd.update(400 * MS).vx_mps == pytest.approx(-0.4)
    assert cmd.update(401 * MS).clipped.startswith('linear.x -0.900 -> -0.400')


def test_the_reachable_space_lowers_the_limits():
    cmd = follower(max_forward_mps=2.0, max_accel_mps2=10.0)
    cmd.limit_to_reach(0.7)
    cmd.request(1.5, 0.0, 0)
    assert [cmd.update(k * MS) for k in range(300)][-1].vx_mps == pytest.approx(0.7)


def test_a_stale_command_ramps_to_a_stop():
    cmd = follower(timeout_s=0.5, max_accel_mps2=1.0)
    cmd.update(0)
    cmd.request(0.2, 0.0, 0)
    assert cmd.update(400 * MS).vx_mps == pytest.approx(0.2) and not cmd.update(500 * MS).stale
    later = [cmd.update(k * MS) for k in range(501, 1000)]
    assert later[0].stale and later[-1].vx_mps == 0.0
    cmd.request(0.1, 0.0, 1000 * MS)                                 # a fresh one resumes
    assert not cmd.update(1001 * MS).stale


def test_steady_says_what_update_returns_until_the_request_goes_stale():
    """steady(): None while the command ramps; once it is at its target, the command every
    later update returns, with the stamp where the request goes stale (none without a
    request, and none once stale); followed(): the ramp's clock goes on from a stamp
    planned without update (a compiled tick)."""
    cmd = follower(max_accel_mps2=1.0, timeout_s=0.5)
    assert cmd.steady() is None                              # no update yet
    cmd.update(0)
    held = cmd.steady()
    assert (held.vx_mps, held.vy_mps, held.received_ns) == (0.0, 0.0, None)
    cmd.request(0.1, 0.0, 0)
    assert cmd.update(50 * MS).vx_mps == pytest.approx(0.05) and cmd.steady() is None
    cmd.update(100 * MS)
    held = cmd.steady()
    assert (held.vx_mps, held.received_ns, held.timeout_ns) == (0.1, 0, 0.5e9)
    for stamp in range(150 * MS, 501 * MS, 50 * MS):         # steady up to the bound
        assert cmd.update(stamp).vx_mps == 0.1
    assert not cmd.update(500 * MS).stale and cmd.update(500 * MS + 1).stale
    assert cmd.steady() is None                              # stale: it ramps down
    cmd.update(700 * MS)
    assert cmd.update(700 * MS).vx_mps == 0.0 and cmd.steady().received_ns is None
    cmd.followed(800 * MS)                   # planned to 800 ms elsewhere, steady at 0
    cmd.request(0.3, 0.0, 800 * MS)
    assert cmd.update(850 * MS).vx_mps == pytest.approx(0.05)     # 1 m/s^2 x 50 ms, not x 150
    cmd.followed(820 * MS)                   # never back in time
    assert cmd.update(900 * MS).vx_mps == pytest.approx(0.1)


@pytest.mark.parametrize('vx,vy,field', [(math.nan, 0.0, 'linear.x'),
                                         (0.0, math.inf, 'linear.y')])
def test_a_non_finite_command_is_rejected_naming_the_field(vx, vy, field):
    cmd = follower(max_accel_mps2=10.0)
    cmd.update(0)
    cmd.request(0.2, 0.0, 0)
    with pytest.raises(StateError, match=f'cmd_vel.{field} = .* is not finite'):
        cmd.request(vx, vy, 10 * MS)
    assert cmd.update(100 * MS).vx_mps == pytest.approx(0.2)         # the last one holds


# --- the scenario's schedule ----------------------------------------------------------------
def test_the_schedule_steps_through_the_profile_and_marks_the_settled_ticks():
    config = build(CommandConfig, {'profile_time_s': [1.0, 3.0], 'profile_vx_mps': [0.3, 0.0],
                                   'profile_vy_mps': [0.0, 0.2], 'settle_s': 0.5})
    schedule = CommandSchedule.from_config(config)
    assert schedule.at(0.5) == (0.0, 0.0) and schedule.at(1.0) == (0.3, 0.0)
    assert schedule.at(2.999) == (0.3, 0.0) and schedule.at(10.0) == (0.0, 0.2)
    t = np.array([0.2, 0.6, 1.2, 1.6, 3.4, 3.6])
    np.testing.assert_array_equal(schedule.sample(t)[:, 0], [0, 0, 0.3, 0.3, 0, 0])
    np.testing.assert_array_equal(schedule.settled(t), [False, True, False, True, False, True])


def test_a_constant_command_starts_at_its_start_time():
    schedule = CommandSchedule.from_config(build(CommandConfig, {'vy_mps': -0.2,
                                                                 'start_time_s': 4.0}))
    assert schedule.active and schedule.at(3.9) == (0.0, 0.0) and schedule.at(4.0) == (0.0, -0.2)
    assert not CommandSchedule.from_config(CommandConfig()).active


@pytest.mark.parametrize('values,message', [
    ({'profile_time_s': [1.0, 2.0], 'profile_vx_mps': [0.1], 'profile_vy_mps': [0.0, 0.0]},
     'one value per step; got 2, 1 and 2'),
    ({'profile_time_s': [2.0, 1.0], 'profile_vx_mps': [0.1, 0.2],
      'profile_vy_mps': [0.0, 0.0]}, r'must increase; got \[2.0, 1.0\]'),
    ({'profile_time_s': [1.0], 'profile_vx_mps': [0.1], 'profile_vy_mps': [0.0],
      'vx_mps': 0.3}, 'a profile .* and a constant command .* at once'),
])
def test_an_inconsistent_schedule_is_refused_naming_it(values, message):
    with pytest.raises(ConfigError, match=message):
        CommandSchedule.from_config(build(CommandConfig, values))


def test_a_profile_list_has_any_length_but_a_sized_list_keeps_its_own():
    assert len(build(CommandConfig, {'profile_time_s': [1.0, 2.0, 3.0]}).profile_time_s) == 3
    with pytest.raises(ConfigError, match='expected a list of 3 numbers'):
        build(ScenarioConfig, {'model_error.torso_com_offset_m': [0.01]})
    with pytest.raises(ConfigError, match=r'profile_vx_mps.*out of range'):
        build(CommandConfig, {'profile_vx_mps': [3.0]})


# --- the planner's step ---------------------------------------------------------------------
@pytest.fixture(scope='module')
def standing(urdf_path, stack_config):
    return MujocoSim(urdf_path, stack_config.sim).reset()


def test_a_command_moves_the_target_by_the_h_lip_step_and_zero_is_eq_9(robot, standing):
    """rho = xi + lambda (xi_dot - v_0) + T v / 2, v_0 = v (w T / 2) coth(w T / 2); the same
    state with and without a command differs by exactly that, the station point's move and
    the damping's -k_v v (no yaw error at the start)."""
    overrides = {'velocity.max_accel_mps2': 10.0, 'velocity.step_time_s': 0.2}
    moving, still = (FootPlacementPlanner(robot, build(PlannerConfig, overrides))
                     for _ in range(2))
    for p in (moving, still):
        p.update(dataclasses.replace(standing, stamp_ns=0,
                                     foot_force_sole={s: np.zeros(3) for s in Side}))
    moving.command(0.3, 0.0, 0)
    state = dataclasses.replace(standing, stamp_ns=100 * MS,
                                foot_force_sole={s: np.zeros(3) for s in Side})
    a, b = moving.update(state), still.update(state)
    assert a.command.vx_mps == pytest.approx(0.3) and b.command.vx_mps == 0.0
    omega = math.sqrt(GRAVITY_MPS2 / (a.com_position_world[2] - a.foot_target_world[2]))
    half = 0.1
    v0 = 0.3 * omega * half / math.tanh(omega * half)
    placement = build(PlannerConfig, {}).placement
    home_shift = 0.3 * 0.1                     # the station point moved with the command
    expected = (-v0 / omega + half * 0.3 - placement.station_gain * home_shift
                - placement.station_damping_s * 0.3)      # the damping acts on v - v_cmd
    assert a.foot_target_world[0] - b.foot_target_world[0] == pytest.approx(expected, abs=1e-9)
    assert a.foot_target_world[1] == pytest.approx(b.foot_target_world[1], abs=1e-12)


# --- closed loop (core runner, on the estimate, with the paper's sensor noise) --------------
def walk(duration_s: float, **scenario) -> tuple[dict, dict]:
    stack = load_stack_config(default_config(), scenario.pop('stack', {}))
    scen = build(ScenarioConfig, {'duration_s': duration_s, 'noise.enabled': True, **scenario})
    result = CoreLoop(default_urdf(), stack.sim, stack.walking, scen,
                      estimator=stack.estimator).run()
    assert not result.fell and result.fault is None, result.fault
    return summarize(result), result.trace.arrays()


@pytest.mark.parametrize('vx,vy', [(0.4, 0.0), (0.0, 0.2)])
def test_the_robot_walks_at_the_commanded_velocity(vx, vy):
    report, arrays = walk(14.0, **{'command.vx_mps': vx, 'command.vy_mps': vy,
                                   'command.start_time_s': 1.0, 'command.settle_s': 6.0})
    tracking = report['velocity_tracking']
    assert tracking['settled_ticks'] == 7000
    assert tracking['steady_error_mps'] <= 0.05, tracking
    travelled = arrays['com_world'][-1, :2] - arrays['com_world'][0, :2]
    assert np.hypot(*travelled) > 0.7 * math.hypot(vx, vy) * 13.0


def test_the_heading_is_held_by_foot_placement_while_walking_sideways():
    """No hip yaw: sideways steps turn the robot (the hip roll-pitch product), unless the
    placement holds the heading."""
    yaw_end = {}
    for gain in (0.0, 0.2):
        _, arrays = walk(12.0, **{'command.vy_mps': 0.2, 'command.start_time_s': 1.0,
                                  'stack': {'placement.heading_gain': gain}})
        q = arrays['base_quat_xyzw'][-1000:]
        yaw = np.arctan2(2 * (q[:, 3] * q[:, 2] + q[:, 0] * q[:, 1]),
                         1 - 2 * (q[:, 1] ** 2 + q[:, 2] ** 2))
        yaw_end[gain] = abs(float(np.degrees(yaw.mean())))
    assert yaw_end[0.2] < 15.0 and yaw_end[0.0] > 1.5 * yaw_end[0.2], yaw_end


def test_tracking_is_measured_in_the_heading_frame():
    """A robot turned by 90 degrees that moves along world +y moves forward."""
    n = 4000
    t = np.arange(n) * 1e-3
    yaw = math.pi / 2
    arrays = {'time_s': t,
              'base_quat_xyzw': np.tile([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)], (n, 1)),
              'com_velocity_world': np.tile([0.0, 0.25, 0.0], (n, 1))}
    np.testing.assert_allclose(heading_velocity(arrays)[0], [0.25, 0.0], atol=1e-12)
    schedule = CommandSchedule.from_config(build(CommandConfig, {
        'vx_mps': 0.3, 'start_time_s': 1.0, 'settle_s': 1.0}))
    tracking = velocity_tracking(arrays, schedule)
    assert tracking['settled_ticks'] == 2000
    assert tracking['steady_error_mps'] == pytest.approx(0.05)
    assert tracking['steps'][0]['mean_velocity_mps'] == pytest.approx([0.25, 0.0])
