"""docs/benchmarks.md (and the README's paper-vs-ours table) from bench/results/*.json.

Every measured figure of the project is in a JSON file a benchmark command wrote; this
script only formats them, so no figure is ever copied by hand. Each section names the
command and the machine of its file. ``make bench`` runs it last; ``--check`` exits 1 when
docs/benchmarks.md or the README's table differ from what the JSON files give (a test runs
it).

    .venv/bin/python bench/report.py [--check]
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any, Callable

from biped_cli.results import load_previous

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
PAGE = ROOT / 'docs' / 'benchmarks.md'
README = ROOT / 'README.md'
BEGIN, END = '<!-- paper-table: bench/report.py -->', '<!-- /paper-table -->'
Json = dict[str, Any]

# the commands of result files written before benchmarks recorded their own command line
DEFAULT_COMMANDS = {
    'core_rtf.json': '.venv/bin/python bench/core_rtf.py --duration 20 --repeats 3',
    'qp_vs_wbos.json': '.venv/bin/python bench/qp_vs_wbos.py',
    'pingpong.json': '.venv/bin/python bench/pingpong.py --count 10000',
    'recorder.json': '.venv/bin/python bench/recorder.py --duration 20 --repeats 4',
    'recorder_60s.json': ('.venv/bin/python bench/recorder.py --duration 60 --repeats 6 '
                          '--out bench/results/recorder_60s.json'),
    'soak.json': '.venv/bin/python bench/soak.py --minutes 30',
    'all.json': '.venv/bin/python bench/all.py',
}

# what the paper reports (its section V), next to our figures
PAPER = {'flat': ('no fall in 300 s; "around 717" steps; CoM height in [0.9072, 0.9084] m '
                  '(1.2 mm)'),
         'noise': 'bounded phase portraits, no fall',
         'swing_0.2': 'mean swing 0.158 s (478 steps)',
         'swing_0.3': 'mean swing 0.177 s: longer',
         'push': '4.2 N s to the left at 20 s: recovered',
         'terrain': 'stepped on the obstacle twice, kept walking; early landings'}


def load(name: str) -> Json | None:
    path = RESULTS / name
    return json.loads(path.read_text()) if path.is_file() else None


def load_before(name: str) -> Json | None:
    """The result ``name`` replaced (biped_cli.results: the last one of other code)."""
    return load_previous(RESULTS / name)


def before_note(before: Json | None) -> str:
    """Where the 'before' figures come from."""
    if before is None:
        return ''
    when = ', '.join(str(before[k]) for k in ('date', 'revision') if before.get(k))
    return f' "before": the result it replaced ({when or "an earlier file"}).'


def source(name: str, data: Json) -> str:
    m = data.get('machine', {})
    cores = m.get('cores', m.get('cpu_count', '?'))
    where = (f"{m.get('cpu', '?')}, {cores} cores, Python {m.get('python', '?')}"
             if m else 'machine not recorded')
    when = f", {data['date']}" if 'date' in data else ''
    code = f", code {data['revision']}" if data.get('revision') else ''
    command = data.get('command') or DEFAULT_COMMANDS.get(name, '?')
    return f'`{command}` ({where}{when}{code}; `bench/results/{name}`)'


def table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


def mm(value: float | None) -> str:
    return '-' if value is None else f'{value * 1e3:.2f} mm'


def paper_rows(paper: Json) -> list[list[str]]:
    runs = {r['name']: r for r in paper['runs']}

    def walk(r: Json) -> str:
        if r.get('fault'):           # the controller gave up: on a robot, its safe mode
            return f"controller fault at {r['sim_time_s']:.1f} s (safe mode: a fall)"
        fell = f"FELL at {r['fall_time_s']:.1f} s" if r['fell'] else 'no fall'
        return f"{fell} in {r['sim_time_s']:.0f} s"
    rows = []
    if 'flat' in runs:
        r = runs['flat']
        rows.append(['300 s flat walk', PAPER['flat'],
                     f"{walk(r)}; {r['steps']} steps = {r['strides']} strides; CoM height "
                     f"[{r['com_height_m']['min']:.4f}, {r['com_height_m']['max']:.4f}] m "
                     f"({mm(r['com_height_m']['band'])})", f"`{r['command']}`"])
    if 'noise' in runs:
        r = runs['noise']
        rows.append(['sensing noise', PAPER['noise'],
                     f"{walk(r)}; {r['steps']} steps; band {mm(r['com_height_m']['band'])}",
                     f"`{r['command']}`"])
    for alpha in ('0.2', '0.3'):
        r = runs.get(f'swing_{alpha}')
        if r:
            rows.append([f'swing height {alpha} m', PAPER[f'swing_{alpha}'],
                         f"mean swing {r['swing_time_s']['mean']:.3f} s "
                         f"({r['swing_time_s']['count']} steps); {walk(r)}",
                         f"`{r['command']}`"])
    if 'push' in runs:
        r = runs['push']
        push = r['pushes'][0] if r['pushes'] else {}
        rows.append(['push', PAPER['push'],
                     f"{push.get('impulse_Ns', 0):.1f} N s at {push.get('time_s', 0):.0f} s: "
                     f"{'recovered' if push.get('recovered') else 'NOT recovered'}; {walk(r)}",
                     f"`{r['command']}`"])
    terrain = [r for name, r in runs.items() if name.startswith('terrain')
               and '_seed' not in name]
    if terrain:
        def seeds(r: Json) -> str:
            alike = [r] + [x for n, x in runs.items() if n.startswith(r['name'] + '_seed')]
            walked = sum(not x['fell'] and not x.get('fault') for x in alike)
            return f"{walked} of {len(alike)} seeds walked" if len(alike) > 1 else ''
        rows.append(['unknown obstacle', PAPER['terrain'], '; '.join(
            f"{r['name'].split('_')[1]}: {seeds(r)} (seed 0: {walk(r)}, mean swing "
            f"{r['swing_time_s']['mean']:.3f} s)" for r in terrain),
            '`' + terrain[0]['command'] + '` (`--set terrain.obstacle_height_m=0.03`, '
            '`--set seed=1`)'])
    return rows


def paper_table(paper: Json) -> str:
    return table(['experiment', 'paper', 'ours (core runner)', 'command'], paper_rows(paper))


def section_paper(paper: Json) -> str:
    runs = {r['name']: r for r in paper['runs']}
    flat = runs.get('flat', {})
    extra = (f"Largest condition number of the task-space matrix on the flat walk: "
             f"{flat['max_condition_number']:.0f}; saturated ticks: "
             f"{flat['saturated_tick_fraction'] * 100:.2f} %; cadence "
             f"{flat['cadence_steps_per_s']:.2f} steps/s (a step is a touchdown; the paper's "
             f"717 in 300 s is 2.39/s, its nominal 2.38 Hz stride frequency)." if flat else '')
    return '\n\n'.join(['## The paper\'s experiments (section V)', source('paper.json', paper),
                        paper_table(paper), extra])


def threshold(d: Json) -> str:
    return ('>= ' if d['censored'] else '') + f"{d['robust_threshold_Ns']:.2f}"


def push_sweep_table(name: str, push: Json, label: str) -> list[str]:
    dirs = push['directions']
    before = load_before(name)
    rows = [['robust threshold [N s]', *[threshold(d) for d in dirs]]]
    if before:
        was = {d['direction_deg']: d for d in before['directions']}
        rows.append(['before [N s]', *[threshold(was[d['direction_deg']])
                                       if d['direction_deg'] in was else '-' for d in dirs]])
    rows += [['worst swing, phase', *[f"{d.get('worst_swing', 'right')} "
                                      f"{d['worst_phase']:.2f}" for d in dirs]],
             ['target met', *['yes' if d['target_met'] else 'no' for d in dirs]]]
    return [source(name, push),
            f"{label}: robust threshold = the largest impulse recovered at every swing, phase "
            f"and seed (target {push['target_Ns']:.1f} N s, twice the paper's "
            f"{push['paper_push_Ns']:.1f} N s; an upper bound of the search is marked >=); "
            f"{push['trials']} trials in {push['wall_time_s'] / 60:.1f} min." +
            before_note(before),
            table(['direction [deg]', *[f"{d['direction_deg']:.0f}" for d in dirs]], rows)]


def section_sweeps() -> str:
    parts = ['## Sweeps past the paper (docs/sweeps.md)']
    for name, label in (('sweeps/sweep_push.json', 'Standing (stepping in place)'),
                        ('sweeps/walking/sweep_push.json', 'Walking')):
        push = load(name)
        if push:
            vx = push['config'].get('command_vx_mps', 0.0)
            parts += push_sweep_table(name, push, f'{label} at {vx:.1f} m/s' if vx else label)
    terrain = load('sweeps/sweep_terrain.json')
    if terrain:
        before = load_before('sweeps/sweep_terrain.json')
        was = {r['height_bound_m']: r for r in (before or {}).get('rates', [])}
        parts += [source('sweeps/sweep_terrain.json', terrain) + before_note(before),
                  table(['obstacle height bound', 'successes', 'rate', 'before', 'target met',
                         'right steps on box', 'failures by cause'],
                        [[f"{r['height_bound_m'] * 100:.0f} cm",
                          f"{r['successes']} / {r['trials']}", f"{r['rate']:.0%}",
                          f"{was[r['height_bound_m']]['rate']:.0%}"
                          if r['height_bound_m'] in was else '-',
                          '-' if r.get('target_rate') is None else
                          f"{'yes' if r['target_met'] else 'no'} (>= {r['target_rate']:.0%})",
                          f"{r['box_step_fraction']:.0%}",
                          '; '.join(f'{n} x {c}' for c, n in r.get('causes', {}).items())
                          or '-'] for r in terrain['rates']])]
    return '\n\n'.join(parts) if len(parts) > 1 else ''


def section_estimator(paper: Json | None, est: Json | None) -> str:
    """The estimate against the truth on the paper's scenarios, and its cost."""
    parts = ['## State estimation (docs/estimator.md)']
    if paper:
        rows = []
        for r in paper['runs']:
            e = r.get('estimator')
            if not e or not e.get('samples'):
                continue
            rows.append([r['name'], f"{r['sim_time_s']:.0f} s",
                         'no' if not r['fell'] and not r['fault'] else 'YES',
                         f"{e['horizontal_velocity_error_mps']['rms']:.4f} / "
                         f"{e['horizontal_velocity_error_mps']['max']:.3f}",
                         f"{e['height_error_m']['rms'] * 1e3:.2f} / "
                         f"{e['height_error_m']['max'] * 1e3:.1f}",
                         f"{e['tilt_error_deg']['rms']:.2f} / {e['tilt_error_deg']['max']:.2f}"])
        parts += [source('paper.json', paper) + ': the paper\'s scenarios walked on the '
                  'estimate; errors after the settle time, RMS / max.',
                  table(['run', 'walked', 'fell or fault', 'horizontal velocity [m/s]',
                         'height [mm]', 'tilt [deg]'], rows)]
    if est:
        u = est['update_us']
        parts += [source('estimator.json', est),
                  f"One update (checks, attitude, leg kinematics, predict, correct) on the "
                  f"{est['frames']} frames of a {est['duration_s']:.0f} s walk, "
                  f"{est['passes']} interleaved passes: compiled "
                  f"{u['compiled']['median_us']:.1f} us median ({u['compiled']['p99_us']:.1f} "
                  f"p99), numpy reference {u['numpy']['median_us']:.1f} us "
                  f"({u['numpy']['p99_us']:.1f})."]
    return '\n\n'.join(parts) if len(parts) > 1 else ''


def velocity_table(vel: Json) -> str:
    """Each command step of walk_velocity: its steady error for each seed."""
    runs = vel['runs']
    steps = runs[0]['velocity_tracking']['steps']
    rows = []
    for i, step in enumerate(steps):
        vx, vy = step['command_mps']
        errors = [r['velocity_tracking']['steps'][i]['error_mps'] for r in runs]
        rows.append([f"{step['from_s']:.0f} s", f'{vx:+.1f}, {vy:+.1f}',
                     *('-' if e is None else f'{e:.3f}' for e in errors)])
    rows.append(['walked', '', *(f"{r['sim_time_s']:.0f} s"
                                 + ('' if not r['fault'] else ' (fault)') for r in runs)])
    rows.append(['heading at the end', '', *(f"{r['final_yaw_deg']:+.1f} deg" for r in runs)])
    return table(['from', 'command vx, vy [m/s]',
                  *(f"seed {r['seed']}: error [m/s]" for r in runs)], rows)


def section_velocity(vel: Json | None) -> str:
    if not vel:
        return ''
    return '\n\n'.join(['## Velocity commands (docs/planner.md)', source('velocity.json', vel),
                        'The scenario\'s command steps on the estimate with the paper\'s sensor '
                        'noise; the steady error is the norm of the mean velocity error once '
                        'settled (heading frame), report.json\'s `velocity_tracking`.',
                        velocity_table(vel)])


def section_robots(data: Json | None) -> str:
    """Each shipped robot with the same stack, side by side (bench/robots.py)."""
    if not data:
        return ''
    robots = data['robots']
    names = list(robots)

    def row(label: str, cell) -> list[str]:
        return [label, *(cell(robots[n]) for n in names)]

    def walked(r: Json) -> str:
        w = r['walk']
        return ('no fall' if not w['fell'] and w['fault'] is None else
                'FELL' if w['fell'] else 'FAULT') + f", {w['sim_time_s']:.0f} s"

    def cpu(r: Json) -> str:
        d = r['dds_lockstep']
        if d['control_cpu_per_tick_us'] is None:
            return f"- (exit {d['exit_code']})"
        return (f"{d['control_cpu_per_tick_us']:.0f} us ({d['cost_ratio']:.1f} x its kernels "
                f"{d['kernel_median_us']:.0f} us)")

    def dds(r: Json) -> str:
        d = r['dds_lockstep']
        if d['exit_code'] != 0:
            return f"exit {d['exit_code']}: {d['summary']}"
        return f"{d['steps']} steps, no fall, {d['real_time_factor']:.2f}x real time"

    rows = [row('mass, CoM height', lambda r: f"{r['mass_kg']:.3f} kg, {r['com_height_m']:.2f} m"),
            row(f"core runner, noise, {data['duration_s']:.0f} s", walked),
            row('steps, cadence', lambda r: f"{r['walk']['steps']}, "
                f"{r['walk']['cadence_steps_per_s']:.2f} steps/s"),
            row('mean swing', lambda r: f"{r['walk']['swing_time_s']['mean']:.4f} s"),
            row('CoM band (settled)', lambda r: mm(r['walk']['com_height_m']['band'])),
            row('push of the paper\'s 0.144 m/s, while walking, noise: recovered',
                lambda r: f"{r['push_Ns']:.2f} N s: {sum(p['recovered'] for p in r['pushes'])}"
                f" of {len(r['pushes'])} directions"),
            row(f"lock-step DDS {data['dds_duration_s']:.0f} s, noise, recorded", dds),
            row('control CPU per tick (that DDS walk, composed)', cpu)]
    text = ('The same stack and code on each robot file, on the estimate with the paper\'s '
            'sensor noise; Bolt\'s parameters are the paper robot\'s scaled by dynamic '
            'similarity (biped_core.scaling), with its own standing pose and reach '
            '(config/robots/bolt.yaml).')
    parts = ['## Robots (docs/robots.md)', source('robots.json', data), text,
             table(['figure', *names], rows)]
    return '\n\n'.join(parts)


def margins_rows(margins: Json) -> list[list[str]]:
    rows = []
    for t in margins['trials']:
        case = t['case']
        walked = 'yes' if t['walked'] else f"NO ({t['walked_s']:.1f} s)"
        recovered = {True: 'yes', False: 'NO', None: '-'}[t['push_recovered']]
        band = '-' if t['com_band_m'] is None else f"{t['com_band_m'] * 1e3:.1f}"
        target = 'walk + push' if case.get('push_required', True) else 'walk'
        met = t['walked'] and (t['push_recovered'] or not case.get('push_required', True))
        rows.append([case['label'], 'goal' if case['goal'] else 'bar', target,
                     'yes' if met else 'NO', walked, band, recovered])
    return rows


def margins_table(margins: Json) -> str:
    return table(['error (alone)', 'bar or goal', 'target', 'met',
                  f"walked {margins['config']['duration_s']:.0f} s", 'CoM band [mm]',
                  f"{margins['config']['push_Ns']:.1f} N s push recovered"],
                 margins_rows(margins))


def section_margins(margins: Json | None) -> str:
    if not margins:
        return ''
    return '\n\n'.join(['## Sim-to-real margins (docs/margins.md)',
                        source('sweeps/sweep_margins.json', margins), margins_table(margins),
                        '![margins](../bench/results/sweeps/margins.png)'])


def section_band_levers(levers: Json | None) -> str:
    """Each lever on the CoM band: the band flat and with noise, and the walking pushes."""
    if not levers:
        return ''
    rows = []
    for lever in levers['levers']:
        bands, outcomes = lever['bands'], lever['outcomes']
        settings = ', '.join(f'`{k}={v}`' for k, v in lever['overrides'].items()) or '-'
        failed = '; '.join(f'{n} {kind}' for kind, n in sorted(outcomes.items())
                           if kind != 'recovered') or '-'
        rows.append([lever['lever'], settings, mm(bands['flat']['band_m']),
                     mm(bands['noise']['band_m']),
                     f"{outcomes.get('recovered', 0)} / {lever['pushes']}", failed])
    return '\n\n'.join([
        '## Levers on the CoM band and the walking push (docs/wbos.md)',
        source('band_levers.json', levers),
        f"On the estimate, {levers['duration_s']:.0f} s walks; pushes of "
        f"{levers['impulse_Ns']} N s while walking at {levers['walk_vx_mps']} m/s, "
        f"{levers['directions']} directions x both swings x {levers['phases']} phases, seed 0. "
        'Target: band <= 1.5 mm without losing a push.',
        table(['lever', 'parameters', 'flat band', 'noise band', 'pushes recovered',
               'not recovered'], rows)])


def section_controller(qp: Json) -> str:
    t, r, a = qp['timing_us'], qp['ratios'], qp['agreement']
    rows = [[name, f"{v['median']:.1f}", f"{v['p99']:.1f}", f"{v['p99_over_median']:.2f}"]
            for name, v in t.items()]
    return '\n\n'.join([
        '## Controller tick: WBOS, the Pinocchio floor, the QP baseline (docs/qp_baseline.md)',
        source('qp_vs_wbos.json', qp),
        f"{qp['states']} recorded closed-loop states, {qp['passes']} interleaved passes.",
        table(['method', 'median [us]', 'p99 [us]', 'p99 / median'], rows),
        f"WBOS / floor {r['wbos_over_floor_median']:.1f}x (median); QP / WBOS "
        f"{r['qp_over_wbos_median']:.2f}x (median), {r['qp_over_wbos_p99']:.2f}x (p99). QP "
        f"torque = WBOS torque to {a['max_relative_torque_difference']:.1e} (relative) on "
        f"{a['states_compared']} states without an active inequality "
        f"({a['states_with_active_inequality']} had one, a WBOS contact guard acted on "
        f"{a['wbos_guard_acted']}); ProxQP "
        f"{qp['solver']['iterations_median']:.0f} iterations median."])


def section_period(period: Json | None) -> str:
    if period is None:
        return ''
    med = statistics.median
    return '\n\n'.join([
        source('sim_period.json', period),
        f"One physics period of the simulator (`ScenarioSim.act`: the torques, the push, "
        f"MuJoCo's steps, the trace's row, the fall check), medians of "
        f"{len(period['compiled_act_us'])} alternating {period['duration_s']:g} s walks: "
        f"compiled {med(period['compiled_act_us']):.1f} us (its MuJoCo steps "
        f"{med(period['mujoco_step_us']):.1f} us), the Python reference "
        f"{med(period['reference_act_us']):.1f} us."])


def section_core(core: Json) -> str:
    rtf, c = core['real_time_factor'], core['components']
    names = [k[:-len('_median_us')] for k in c if k.endswith('_median_us')]
    parts = [
        '## Core runner (simulator + walking stack, one process)', source('core_rtf.json', core),
        f"Real-time factor over {core['repeats']} x {core['duration_s']:.0f} s: median "
        f"**{rtf['median']:.2f}x** (best {rtf['best']:.2f}x, worst {rtf['worst']:.2f}x).",
        table(['component', 'median [us]', 'p99 [us]'],
              [[n, f"{c[n + '_median_us']:.1f}", f"{c[n + '_p99_us']:.1f}"] for n in names])]
    k = core.get('tick_against_kernels')
    if k:
        parts.append(f"The tick (one physics step to the next, median) "
                     f"{k['tick_median_us']:.0f} us against its kernels "
                     f"{k['kernels_median_us']:.0f} us (MuJoCo step "
                     f"{k['mujoco_step_median_us']:.0f}, compiled WBOS "
                     f"{k['wbos_tick_median_us']:.0f}, compiled estimator "
                     f"{k['estimator_update_median_us']:.0f}): **{k['tick_over_kernels']:.2f}x**.")
    return '\n\n'.join(parts)


def section_dds(rt: Json | None, ping: Json | None, cpu: Json | None,
                cost: Json | None) -> str:
    parts = ['## Over DDS: wall-clock time and lock-step (docs/realtime.md)']
    if rt:
        parts.append(source('realtime.json', rt))
        rows = []

        def cost_cell(x: Json) -> str:
            if not x.get('cost_ratio'):
                return '-'
            return (f"{x['control_cpu_per_tick_us']:.0f} us = {x['cost_ratio']:.2f} x "
                    f"{x['kernel_median_us_sum']:.0f} us")

        def stalls_cell(x: Json) -> str:
            if x.get('stalls') is None:
                return '-'
            steal = '-' if x.get('steal_s') is None else f"{x['steal_s']:.2f}"
            return (f"{x['stalls']}: {x['stall_ticks_missed']} / "
                    f"{x['longest_late_ms']:.0f} / {steal}")

        def clock(x: Json) -> str:
            if x.get('wall_clock_phase_sim_s') is None:
                return '-'
            return (f"{x['wall_clock_phase_sim_s']:.1f} s in "
                    f"{x['wall_clock_phase_wall_s']:.1f} s")
        for compose, runs in rt['realtime'].items():
            for i, x in enumerate(runs):
                rows.append([f'realtime, {x["composed"]}', f'{i + 1}', f"{x['sim_time_s']:.0f} s",
                             'yes' if x['fell'] else 'no',
                             f"{x['missed_deadline_rate'] * 100:.2f} %",
                             f"{x['latency_p50_ms']:.2f} / {x['latency_p99_ms']:.2f} / "
                             f"{x['latency_max_ms']:.1f}", clock(x), cost_cell(x), str(x['lost']),
                             stalls_cell(x)])
        for compose, x in rt['lockstep'].items():
            rows.append([f'lock-step, {x["composed"]}', '1', f"{x['sim_time_s']:.0f} s",
                         'yes' if x['fell'] else 'no',
                         f"{x['real_time_factor']:.2f}x real time",
                         f"{x['latency_p50_ms']:.2f} / {x['latency_p99_ms']:.2f} / "
                         f"{x['latency_max_ms']:.1f}", '-', cost_cell(x), str(x['lost']), '-'])
        parts.append(table(['mode, composition', 'run', 'simulated', 'fell',
                            'missed deadlines (or speed)',
                            'state-to-command p50 / p99 / max [ms]',
                            'simulated in wall time (on the clock)',
                            'control CPU per tick = x kernels', 'messages lost',
                            'stalls: missed / longest [ms] / steal [s]'], rows))
        parts.append('The control CPU per tick is the control processes\' CPU time per '
                     'simulated tick; the kernels, the sum of the medians of the MuJoCo step, '
                     'the compiled estimator update, the compiled WBOS tick and the planner\'s '
                     'update, measured in the same run (report.json `timing.cost`). A stall is '
                     'a loop 3 or more periods late (the computer, not the tick: '
                     'docs/realtime.md); steal, the hypervisor\'s steal time on the control '
                     'CPUs (report.json `timing.late`).')
        parts.append(table(['control rate', 'fell', 'missed deadlines', 'latency p99 [ms]'],
                           [[f"{x['rate_hz']:.0f} Hz", 'yes' if x['fell'] else 'no',
                             f"{x['missed_deadline_rate'] * 100:.2f} %",
                             f"{x['latency_p99_ms']:.2f}"] for x in rt['rates']]))
        parts.append(f"Highest control rate with no fall and <= 1 % missed: "
                     f"**{rt['highest_rate_hz'] or 'none'} Hz**.")
    if ping:
        parts += [source('pingpong.json', ping),
                  f"Bare rclpy ping-pong between two processes (the DDS floor): round trip p50 "
                  f"{ping['p50_ms']:.3f} ms, p99 {ping['p99_ms']:.3f} ms over {ping['count']}."]
    if cpu:
        parts += [source('cpu_per_node.json', cpu), table(
            ['process', 'CPU per 1 ms tick'],
            [[n, f'{v:.2f} ms'] for n, v in cpu['cpu_ms_per_tick'].items()]
            + [['sum', f"{cpu['cpu_ms_per_tick_sum']:.2f} ms"]])]
    if cost:
        parts += [source('message_cost.json', cost),
                  f"One rclpy message between two processes here: publish call p50 "
                  f"{cost['publish_p50_us']:.1f} us; the subscriber's CPU per message received "
                  f"{cost['cpu_per_message_us']:.1f} us."]
    return '\n\n'.join(parts) if len(parts) > 1 else ''


def section_middleware(mw: Json | None, make: Json | None) -> str:
    parts = []
    if mw:
        local = mw['in_process']
        remote = mw['per_message_cpu_us_to_another_process']
        parts += ['## Middleware primitives (docs/realtime.md)', source('middleware_cost.json', mw),
                  table(['primitive (one rclpy process)', 'us'],
                        [[k.replace('_us', '').replace('_', ' '), f'{v:.2f}']
                         for k, v in local.items()]),
                  table(['publish to a reader in another process, '
                         f"{mw['topics']} topics a 1 ms tick", 'CPU per message [us]'],
                        [[k.replace('_', ' '), f'{v:.1f}'] for k, v in remote.items()]
                        + [['(no reader)', f"{mw['per_message_cpu_us_with_no_reader']:.1f}"]])]
    if make:
        parts += ['## `make walk`', source('make_walk.json', make), table(
            ['run', 'wall [s]', 'start-up [s]', 'walk [s]', 'report [s]', 'exit'],
            [[str(i + 1), f"{r['wall_s']:.1f}", f"{r['startup_s']:.1f}", f"{r['walk_s']:.1f}",
              f"{r['report_s']:.1f}", str(r['exit_code'])] for i, r in enumerate(make['runs'])])]
    return '\n\n'.join(parts)


def section_viewing(view: Json | None) -> str:
    if not view:
        return ''
    names = {'without_tf': 'without robot_tf (`--no-tf`)', 'with_tf': 'with robot_tf',
             'with_tf_and_viewer': 'with robot_tf and a live `biped view`, a browser connected',
             'with_tf_and_a_busy_loop': 'with robot_tf and a busy loop on the other CPU '
                                        '(reference)'}
    processes = ['container', 'robot_tf', 'biped_view']

    def cell(runs: list, process: str) -> str:
        values = sorted(r[process] for r in runs if process in r)
        if not values:
            return '-'
        return f"{statistics.median(values):.3f} ms ({values[0]:.3f}-{values[-1]:.3f})"
    rows = [[names[v], *(cell(runs, p) for p in processes)] for v, runs in view['runs'].items()]
    control = view['control_ms_per_tick']
    base = control['without_tf']
    change = ', '.join(f"{names[v]} {(c / base - 1) * 100:+.0f} %"
                       for v, c in control.items() if v != 'without_tf')
    spread = [r['container'] for r in view['runs']['without_tf']]
    return '\n\n'.join([
        '## Seeing the robot (docs/viewing.md)', source('viewing_cost.json', view),
        f"CPU per 1 ms tick of a lock-step walk (no bag, the control path composed): median "
        f"(lowest-highest) of {view['repeats']} interleaved runs, each over "
        f"{view['duration_s'] - 3:.0f} s of its walk. The control path is the container "
        f"(bridge, estimator, controller, planner); robot_tf and biped view run on the "
        f"other CPU.", table(['run', 'control path', 'robot_tf', 'biped view'], rows),
        f"The control path's median against the runs without robot_tf: {change}; the runs "
        f"without it alone spread by {(max(spread) / min(spread) - 1) * 100:.0f} % (this "
        f"machine's speed varies from run to run)."])


def section_recorder(name: str, rec: Json) -> str:
    med = rec['median']
    lo, hi = rec['controller_tick_change_pair_median_90pct']
    received = sorted({r['received'] for r in rec['runs']['with_recorder']})
    return '\n\n'.join([
        f"### {len(rec['messages_lost'])} pairs of {rec['duration_s']:.0f} s walks",
        source(name, rec), table(['figure', 'value'], [
            ['controller tick change with the recorder (median over pairs, 90 % interval)',
             f"{rec['controller_tick_change_pair_median'] * 100:+.1f} % ({lo * 100:+.1f} .. "
             f"{hi * 100:+.1f} %)"],
            ['controller tick p50 without / with',
             f"{med['without_recorder']['controller_p50_us']:.0f} / "
             f"{med['with_recorder']['controller_p50_us']:.0f} us"],
            ['lock-step real-time factor without / with',
             f"{med['without_recorder']['real_time_factor']:.2f} / "
             f"{med['with_recorder']['real_time_factor']:.2f}"],
            ['messages recorded per run', ', '.join(str(r) for r in received)],
            ['messages lost', ', '.join(str(n) for n in rec['messages_lost'])]])])


def section_beyond(hosts: Json | None, scaling: Json | None) -> str:
    """Two hosts against one, and the sweeps' throughput by executor and workers."""
    parts = ['## Beyond one machine (docs/hosts.md, docs/sweeps.md)']
    if hosts and 'median' in hosts:
        med = hosts['median']
        crossed = [x['veth_bytes_per_tick'] for x in hosts['runs']['two_hosts']]
        parts += [source('two_hosts.json', hosts),
                  f"Lock-step `biped walk --mode dds --compose none`, {hosts['duration_s']:.0f} "
                  f"s, no bag, {hosts['repeats']} runs of each, alternating; medians. Two "
                  'hosts: the bridge in one network namespace, the estimator, controller and '
                  'planner in another, joined by a veth pair; one host: all in one.',
                  table(['', 'wall time [s]', 'real-time factor',
                         'state-to-command latency p50 [ms]', 'p99 [ms]'],
                        [[arm.replace('_', ' '), f"{m['wall_time_s']:.1f}",
                          f"{m['real_time_factor']:.2f}", f"{m['latency_p50_ms']:.3f}",
                          f"{m['latency_p99_ms']:.3f}"] for arm, m in med.items()]),
                  'Bytes over the veth per control tick, robot host sent / received: ' +
                  ', '.join(f"{c['robot_sent']:.0f} / {c['robot_received']:.0f}"
                            for c in crossed) + '.']
    elif hosts:
        parts += [source('two_hosts.json', hosts), hosts.get('skipped', '')]
    if scaling:
        rate, eff = scaling['trials_per_minute'], scaling['two_worker_efficiency']
        expected = scaling['expected_trials_per_minute']
        parts += [source('sweep_scaling.json', scaling),
                  f"A push sweep of {scaling['directions']} directions x {scaling['phases']} "
                  'phases x 1 seed (right swing), trials per minute of its wall time (worker '
                  'or Ray start-up included); identical trials on every executor: '
                  f"{'yes' if scaling['identical_trials'] else 'NO'}.",
                  table(['executor', '1 worker', '2 workers', '2-worker efficiency',
                         *[f'expected on {n} CPUs' for n in expected['local']]],
                        [[ex, f"{rate[f'{ex}_1']:.1f}", f"{rate[f'{ex}_2']:.1f}",
                          f'{eff[ex]:.2f}', *[f'{v:.0f}' for v in expected[ex].values()]]
                         for ex in ('local', 'ray')]),
                  'Expected = N x the 1-worker rate x the 2-worker efficiency: trials are '
                  'independent, and a bisection round keeps one trial per unfinished case in '
                  f"flight ({scaling['default_sweep_cases']} for the default push sweep), so "
                  'the estimate holds up to that many CPUs, if the cluster\'s CPUs are as fast '
                  'as these.']
    return '\n\n'.join(parts) if len(parts) > 1 else ''


def section_safety(kill: Json | None, soak: Json | None) -> str:
    parts = ['## Safety and endurance']
    if kill:
        walls, sims = kill['wall_ms_since_last_command'], kill['sim_ms_since_last_command']
        parts += [source('kill_controller.json', kill),
                  f"Controller SIGKILLed in a realtime walk, {kill['trials']} trials (transport "
                  f"{kill['transports']}): the bridge entered safe mode {min(walls):.1f}-"
                  f"{max(walls):.1f} ms of wall time and {min(sims):.1f}-{max(sims):.1f} ms of "
                  f"simulated time after the last command (watchdog "
                  f"{kill['watchdog_ms']:.0f} ms)."]
    if soak:
        change = soak['change_since_minute_2']
        parts += [source('soak.json', soak),
                  f"{soak['minutes']:.0f} simulated minutes of walking: resident memory "
                  f"{soak['rss_at_minute_2_mb']:.2f} MB at minute 2, {soak['rss_at_end_mb']:.2f}"
                  f" MB at the end ({change * 100:+.2f} %); fell: {soak['fell']}."]
    return '\n\n'.join(parts) if len(parts) > 1 else ''


def _provenance(summary: Json) -> str:
    """Which steps the summary's run ran, and which it read from their files."""
    wall = f"{summary['wall_time_s']:.0f} s"
    if summary.get('only'):
        return (f"The steps {', '.join(f'`{n}`' for n in summary['only'])} ran in this run "
                f'({wall}); the others are their JSON files, each with its date and code '
                'revision in its section below. ')
    if summary.get('resumed_at'):
        return (f"One run of every step, resumed at `{summary['resumed_at']}` (the steps "
                f'before it from their JSON files of the same day; {wall} from there). ')
    return f'One run of every step ({wall} in all). '


def section_targets(summary: Json) -> str:
    def met(value: bool | None) -> str:
        return '' if value is None else ('yes' if value else '**no**')
    before = load_before('all.json')
    was = {r['figure']: r['value'] for r in (before or {}).get('rows', [])}
    rows = [[r['figure'], r['value'],
             was[r['figure']] if was.get(r['figure'], r['value']) != r['value'] else '',
             r['target'] or '-', met(r['met']), r.get('goal') or '-', met(r.get('goal_met')),
             r.get('why', '') if r['met'] is False or r.get('goal_met') is False else '']
            for r in summary['rows']]
    return '\n\n'.join(['## Side by side: `make bench`', source('all.json', summary),
                        _provenance(summary) +
                        'Where a bar or a goal is not met, the last column says why, from '
                        'the same run\'s figures.' + before_note(before) +
                        (' Empty where the figure did not change.' if before else ''),
                        table(['figure', 'value', 'before', 'bar', 'met', 'goal', 'met',
                               'why not'], rows)])


def page() -> str:
    parts: list[str] = ['# Benchmarks', (
        'Written by `bench/report.py` from the JSON files in `bench/results/` (`make bench` '
        'runs every benchmark and then this); nothing here is typed by hand. Each section '
        'names the command and the machine of its file. This machine\'s speed varies by up '
        'to 2.5x from run to run (a 2-core VM): compare figures of one run, or use the '
        'paired benchmarks (`bench/ab_core.py`, `bench/recorder.py`).')]
    steps: list[tuple[str, Callable[[], str]]] = [
        ('all.json', lambda: section_targets(load('all.json'))),
        ('paper.json', lambda: section_paper(load('paper.json'))),
        ('estimator.json', lambda: section_estimator(load('paper.json'), load('estimator.json'))),
        ('core_rtf.json', lambda: section_core(load('core_rtf.json'))),
        ('sim_period.json', lambda: section_period(load('sim_period.json'))),
        ('qp_vs_wbos.json', lambda: section_controller(load('qp_vs_wbos.json'))),
    ]
    for name, make in steps:
        if load(name):
            parts.append(make())
    parts.append(section_dds(load('realtime.json'), load('pingpong.json'),
                             load('cpu_per_node.json'), load('message_cost.json')))
    parts.append(section_middleware(load('middleware_cost.json'), load('make_walk.json')))
    parts.append(section_viewing(load('viewing_cost.json')))
    recorders = [n for n in ('recorder.json', 'recorder_60s.json') if load(n)]
    if recorders:
        parts.append('## What recording costs (docs/bags.md)')
        parts += [section_recorder(n, load(n)) for n in recorders]
    parts += [section_velocity(load('velocity.json')), section_robots(load('robots.json')),
              section_sweeps(),
              section_margins(load('sweeps/sweep_margins.json')),
              section_band_levers(load('band_levers.json')),
              section_safety(load('kill_controller.json'), load('soak.json')),
              section_beyond(load('two_hosts.json'), load('sweep_scaling.json'))]
    return '\n\n'.join(p for p in parts if p) + '\n'


def _between(text: str, begin: str, end: str, body: str) -> str:
    if begin not in text:
        return text
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f'{head}{begin}\n{body}\n{end}{tail}'


def readme_with_table(readme: str) -> str:
    """The README's paper-vs-ours table, from the results (the other tables are on the
    benchmark page only)."""
    paper = load('paper.json')
    return readme if paper is None else _between(readme, BEGIN, END, paper_table(paper))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', action='store_true',
                        help='exit 1 if docs/benchmarks.md or the README table are stale')
    args = parser.parse_args()
    text, readme = page(), README.read_text()
    new_readme = readme_with_table(readme)
    if args.check:
        stale = [str(p.relative_to(ROOT)) for p, old, new in
                 ((PAGE, PAGE.read_text() if PAGE.is_file() else '', text),
                  (README, readme, new_readme)) if old != new]
        if stale:
            print(f'stale: {", ".join(stale)}; regenerate with .venv/bin/python '
                  'bench/report.py', file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(text)
    README.write_text(new_readme)
    print(f'-> {PAGE.relative_to(ROOT)}, {README.relative_to(ROOT)} (paper table)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
