"""Benchmark: CPU time each node uses per control tick in a lock-step walk (docs/ros.md).

Runs ``biped walk --mode dds`` twice, for 1 s and for ``--duration`` s of simulated time
(with the recorder unless ``--no-bag``), sampling every node's CPU time (user + system,
/proc/<pid>/stat) until it exits; the difference of the two runs, divided by the difference
of their ticks, is each node's CPU per tick without its start-up. Prints it per node and
summed, the figure to hold against the machine's CPU count. Linux only. Writes
``bench/results/cpu_per_node.json``. Asserts nothing.

    .venv/bin/python bench/cpu_per_node.py [--duration 15] [--no-bag]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import save

NODES = ('sim_bridge', 'wbos_controller', 'foot_placement_planner', 'recorder', 'robot_tf',
         'container')
PERIOD_S = 0.001


def cpu_seconds(pid: str) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def parent_of(pid: str) -> int:
    return int(Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[1])


def node_of(pid: str) -> str | None:
    cmdline = Path(f'/proc/{pid}/cmdline').read_bytes().decode(errors='replace')
    return next((n for n in NODES if f'biped_ros.{n}' in cmdline), None)


def nodes_cpu(walk_pid: int) -> dict[str, float]:
    """CPU seconds so far of each node process the `biped walk` ``walk_pid`` started (none
    of another walk's)."""
    cpu = {}
    for pid in filter(str.isdigit, os.listdir('/proc')):
        try:
            name = node_of(pid)
            if name is not None and parent_of(pid) == walk_pid:
                cpu[name] = cpu_seconds(pid)
        except OSError:
            pass                                          # the process just ended
    return cpu


def walk_cpu(duration_s: float, no_bag: bool, domain: int,
             extra: tuple[str, ...] = ()) -> dict[str, float]:
    """Each node's CPU seconds over one walk (its last sample before it exited)."""
    cpu: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        walk = subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'walk', '--mode',
                                 'dds', '--duration', str(duration_s), '--out', tmp,
                                 '--no-figures', '--no-progress',
                                 *(['--no-bag'] if no_bag else []), *extra],
                                env={**os.environ, 'ROS_DOMAIN_ID': str(domain)},
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        while walk.poll() is None:
            cpu.update(nodes_cpu(walk.pid))
            time.sleep(0.1)
        if walk.returncode not in (0, 1):
            raise SystemExit(f'biped walk failed ({walk.returncode}):\n{walk.stderr}')
    return cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=15.0)
    parser.add_argument('--no-bag', action='store_true')
    parser.add_argument('--domain', type=int, default=96)
    parser.add_argument('--compose', choices=('auto', 'none', 'control', 'all'), default='auto',
                        help='nodes in one process (biped walk --compose)')
    parser.add_argument('--timing', choices=('lockstep', 'realtime'), default='lockstep')
    parser.add_argument('--out', type=Path, default=Path('bench/results/cpu_per_node.json'))
    args = parser.parse_args()
    if args.duration <= 2.0:
        raise SystemExit('--duration must be more than 2 s (the start-up run is 1 s)')
    extra = ('--timing', args.timing, '--compose', args.compose)
    short = walk_cpu(1.0, args.no_bag, args.domain, extra)
    long = walk_cpu(args.duration, args.no_bag, args.domain, extra)
    ticks = (args.duration - 1.0) / PERIOD_S
    used = {n: long[n] - short.get(n, 0.0) for n in NODES if n in long}
    print(f'CPU per 1 ms tick of a lock-step walk ({"no bag" if args.no_bag else "recorded"}; '
          f'{args.duration:.0f} s run minus 1 s run), {os.cpu_count()} CPUs:')
    for name, seconds in used.items():
        print(f'  {name:24s} {seconds / ticks * 1e3:6.2f} ms')
    print(f'  {"sum":24s} {sum(used.values()) / ticks * 1e3:6.2f} ms')
    save(args.out, {'duration_s': args.duration, 'recorded': not args.no_bag,
                    'composed': args.compose, 'timing': args.timing,
                    'cpu_ms_per_tick': {n: s / ticks * 1e3 for n, s in used.items()},
                    'cpu_ms_per_tick_sum': sum(used.values()) / ticks * 1e3})
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
