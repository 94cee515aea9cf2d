"""``biped sweep margins``: each sim-to-real error alone (biped_sim.sweeps.margins), a table
and a figure (docs/margins.md)."""
from __future__ import annotations

import argparse
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from biped_cli.results import code_revision, write_result
from biped_sim.sweeps.margins import MarginsConfig, MarginTrial, default_cases
from biped_sim.sweeps.trials import Plant


def add_parser(sub) -> argparse.ArgumentParser:
    margins = sub.add_parser('margins', help='sim-to-real margins: model error, friction and '
                             'delays, each alone, with the paper\'s push (docs/margins.md)')
    margins.add_argument('--duration', type=float, default=60.0, help='walk per trial [s]')
    margins.add_argument('--push-time', type=float, default=20.0,
                         help='the 4.2 N s lateral push at this time [s]')
    margins.add_argument('--only', nargs='+', default=None, metavar='FAMILY',
                         choices=('nominal', 'mass', 'com', 'friction', 'delay'),
                         help='run only these families of cases')
    return margins


def run_margins(args: argparse.Namespace, plant: Plant, executor, info: dict[str, Any],
                command: str) -> int:
    from biped_core.errors import ConfigError

    from biped_cli.sweep.journal import sweep_journal as journal
    from biped_cli.sweep.sweep_run import sweep_margins
    if not 0.0 < args.push_time < args.duration:
        raise ConfigError(f'--push-time must be in (0, --duration) s, got {args.push_time}')
    config = MarginsConfig(args.duration, args.push_time)
    cases = [c for c in default_cases() if args.only is None or c.family in args.only]
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    header = {**asdict(config), 'cases': [c.label for c in cases]}
    with executor as workers, journal(args, header) as kept:
        trials = sweep_margins(plant, config, cases, workers, kept, not args.no_progress)
    wall = time.perf_counter() - start
    report = {'command': command, 'config': asdict(config),
              'trials': [asdict(t) for t in trials],
              'bars_met': all(t.case.met(t) for t in trials if not t.case.goal),
              'goals_met': all(t.case.met(t) for t in trials),
              'wall_time_s': wall, 'machine': info, 'revision': code_revision()}
    write_result(args.out / 'sweep_margins.json', report)
    margins_figure(trials, args.out / 'margins.png')
    print(margins_table(trials))
    print(f'{len(trials)} trials in {wall:.0f} s wall on {args.jobs} jobs -> '
          f'{args.out / "sweep_margins.json"}, {args.out / "margins.png"}')
    return 0


def _mark(value: bool | None) -> str:
    return {True: 'yes', False: 'NO', None: '-'}[value]


def margins_table(trials: list[MarginTrial]) -> str:
    """Markdown: one row per case."""
    rows = ['| case | bar or goal | target | met | walked | CoM band [mm] | push recovered | '
            'estimator velocity RMS [m/s] |', '|---|---|---|---|---|---|---|---|']
    for t in trials:
        band = '-' if t.com_band_m is None else f'{t.com_band_m * 1e3:.1f}'
        vel = '-' if t.estimator_velocity_rms_mps is None else \
            f'{t.estimator_velocity_rms_mps:.3f}'
        walked = 'yes' if t.walked else f'NO ({t.walked_s:.1f} s)'
        target = 'walk + push' if t.case.push_required else 'walk'
        rows.append(f'| {t.case.label} | {"goal" if t.case.goal else "bar"} | {target} | '
                    f'{_mark(t.case.met(t))} | {walked} | {band} | {_mark(t.push_recovered)} | '
                    f'{vel} |')
    return '\n'.join(rows)


def margins_figure(trials: list[MarginTrial], path: Path) -> None:
    """One panel per family: CoM band against the magnitude of the error, green where the
    robot walked and recovered the push, red where it did not; the nominal band dashed."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    families = [('mass', 'model mass scale'), ('com', 'torso CoM offset [cm] (x o, y s)'),
                ('friction', 'friction scale'), ('delay', 'actuation + sensing delay [ms]')]
    nominal = next((t for t in trials if t.case.family == 'nominal'), None)
    fig, axes = plt.subplots(1, len(families), figsize=(14, 3.6), sharey=True)
    for ax, (family, xlabel) in zip(axes, families):
        for t in (t for t in trials if t.case.family == family):
            ok = t.case.met(t)
            marker = 's' if 'y +' in t.case.label else 'o'
            band = 0.0 if t.com_band_m is None else t.com_band_m * 1e3
            ax.scatter([t.case.magnitude], [band], s=60, marker=marker,
                       color='C2' if ok else 'C3', edgecolor='k' if t.case.goal else 'none')
            ax.annotate('' if ok else ('fell' if not t.walked else 'push lost'),
                        (t.case.magnitude, band), fontsize=8, xytext=(4, 4),
                        textcoords='offset points')
        if nominal is not None and nominal.com_band_m is not None:
            ax.axhline(nominal.com_band_m * 1e3, color='0.4', ls='--', lw=1, label='nominal')
        ax.set_xlabel(xlabel)
        ax.set_title(family)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel('CoM height band [mm]')
    if nominal is not None and nominal.com_band_m is not None:
        axes[0].legend(loc='lower left', fontsize=8)
    fig.suptitle('Sim-to-real margins (green: target met - walked and recovered the 4.2 N s '
                 'push; delays: walked; red: not; black edge: goal magnitude)', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
