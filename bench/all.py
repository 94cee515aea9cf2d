"""Every benchmark in one command, about 25 minutes on this machine.

Runs, in this order, each as its own script so each can also run alone: the paper's
experiments on the estimate (bench/paper.py), the controller on identical recorded states
(WBOS vs the Pinocchio floor vs the QP baseline, planner tick: bench/qp_vs_wbos.py), the
state estimator's cost and error (bench/estimator.py), the core runner
(bench/core_rtf.py), the bare rclpy ping-pong and one message's cost (bench/pingpong.py,
bench/message_cost.py), realtime and lock-step walks over DDS (bench/realtime.py), the CPU
of each node (bench/cpu_per_node.py), the recorder's cost (bench/recorder.py) and a killed
controller (bench/kill_controller.py). Prints one table with machine information and each
target, writes ``bench/results/all.json``, then docs/benchmarks.md (bench/report.py).
Asserts nothing.

    .venv/bin/python bench/all.py        (or: make bench)
    .venv/bin/python bench/all.py --smoke --results DIR   (seconds-long runs: proves it runs)
    .venv/bin/python bench/all.py --from realtime         (resume after a step that failed)
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from benchlib import machine, save

HERE = Path(__file__).resolve().parent
RESULTS = HERE / 'results'
STEPS = [
    ('paper', ['paper.py']),
    ('velocity', ['velocity.py']),
    ('robots', ['robots.py']),
    ('band_levers', ['band_levers.py']),
    ('qp_vs_wbos', ['qp_vs_wbos.py']),
    ('estimator', ['estimator.py']),
    ('core_rtf', ['core_rtf.py', '--duration', '20', '--repeats', '3']),
    ('sim_period', ['sim_period.py', '--duration', '3', '--repeats', '3']),
    ('pingpong', ['pingpong.py', '--count', '10000']),
    ('message_cost', ['message_cost.py', '--count', '5000']),
    ('middleware_cost', ['middleware_cost.py']),
    ('realtime', ['realtime.py']),
    ('make_walk', ['make_walk.py', '--repeats', '3']),
    ('cpu_per_node', ['cpu_per_node.py', '--duration', '15', '--compose', 'auto']),
    ('viewing_cost', ['viewing_cost.py', '--duration', '15', '--repeats', '5']),
    ('recorder', ['recorder.py', '--duration', '20', '--repeats', '4']),
    ('kill_controller', ['kill_controller.py', '--trials', '4']),
    ('two_hosts', ['two_hosts.py', '--duration', '20', '--repeats', '2']),
    ('sweep_scaling', ['sweep_scaling.py']),
]
SMOKE = {                       # the same steps, seconds long (CI: it runs, nothing asserted)
    'paper': None,              # five scenarios of 40-300 s: no seconds-long form
    'velocity': ['--seeds', '0', '--duration', '3'],
    'robots': ['--duration', '2', '--dds-duration', '2', '--directions', '90'],
    'band_levers': ['--duration', '6', '--levers', 'defaults', '--directions', '1',
                    '--phases', '1'],
    'qp_vs_wbos': ['--duration', '1.0', '--passes', '1'],
    'estimator': ['--duration', '6', '--passes', '1'],
    'core_rtf': ['--duration', '1', '--repeats', '1'],
    'sim_period': ['--duration', '0.5', '--repeats', '1'],
    'pingpong': ['--count', '100', '--warmup', '10'],
    'message_cost': ['--count', '200'],
    'middleware_cost': ['--ticks', '200'],
    'realtime': ['--runs', '1', '--duration', '2', '--compositions', 'auto', '--rates', '1000',
                 '--rate-duration', '1.5', '--lockstep-duration', '1'],
    'make_walk': ['--repeats', '1', '--duration', '2'],
    'cpu_per_node': ['--duration', '2.5', '--compose', 'auto'],
    'viewing_cost': ['--duration', '4', '--repeats', '1'],
    'recorder': ['--duration', '1', '--repeats', '1'],
    'kill_controller': ['--trials', '1'],
    'two_hosts': ['--duration', '1', '--repeats', '1'],
    'sweep_scaling': ['--directions', '1', '--phases', '1'],
}


def make_walk_value(make: dict) -> str:
    """``make_walk.json``: the median, every run, and the split of the median run (the
    lower of two)."""
    runs = sorted(make['runs'], key=lambda r: r['wall_s'])
    mid = runs[(len(runs) - 1) // 2]
    walls = ', '.join(f"{r['wall_s']:.1f}" for r in make['runs'])
    return (f"{make['median_wall_s']:.1f} s (runs {walls}; the median one: start-up "
            f"{mid['startup_s']:.1f}, walk {mid['walk_s']:.1f}, report {mid['report_s']:.1f} s)")


def run_steps(results: Path, smoke: bool, resume_at: str | None = None,
              only: list[str] | None = None) -> dict[str, dict]:
    """Every step in order; with ``resume_at``, the steps before it are the JSON files a
    run that stopped there left in ``results`` (a failed step resumed, not redone); with
    ``only``, just those steps run and the others are read from ``results``."""
    out = {}
    names = [name for name, _ in STEPS]
    for asked in [resume_at] + (only or []):
        if asked is not None and asked not in names:
            raise SystemExit(f'{asked!r}: not a step; steps: {", ".join(names)}')
    for name, cmd in STEPS:
        if smoke and SMOKE[name] is None:
            continue
        kept = (resume_at is not None and names.index(name) < names.index(resume_at)) or \
            (only is not None and name not in only)
        if kept:
            path = results / f'{name}.json'
            if not path.is_file():
                raise SystemExit(f'{path} is missing (kept by --from or --only); run the '
                                 'whole benchmark')
            out[name] = json.loads(path.read_text())
            print(f'== {name}: from {path}', flush=True)
            continue
        start = time.perf_counter()
        args = [cmd[0], *(SMOKE[name] if smoke else cmd[1:]), '--out',
                str(results / f'{name}.json')]
        print(f'== {name}: {" ".join(args)}', flush=True)
        subprocess.run([sys.executable, str(HERE / args[0]), *args[1:]], check=True,
                       cwd=HERE.parent)
        out[name] = json.loads((results / f'{name}.json').read_text())
        out[name]['bench_wall_s'] = time.perf_counter() - start
    return out


Row = tuple[str, str, str, str, bool | None, bool | None, str]


def stall_text(runs_: list[dict]) -> str:
    """Why the worst run missed: the computer's stalls (loops 3 or more periods late)
    against the rest, and the VM's steal time (bench/realtime.py)."""
    worst = max(runs_, key=lambda x: x['missed_deadline_rate'])
    if worst.get('stalls') is None:
        return ('late ticks follow the VM\'s scheduling (cyclictest\'s own maximum here '
                'is about 2 ms) and the spikes of the composed tick')
    share = (worst['stall_ticks_missed'] / worst['missed_deadlines']
             if worst['missed_deadlines'] else 0.0)
    steal = (f", the VM's steal time {worst['steal_s']:.2f} s"
             if worst.get('steal_s') is not None else '')
    return (f"the worst run: {worst['stalls']} stalls of the computer (loops 3 or more "
            f"periods late, the longest {worst['longest_late_ms']:.0f} ms) missed "
            f"{share * 100:.0f} % of its deadlines{steal}; the rest, the composed tick's "
            'spikes (docs/realtime.md, "Where the missed deadlines come from")')


def table(r: dict[str, dict]) -> list[Row]:
    """(figure, value, bar, goal, bar met, goal met, why not) for each target."""
    t, ratios = r['qp_vs_wbos']['timing_us'], r['qp_vs_wbos']['ratios']
    core = r['core_rtf']
    parts = core['components']
    per_tick = ' + '.join(f"{k[:-len('_median_us')]} {v:.0f}" for k, v in parts.items()
                          if k.endswith('_median_us'))
    rt = r['realtime']
    runs = rt['realtime'].get('auto', next(iter(rt['realtime'].values())))
    falls = sum(x['fell'] for x in runs)
    missed = max(x['missed_deadline_rate'] for x in runs)
    p99 = max(x['latency_p99_ms'] for x in runs)
    on_clock = all(x['wall_clock_phase_sim_s'] is not None and abs(
        x['wall_clock_phase_sim_s'] - x['wall_clock_phase_wall_s'])
        <= 0.01 * x['wall_clock_phase_wall_s'] + 0.05 for x in runs)
    retried = sum(len(x.get('start_failures', [])) for x in runs)
    costs = sorted(x['cost_ratio'] for x in runs if x.get('cost_ratio'))
    ratio = costs[len(costs) // 2] if costs else None
    median_run = next((x for x in runs if x.get('cost_ratio') == ratio), runs[0])
    apart = {k: v for k, v in rt['realtime'].items() if k != 'auto'}
    separate = next(iter(apart.get('none', [])), None)
    lock = rt['lockstep'].get('auto', next(iter(rt['lockstep'].values())))
    cpu = r['cpu_per_node']
    rec = r['recorder']
    make = r.get('make_walk')
    agreement = r['qp_vs_wbos']['agreement']['max_relative_torque_difference']
    wbos, floor = t['wbos']['median'], t['floor']['median']
    against = core.get('tick_against_kernels')
    rows: list[Row] = [
        (f"CPU per tick of the control process(es) / the kernels' medians, same realtime "
         f"walk (median of {len(runs)}, composed {runs[0]['composed']})",
         (f"{ratio:.2f} ({median_run['control_cpu_per_tick_us']:.0f} us against "
          f"{median_run['kernel_median_us_sum']:.0f} us)" if ratio else 'not measured'),
         '<= 3', '<= 2', ratio is not None and ratio <= 3, ratio is not None and ratio <= 2,
         'kernels [us]: ' + ', '.join(f'{k} {v:.0f}' for k, v in
                                      (median_run.get('kernel_median_us') or {}).items())
         + '; the rest is the middleware (a publish, a take and a wake-up each cost several '
           'us here: docs/realtime.md) and the Python around the kernels'),
        (f"realtime {runs[0]['sim_time_s']:.0f} s walks ({len(runs)} runs, composed "
         f"{runs[0]['composed']}, recorded): falls, missed deadlines (worst), latency p99 "
         "(worst), the plant on the wall clock", f"{falls} falls, {missed * 100:.2f} %, "
         f"{p99:.2f} ms, {'on the clock' if on_clock else 'NOT on the clock'}"
         + (f', {retried} failed to start (retried)' if retried else ''),
         'no fall, <= 1 %, <= 1 ms', '<= 0.1 %, <= 0.5 ms',
         falls == 0 and missed <= 0.01 and p99 <= 1.0 and on_clock,
         missed <= 0.001 and p99 <= 0.5,
         stall_text(runs)),
        ('highest control rate with <= 1 % missed and no fall',
         f"{rt['highest_rate_hz']:.0f} Hz" if rt['highest_rate_hz'] else 'none of the rates',
         '>= 1 kHz', '>= 2 kHz', bool(rt['highest_rate_hz'] and rt['highest_rate_hz'] >= 1000),
         bool(rt['highest_rate_hz'] and rt['highest_rate_hz'] >= 2000),
         'the composed tick needs most of a shorter period (see the rate search)'),
        (f"lock-step real-time factor with the recorder (composed {lock['composed']})",
         f"{lock['real_time_factor']:.2f}x, lost {lock['lost']}", '>= 1.5x', '>= 3x',
         lock['real_time_factor'] >= 1.5 and lock['lost'] == 0,
         lock['real_time_factor'] >= 3.0,
         'one thread runs the whole control path; every message also goes to the recorder '
         'in another process (bench/message_cost.py)'),
        ('core runner tick (sensing + estimator + stack + physics, trace on) / its kernels '
         '(MuJoCo step, compiled WBOS, compiled estimator), medians',
         (f"{against['tick_over_kernels']:.2f} ({against['tick_median_us']:.0f} us against "
          f"{against['kernels_median_us']:.0f} us)" if against else 'not measured'),
         '<= 2', '<= 1.5', bool(against and against['tick_over_kernels'] <= 2),
         bool(against and against['tick_over_kernels'] <= 1.5),
         f'per tick [us, medians]: {per_tick}'),
        (f"`make walk` ({make['duration_s']:.0f} s) wall time, median of "
         f"{len(make['runs'])}" if make else '`make walk`',
         make_walk_value(make) if make else 'not measured',
         '<= 25 s', '<= 15 s',
         bool(make and make['median_wall_s'] <= 25), bool(make and make['median_wall_s'] <= 15),
         'the report renders a video and figures from the bag'),
        (f"separate processes (composed none), realtime {separate['sim_time_s']:.0f} s: missed, "
         "p99, recorder losses (counted in report.json)" if separate else 'separate processes',
         (f"{'fell, ' if separate['fell'] else ''}{separate['missed_deadline_rate'] * 100:.2f} "
          f"%, {separate['latency_p99_ms']:.2f} ms, lost {separate['lost']}"
          if separate else 'not measured'), 'measured, losses counted', '<= 1 % missed',
         separate is not None and separate['lost'] is not None,
         bool(separate and separate['missed_deadline_rate'] <= 0.01 and not separate['fell']),
         'a message between processes costs a wake-up of the other process each'),
        ('CPU per 1 ms tick, all nodes (lock-step, recorded)',
         f"{cpu['cpu_ms_per_tick_sum']:.2f} ms", 'reported', '', None, None,
         'per process: ' + ', '.join(f'{n} {v:.2f} ms' for n, v in
                                     cpu['cpu_ms_per_tick'].items())),
        ('core loop real-time factor (median)', f"{core['real_time_factor']['median']:.2f}x",
         'reported', '', None, None, f'per tick [us, medians]: {per_tick}, plus the loop'),
        ('WBOS tick median (state in, torque out) / Pinocchio floor',
         f"{wbos:.0f} us / {ratios['wbos_over_floor_median']:.2f}x (floor {floor:.0f} us)",
         '<= 40 us, <= 2.5x', '<= 25 us', wbos <= 40 and ratios['wbos_over_floor_median'] <= 2.5,
         wbos <= 25, f'the floor alone (Pinocchio from Python) is {floor:.0f} us'),
        ('QP baseline / WBOS (median, same states and terms)',
         f"{ratios['qp_over_wbos_median']:.2f}x", '>= 3x', '>= 5x',
         ratios['qp_over_wbos_median'] >= 3, ratios['qp_over_wbos_median'] >= 5,
         'both share the state conversion'),
        ('QP = WBOS where no inequality is active', f'{agreement:.1e} relative', '<= 1e-6', '',
         agreement <= 1e-6, None, ''),
        ('recorder: controller tick change (median over pairs, 90 % interval)',
         f"{rec['controller_tick_change_pair_median'] * 100:+.1f} % "
         f"({rec['controller_tick_change_pair_median_90pct'][0] * 100:+.1f} .. "
         f"{rec['controller_tick_change_pair_median_90pct'][1] * 100:+.1f} %)", '<= 5 %', '',
         rec['controller_tick_change_pair_median_90pct'][1] <= 0.05, None,
         'the interval spans this VM\'s run-to-run noise'),
        ('recorder: messages lost', str(rec['messages_lost']), '0', '',
         all(n == 0 for n in rec['messages_lost']), None, ''),
    ]
    return (rows + estimator_rows(r) + velocity_rows(r) + band_rows(r)
            + beyond_one_machine_rows(r))


def beyond_one_machine_rows(r: dict[str, dict]) -> list[Row]:
    """Two hosts against one (bench/two_hosts.py) and sweep throughput by executor and
    workers (bench/sweep_scaling.py): reported figures, no bar."""
    rows: list[Row] = []
    hosts = r.get('two_hosts')
    if hosts and 'median' in hosts:
        one, two = hosts['median']['one_host'], hosts['median']['two_hosts']
        rows.append((f"two hosts (network namespaces, veth), lock-step {hosts['duration_s']:.0f}"
                     ' s walk: wall time, state-to-command latency p50 / p99, against one host',
                     f"{two['wall_time_s']:.1f} s, {two['latency_p50_ms']:.2f} / "
                     f"{two['latency_p99_ms']:.2f} ms (one host {one['wall_time_s']:.1f} s, "
                     f"{one['latency_p50_ms']:.2f} / {one['latency_p99_ms']:.2f} ms)",
                     'reported', '', None, None, 'walked: ' + ', '.join(
                         'no' if x['fell'] else 'yes' for x in hosts['runs']['two_hosts'])))
    elif hosts:
        rows.append(('two hosts', hosts.get('skipped', 'not measured'), 'reported', '', None,
                     None, ''))
    scaling = r.get('sweep_scaling')
    if scaling:
        rate = scaling['trials_per_minute']
        rows.append(('sweep throughput, trials per minute: local 1 / 2 workers, Ray 1 / 2',
                     f"{rate['local_1']:.0f} / {rate['local_2']:.0f}, {rate['ray_1']:.0f} / "
                     f"{rate['ray_2']:.0f}", 'reported', '', None, None,
                     'identical trials on every executor: '
                     + ('yes' if scaling['identical_trials'] else 'NO')))
    return rows


def band_rows(r: dict[str, dict]) -> list[Row]:
    """The flat walk's CoM band on the estimate with the defaults (bench/band_levers.py),
    and, where it is not met, the levers measured and what each costs the walking pushes."""
    study = r.get('band_levers')
    if not study:
        return []
    levers = {x['lever']: x for x in study['levers']}
    if 'defaults' not in levers:
        return []
    ours = levers['defaults']
    band = ours['bands']['flat']['band_m']
    pushes = ours['outcomes'].get('recovered', 0)
    why = '; '.join(
        f"{x['lever']}: {x['bands']['flat']['band_m'] * 1e3:.2f} mm, pushes "
        f"{x['outcomes'].get('recovered', 0)} / {x['pushes']}"
        for name, x in levers.items() if name != 'defaults')
    return [(f"CoM band, {study['duration_s']:.0f} s flat walk on the estimate (pushes of "
             f"{study['impulse_Ns']} N s walking recovered, of {ours['pushes']})",
             f'{band * 1e3:.2f} mm ({pushes} / {ours["pushes"]})', '<= 1.5 mm', '<= 1.2 mm',
             band <= 1.5e-3, band <= 1.2e-3, 'levers (docs/wbos.md): ' + why if why else '')]


def velocity_rows(r: dict[str, dict]) -> list[Row]:
    """Velocity commands on the estimate with sensor noise (bench/velocity.py): the worst
    steady error of any command step of any seed."""
    vel = r.get('velocity')
    if not vel:
        return []
    runs = vel['runs']
    walked = [x for x in runs if not x['fell'] and not x['fault']]
    errors = [(s['error_mps'], s['command_mps']) for x in runs
              for s in x['velocity_tracking']['steps'] if s['error_mps'] is not None]
    worst, at = max(errors) if errors else (None, None)
    value = (f'{worst:.3f} m/s (at {at[0]:+.1f}, {at[1]:+.1f} m/s); walked {len(walked)} / '
             f'{len(runs)}' if worst is not None else 'never settled')
    return [(f"velocity tracking, steady state, {vel['scenario']} (forward to 0.5, sideways "
             f"to 0.3 m/s; noise, estimate; {len(runs)} seeds): worst step error", value,
             '<= 0.05 m/s', '<= 0.02 m/s',
             worst is not None and worst <= 0.05 and len(walked) == len(runs),
             worst is not None and worst <= 0.02 and len(walked) == len(runs),
             'the sideways steps oscillate with the station point (docs/planner.md)')]


def estimator_rows(r: dict[str, dict]) -> list[Row]:
    """The state estimation targets: the paper's scenarios walked on the estimate, the
    estimator's error on the 300 s flat walk (bench/paper.py), its cost per update."""
    rows: list[Row] = []
    update = r['estimator']['update_us']['compiled']
    rows.append(('state estimator update (compiled predict/correct), median / p99',
                 f"{update['median_us']:.0f} / {update['p99_us']:.0f} us", 'reported', '', None,
                 None, f"numpy reference {r['estimator']['update_us']['numpy']['median_us']:.0f}"
                 ' us median'))
    paper = r.get('paper')
    if not paper:
        return rows
    runs = {x['name']: x for x in paper['runs'] if '_seed' not in x['name']}
    seeded = [x for x in paper['runs'] if x['name'].startswith('terrain')]
    walked = [n for n, x in runs.items() if not x['fell'] and not x['fault']]
    pushes = [p for x in runs.values() for p in x['pushes']]
    seeded_walked = sum(not x['fell'] and not x['fault'] for x in seeded)
    obstacle = (f'; the obstacle on seeds 0-2: {seeded_walked} / {len(seeded)} walked'
                if len(seeded) > 3 else '')
    rows.append(('paper scenarios on the estimate (core, lock-step, seed 0): walked, push '
                 'recovered', f"{len(walked)} / {len(runs)}, " + ', '.join(
                     'recovered' if p['recovered'] else 'NOT recovered' for p in pushes)
                 + obstacle, 'all, recovered', '', len(walked) == len(runs) and all(
                     p['recovered'] for p in pushes), None,
                 'failed: ' + ', '.join(n for n in runs if n not in walked) + ' (single obstacle '
                 'runs are chaotic: the rate over seeds is the measure, docs/sweeps.md)' if
                 len(walked) < len(runs) else ''))
    est = runs.get('flat', {}).get('estimator')
    if est:
        v, h = est['horizontal_velocity_error_mps']['rms'], est['height_error_m']['rms']
        tilt = est['tilt_error_deg']['rms']
        rows.append((f"estimator error, {runs['flat']['sim_time_s']:.0f} s flat walk: "
                     'horizontal velocity / height / tilt (RMS)',
                     f'{v:.4f} m/s / {h * 1e3:.2f} mm / {tilt:.2f} deg',
                     '<= 0.05 m/s / 1 cm / 0.5 deg', '<= 0.025 / 0.5 cm / 0.25 deg',
                     v <= 0.05 and h <= 0.01 and tilt <= 0.5,
                     v <= 0.025 and h <= 0.005 and tilt <= 0.25,
                     'tilt: the IMU\'s own attitude error (3DM-GX5-25: 0.25 deg) dominates'))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--smoke', action='store_true', help='seconds-long runs of every step')
    parser.add_argument('--results', type=Path, default=RESULTS, help='where the JSON go')
    parser.add_argument('--from', dest='start', metavar='STEP',
                        help='resume at this step, the earlier ones read from --results')
    parser.add_argument('--only', nargs='+', metavar='STEP',
                        help='run only these steps, the others read from --results')
    args = parser.parse_args()
    args.results.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    results = run_steps(args.results, args.smoke, args.start, args.only)
    rows = table(results)
    m = machine()
    summary = {'machine': m, 'wall_time_s': time.perf_counter() - start,
               'resumed_at': args.start, 'only': args.only,
               'rows': [{'figure': a, 'value': b, 'target': c, 'goal': g, 'met': d,
                         'goal_met': e, 'why': w} for a, b, c, g, d, e, w in rows],
               'results': results}
    save(args.results / 'all.json', summary)
    print(f"\nmachine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, "
          f"{summary['wall_time_s']:.0f} s in all")
    print(f"| {'figure':60} | {'value':34} | {'bar':24} | met | {'goal':18} | met |")
    for a, b, c, g, d, e, _ in rows:
        met, goal_met = ('' if x is None else ('yes' if x else 'NO') for x in (d, e))
        print(f'| {a[:60]:60} | {b[:34]:34} | {c:24} | {met:3} | {g:18} | {goal_met:3} |')
    print(f'-> {args.results / "all.json"}')
    if args.results.resolve() == RESULTS.resolve():
        subprocess.run([sys.executable, str(HERE / 'report.py')], check=True)


if __name__ == '__main__':
    main()
