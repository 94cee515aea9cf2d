"""Where the composed container's control thread goes in a real-time DDS walk: the parts of
the bridge's loop and of the executor, each timed by a wrapper installed in the container
process (a ``sitecustomize`` module this script writes and puts on its PYTHONPATH), in us
of wall time per tick, inclusive (a part's time contains the parts it calls). A profile, not
a benchmark: the wrappers cost about a microsecond each (compare the parts, not the sum,
with the report's `timing.cost`). A sampling profiler aliases with a loop that sleeps to a
1 kHz clock (py-spy put 90 % of its samples in the sleep of a thread busy 35 % of the time);
these timers do not. Asserts nothing.

    .venv/bin/python bench/profile_dds.py [--duration 20] [--out bench/results/profile_dds.json]
        [--walk-arg=--no-bag --walk-arg=--no-tf]   (more arguments of the walk)
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from benchlib import machine, save

ROOT = Path(__file__).resolve().parents[1]

# (module, class, method, label): what is timed
PARTS = [
    ('biped_ros.bridge_timing', 'Realtime', 'due', 'the driver timing (its sleep included)'),
    ('biped_ros.executor', 'TakeExecutor', 'spin_until', 'the executor until the deadline '
     '(its sleep included)'),
    ('biped_ros.sim_compiled', 'CompiledLoop', '_sync', 'a Python tick\'s sync'),
    ('biped_sim.scenario_sim', 'ScenarioSim', 'after_compiled', 'after a compiled tick'),
    ('biped_ros.sim_bridge', 'SimBridgeNode', 'publish_com', 'the truth\'s /sim/com'),
    ('biped_ros.sim_bridge', 'SimBridgeNode', 'publish_truth_base', 'the truth\'s /sim/odom'),
    ('biped_ros.executor', 'TakeExecutor', 'drain', 'the executor drain (every take, '
     'the compiled ticks and their publishes)'),
    ('biped_ros.synced', 'NativeInputs', 'on_event', 'a compiled stream\'s event in Python'),
    ('biped_ros.executor', 'TakeExecutor', '_serve', 'the services\' poll'),
    ('biped_ros.executor', 'TakeExecutor', '_refresh', 'the executor\'s entity listing'),
    ('biped_ros.waitset', 'ServiceWait', 'ready', 'a services\' wait set'),
    ('biped_ros.waitset', 'EventWait', 'serve', 'the QoS events\' wait set'),
    ('biped_ros.driver_node', 'DriverNode', '_on_command', 'the bridge\'s command intake'),
    ('biped_ros.driver_node', 'DriverNode', 'sense_and_publish', 'the sensors read and '
     'published'),
    ('biped_ros.driver_io', 'StatePublisher', 'publish', 'the sensors\' publish'),
    ('biped_sim.scenario_sim', 'ScenarioSim', 'sense', 'the simulated sensing'),
    ('biped_ros.sim_bridge', 'SimHardware', 'write', 'the physics period'),
    ('biped_sim.plant', 'MujocoSim', 'step', 'the MuJoCo step'),
    ('biped_ros.sim_truth', 'SimTruthPublisher', 'publish', 'the truth\'s publish'),
    ('biped_core.safety', 'DriverSafety', 'decide', 'the driver\'s safety'),
    ('biped_ros.diagnostics', 'LoopStats', 'tick', 'the statistics'),
    ('biped_ros.foot_placement_planner', 'FootPlacementPlannerNode', '_tick_native',
     'the planner\'s Python ticks'),
    ('biped_ros.wbos_controller', 'WbosControllerNode', '_tick_native',
     'the controller\'s Python ticks'),
    ('biped_ros.state_estimator', 'StateEstimatorNode', '_tick_native',
     'the estimator\'s Python ticks'),
]

SITE = '''
import os
if b'biped_ros.container' in open('/proc/self/cmdline', 'rb').read():
    import atexit, importlib, json, time
    _clock, _times = time.perf_counter, {}
    for _module, _cls, _name, _label in json.loads(os.environ['BIPED_PROFILE_PARTS']):
        _owner = getattr(importlib.import_module(_module), _cls)
        def _timed(f, label):
            def timed(*args, **kwargs):
                start = _clock()
                try:
                    return f(*args, **kwargs)
                finally:
                    entry = _times.setdefault(label, [0, 0.0])
                    entry[0] += 1
                    entry[1] += _clock() - start
            return timed
        setattr(_owner, _name, _timed(getattr(_owner, _name), _label))

    def _dump():
        with open(os.environ['BIPED_PROFILE_OUT'], 'w') as fh:
            json.dump(_times, fh)
    atexit.register(_dump)
'''


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=20.0, help='simulated seconds')
    parser.add_argument('--out', type=Path, default=None, help='write the parts as JSON')
    parser.add_argument('--walk-arg', action='append', default=[], metavar='ARG',
                        help='one more argument of the walk (repeat; e.g. --walk-arg=--no-bag)')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        site, times = Path(tmp) / 'site', Path(tmp) / 'parts.json'
        site.mkdir()
        (site / 'sitecustomize.py').write_text(SITE)
        env = {**os.environ, 'PYTHONPATH': os.pathsep.join(
            [str(site), *filter(None, [os.environ.get('PYTHONPATH')])]),
            'BIPED_PROFILE_PARTS': json.dumps(PARTS), 'BIPED_PROFILE_OUT': str(times)}
        run = Path(tmp) / 'walk'
        walk = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds',
                               '--timing', 'realtime', '--duration', str(args.duration),
                               '--no-figures', '--no-progress', '--out', str(run), *args.walk_arg],
                              env=env, cwd=ROOT, capture_output=True, text=True)
        summary = (walk.stdout.strip().splitlines() or [''])[-3:]
        if not times.exists():
            raise SystemExit(f'the container wrote no timings (exit {walk.returncode}):\n'
                             + walk.stdout[-2000:] + walk.stderr[-2000:])
        parts = json.loads(times.read_text())
        report = json.loads((run / 'report.json').read_text())
    ticks = report['timing']['ticks']
    rows = {label: {'us_per_tick': seconds / ticks * 1e6, 'calls_per_tick': calls / ticks,
                    'us_per_call': seconds / calls * 1e6}
            for label, (calls, seconds) in parts.items() if calls}
    m = machine()
    print(f'{m["cpu"]}, {m["cores"]} cores; {ticks} ticks; the walk: {" / ".join(summary)}')
    print(f'{"us/tick":>8} {"calls/tick":>10} {"us/call":>8}  part')
    for label, r in sorted(rows.items(), key=lambda kv: -kv[1]['us_per_tick']):
        print(f'{r["us_per_tick"]:8.1f} {r["calls_per_tick"]:10.2f} {r["us_per_call"]:8.1f}  '
              f'{label}')
    cost = report['timing'].get('cost') or {}
    print(f'control CPU per tick {cost.get("control_cpu_per_tick_us_sum", 0):.0f} us, '
          f'kernels {cost.get("kernel_median_us_sum", 0):.0f} us, ratio '
          f'{cost.get("ratio") or 0:.2f} (with the wrappers)')
    if args.out is not None:
        save(args.out, {'duration_s': args.duration, 'ticks': ticks, 'parts': rows,
                        'cost': cost, 'walk_exit': walk.returncode})


if __name__ == '__main__':
    main()
