"""Real-time hygiene (biped_ros.realtime): applied where permitted, one clear warning where
not, and nothing in the loop that needs the garbage collector."""
from __future__ import annotations

import gc
import json
import os
import shutil
import subprocess
import sys

import pytest

from biped_core.errors import ConfigError
from biped_core.params import build

pytest.importorskip('rclpy', reason='biped_ros needs ROS 2 Python (rclpy)')

from biped_ros.node_config import RealtimeConfig  # noqa: E402
from biped_ros.realtime import parse_cpus, thread_priority  # noqa: E402

PROBE = '''
import gc, json, os, sys
from biped_core.params import build
from biped_ros.node_config import RealtimeConfig
from biped_ros.realtime import apply
applied = apply(build(RealtimeConfig, json.loads(sys.argv[1])), 'wbos_controller')
print(json.dumps({'applied': applied.__dict__, 'policy': os.sched_getscheduler(0),
                  'gc_enabled': gc.isenabled(), 'affinity': sorted(os.sched_getaffinity(0))}))
'''


def probe(config: dict, prefix: tuple[str, ...] = ()) -> dict:
    proc = subprocess.run([*prefix, sys.executable, '-c', PROBE, json.dumps(config)],
                          capture_output=True, text=True, timeout=60, check=True)
    return json.loads(proc.stdout)


def test_disabled_leaves_normal_scheduling_and_the_collector_on():
    out = probe({'enabled': False})
    assert out['policy'] == os.SCHED_OTHER and out['gc_enabled']
    assert out['applied']['policy'] == 'SCHED_OTHER' and not out['applied']['warnings']


@pytest.mark.skipif(os.geteuid() != 0, reason='SCHED_FIFO needs root here; the unprivileged '
                    'path is tested by the next test')
def test_enabled_gives_fifo_at_the_nodes_priority_cpus_and_no_collector():
    cpu = sorted(os.sched_getaffinity(0))[-1]
    out = probe({'enabled': True, 'cpus': str(cpu)})
    assert out['policy'] == os.SCHED_FIFO and out['applied']['priority'] == 80
    assert out['affinity'] == [cpu] and not out['gc_enabled']
    assert out['applied']['cpu_latency_us'] == 0


@pytest.mark.skipif(shutil.which('setpriv') is None, reason='setpriv (util-linux) drops the '
                    'capability; without it the unprivileged path cannot be produced here '
                    '(test_a_refused_scheduler_warns_and_leaves_normal_scheduling covers it)')
def test_without_the_privilege_it_warns_once_and_runs_normally():
    out = probe({'enabled': True}, ('setpriv', '--bounding-set', '-sys_nice',
                                    '--inh-caps', '-sys_nice'))
    assert out['policy'] == os.SCHED_OTHER
    assert any('real-time scheduling not permitted' in w for w in out['applied']['warnings'])


def test_a_refused_scheduler_warns_and_leaves_normal_scheduling(monkeypatch):
    """The kernel refuses SCHED_FIFO (no root, CAP_SYS_NICE or RLIMIT_RTPRIO): one warning
    naming what is needed, normal scheduling, the node runs (also where setpriv is absent)."""
    from biped_ros import realtime

    def refuse(*_):
        raise PermissionError(1, 'Operation not permitted')
    monkeypatch.setattr(realtime.os, 'sched_setscheduler', refuse)
    config = build(RealtimeConfig, {'enabled': True, 'lock_memory': False,
                                    'cpu_latency_us': -1})
    try:
        applied = realtime.apply(config, 'wbos_controller')
    finally:
        gc.enable()
        gc.unfreeze()
    assert applied.policy == 'SCHED_OTHER' and os.sched_getscheduler(0) == os.SCHED_OTHER
    assert [w for w in applied.warnings if 'real-time scheduling not permitted' in w]


def test_the_middlewares_threads_run_one_priority_above_the_executor():
    """A thread named as Fast DDS names its own (``dds.ev.0``, ``dds.shm.7411``) gets the
    node's priority + 1 (never past 99), every other thread the node's: at one SCHED_FIFO
    priority a busy executor thread kept a received message from being delivered."""
    import ctypes
    import threading
    libc = ctypes.CDLL(None, use_errno=True)
    me = threading.get_native_id()
    name = ctypes.create_string_buffer(16)
    libc.prctl(16, name, 0, 0, 0)                                  # PR_GET_NAME
    try:
        for dds in (b'dds.ev.0', b'dds.shm.7411'):
            libc.prctl(15, ctypes.c_char_p(dds), 0, 0, 0)          # PR_SET_NAME
            assert thread_priority(me, 80) == 81 and thread_priority(me, 99) == 99
        libc.prctl(15, ctypes.c_char_p(b'python'), 0, 0, 0)
        assert thread_priority(me, 80) == 80
    finally:
        libc.prctl(15, name, 0, 0, 0)


def test_cpu_lists_are_checked_naming_what_exists():
    assert parse_cpus('') == set() and parse_cpus('0') == {0}
    with pytest.raises(ConfigError, match='comma-separated'):
        parse_cpus('zero')
    with pytest.raises(ConfigError, match='do not exist'):
        parse_cpus(str(os.cpu_count() + 3))
    with pytest.raises(ConfigError, match=r"'priority'.*\[0, 99\]"):
        build(RealtimeConfig, {'priority': 100})


def test_a_walk_and_the_node_message_path_leave_no_cyclic_garbage(urdf_path, stack_config):
    """The loop runs with the collector off (realtime.apply): what it allocates per tick
    must be freed by reference counting alone."""
    from biped_core.side import Side
    from biped_core.sync import StampSync, TimingPolicy
    from biped_wire.cdr import read_joint_state, read_odometry, read_wrench_stamped
    from biped_wire.convert import CommandEncoder, StateDecoder, StateEncoder
    from biped_sim.params_file import parse_yaml  # noqa: F401
    from biped_sim.runner import CoreLoop
    from biped_sim.scenario import ScenarioConfig
    gc.collect()
    gc.disable()
    try:
        loop = CoreLoop(urdf_path, stack_config.sim, stack_config.walking,
                        build(ScenarioConfig, {'duration_s': 1.0}), message_path='python')
        names = loop.sim.plant.joint_names
        enc, dec = StateEncoder(names, loop.stack.model.sole_frame_name), StateDecoder(names)
        commands = CommandEncoder(loop.stack.model.actuated_names, 'wbos_controller')
        sync = StampSync(TimingPolicy.REALTIME, ('joints', 'odom'))

        def through_messages(state, cycle) -> None:
            joints = read_joint_state(enc.joint_state(state, state.joint_velocity_radps))
            odom = read_odometry(enc.odometry(state))
            contacts = {s: read_wrench_stamped(enc.contact(state, s)) for s in Side}
            sync.put('joints', state.stamp_ns, joints)
            sync.put('odom', state.stamp_ns, odom)
            frame = sync.next_frame()
            dec.state(frame.items['joints'], frame.items['odom'], contacts)
            read_joint_state(commands.encode(state.stamp_ns, cycle.command.torque_nm))
        loop.run(on_cycle=through_messages)
        del loop
        found = gc.collect()
    finally:
        gc.enable()
    assert found < 200, f'{found} objects in reference cycles after a 1000-tick run'
