"""``biped walk --mode dds``: the three nodes as separate processes over DDS.

Writes the resolved parameters to ``OUT/params.yaml`` (one section per node, the same file
``ros2 run ... --ros-args --params-file`` takes), starts sim_bridge, wbos_controller and
foot_placement_planner on ``ROS_DOMAIN_ID`` (discovery kept on this host unless
``ROS_AUTOMATIC_DISCOVERY_RANGE`` says otherwise), follows the bridge's progress, then stops
the controller and planner: SIGINT, then SIGTERM, then SIGKILL. Node logs go to
``OUT/<node>.log``.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from biped_core.config import PROGRESS_PREFIX, StackConfig
from biped_core.errors import BipedError
from biped_core.params import flatten
from biped_core.scenario import ScenarioConfig

NODES = ('wbos_controller', 'foot_placement_planner', 'sim_bridge')


def cpu_sets() -> dict[str, set[int]]:
    """Where each node runs. In lock-step the bridge and the controller take turns on the
    critical path while the planner runs beside the controller: give the controller a CPU of
    its own and let bridge and planner share the rest (measured here: real-time factor 0.84
    pinned vs 0.76 unpinned). With one CPU, no pinning."""
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        return {}
    return {'wbos_controller': {cpus[-1]}, 'foot_placement_planner': set(cpus[:-1]),
            'sim_bridge': set(cpus[:-1])}


def params_tree(stack: StackConfig, scenario: ScenarioConfig, timing_mode: str,
                result_path: Path) -> dict[str, Any]:
    return {
        '/**': {'ros__parameters': {'timing_mode': timing_mode}},
        'sim_bridge': {'ros__parameters': {
            **flatten(stack.sim), 'result_path': str(result_path),
            **{f'scenario.{k}': v for k, v in flatten(scenario).items()}}},
        'wbos_controller': {'ros__parameters': flatten(stack.controller)},
        'foot_placement_planner': {'ros__parameters': flatten(stack.planner)},
    }


def node_env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('PYTHONUNBUFFERED', '1')
    return env


def run_dds(stack: StackConfig, scenario: ScenarioConfig, out: Path, timing_mode: str,
            on_progress, pin_cpus: bool = True) -> dict[str, Any]:
    """Run the scenario over DDS; returns the bridge's result (report fields + timing)."""
    result_path = out / 'bridge_result.json'
    result_path.unlink(missing_ok=True)
    params = out / 'params.yaml'
    params.write_text(yaml.safe_dump(params_tree(stack, scenario, timing_mode, result_path),
                                     sort_keys=False))
    env = node_env()
    procs: dict[str, subprocess.Popen] = {}
    logs = {}
    try:
        for name in NODES:
            logs[name] = open(out / f'{name}.log', 'w')
            procs[name] = subprocess.Popen(
                [sys.executable, '-m', f'biped_ros.{name}', '--ros-args', '--params-file',
                 str(params)],
                env=env, stdout=subprocess.PIPE if name == 'sim_bridge' else logs[name],
                stderr=subprocess.STDOUT, text=True)
            cpus = cpu_sets().get(name) if pin_cpus else None
            if cpus:
                os.sched_setaffinity(procs[name].pid, cpus)
        bridge = procs['sim_bridge']
        assert bridge.stdout is not None
        for line in bridge.stdout:
            logs['sim_bridge'].write(line)
            if line.startswith(PROGRESS_PREFIX):
                on_progress(float(line.split()[1]))
            for name in ('wbos_controller', 'foot_placement_planner'):
                if procs[name].poll() is not None:
                    raise BipedError(f'{name} exited with code {procs[name].returncode} '
                                     f'during the run; see {out / (name + ".log")}')
        code = bridge.wait()
        if code != 0 or not result_path.is_file():
            tail = (out / 'sim_bridge.log').read_text()[-2000:] if code else ''
            raise BipedError(f'sim_bridge exited with code {code}; see '
                             f'{out / "sim_bridge.log"}\n{tail}')
        return json.loads(result_path.read_text())
    finally:
        stop_all(procs)
        for f in logs.values():
            f.close()


def stop_all(procs: dict[str, subprocess.Popen], grace_s: float = 5.0) -> None:
    """SIGINT, wait, then SIGTERM, wait, then SIGKILL: nothing is left running."""
    for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        alive = [p for p in procs.values() if p.poll() is None]
        if not alive:
            return
        for p in alive:
            p.send_signal(sig)
        deadline = time.monotonic() + wait_s
        for p in alive:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
