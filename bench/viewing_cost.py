"""Benchmark: what seeing the robot costs the control path (docs/viewing.md).

Lock-step walks without a bag, in four variants, interleaved ``--repeats`` times: without
robot_tf (``biped walk --no-tf``), with it (the default: /tf, /tf_static, /viz/markers),
and with it and a live ``biped view`` attached, with a browser's connection (a websocket
client of this process that reports its camera and receives the scene updates, as a
browser on the operator's computer would: its rendering is not on the robot computer and
is not counted). A fourth variant is the reference for what any load beside the control
path costs it here: robot_tf and a busy loop (pure Python, nice 10) on the other CPUs.
Every process of the walk (and the viewer) is sampled for its CPU time (/proc) when the
walk's log says 2 s and ``--duration`` - 1 s of simulated time have passed: CPU per 1 ms
tick over that window, no start-up in it. Writes
``bench/results/viewing_cost.json``. Asserts nothing.

    .venv/bin/python bench/viewing_cost.py [--duration 15] [--repeats 2]
"""
from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from benchlib import save
from biped_ros.node_config import PROGRESS_PREFIX
from cpu_per_node import PERIOD_S, cpu_seconds, nodes_cpu

VARIANTS = {'without_tf': ('--no-tf',), 'with_tf': (), 'with_tf_and_viewer': (),
            'with_tf_and_a_busy_loop': ()}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def start_viewer(domain: int) -> tuple[subprocess.Popen, int]:
    port = free_port()
    return subprocess.Popen([sys.executable, '-m', 'biped_cli.main', 'view', '--port',
                             str(port)], env={**os.environ, 'ROS_DOMAIN_ID': str(domain)},
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True), port


def browser(port: int, stop: threading.Event, received: list[int]) -> None:
    """A browser's connection to biped view: viser's websocket, every update received."""
    import msgspec
    import viser
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect
    camera = {'type': 'ViewerCameraMessage', 'wxyz': [1.0, 0.0, 0.0, 0.0],
              'position': [1.5, 1.3, 0.95], 'fov': 1.0, 'near': 0.01, 'far': 100.0,
              'image_height': 700, 'image_width': 1000, 'look_at': [0.0, 0.0, 0.45],
              'up_direction': [0.0, 0.0, 1.0]}     # what a browser sends first
    deadline = time.monotonic() + 120
    while not stop.is_set():
        try:
            with connect(f'ws://127.0.0.1:{port}', max_size=None, open_timeout=5,
                         subprotocols=[f'viser-v{viser.__version__}']) as ws:
                ws.send(msgspec.msgpack.encode(camera))
                while not stop.is_set():
                    try:
                        received[0] += len(ws.recv(timeout=0.5))
                    except TimeoutError:
                        pass
            return
        except ConnectionClosed:         # the viewer stopped
            return
        except OSError:                  # the viewer is not serving yet
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def progress_s(log: Path) -> float:
    """The newest ``biped-progress`` of the driver's log [s of simulated time]."""
    try:
        with open(log, 'rb') as f:
            f.seek(max(0, log.stat().st_size - 400))
            lines = [ln for ln in f.read().decode(errors='replace').splitlines()
                     if ln.startswith(PROGRESS_PREFIX + ' ')]
    except OSError:
        return 0.0
    return float(lines[-1].split()[1]) if lines else 0.0


def cpu_now(walk: subprocess.Popen, viewer: subprocess.Popen | None) -> dict[str, float]:
    cpu = nodes_cpu(walk.pid)
    if viewer is not None:
        cpu['biped_view'] = cpu_seconds(str(viewer.pid))
    return cpu


def one(variant: str, duration_s: float, domain: int) -> tuple[dict[str, float], float]:
    """CPU per tick of each process of one walk, over [2 s, duration - 1 s] of it, and the
    kB the browser's connection received over the whole walk."""
    viewer, stop, received = None, threading.Event(), [0]
    if variant == 'with_tf_and_viewer':
        viewer, port = start_viewer(domain)
        threading.Thread(target=browser, args=(port, stop, received), daemon=True).start()
    busy = None
    if variant == 'with_tf_and_a_busy_loop':
        others = sorted(os.sched_getaffinity(0))[:-1] or sorted(os.sched_getaffinity(0))
        busy = subprocess.Popen(['nice', '-n', '10', sys.executable, '-c', 'while True: pass'],
                                preexec_fn=lambda: os.sched_setaffinity(0, others))
    marks = (2.0, duration_s - 1.0)
    samples: list[tuple[float, dict[str, float]]] = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            walk = subprocess.Popen(
                [sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds', '--duration',
                 str(duration_s), '--out', tmp, '--no-figures', '--no-progress', '--no-bag',
                 '--compose', 'all', *VARIANTS[variant]],
                env={**os.environ, 'ROS_DOMAIN_ID': str(domain)},
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            log = Path(tmp) / 'container.log'
            while walk.poll() is None:
                if len(samples) < 2 and (now := progress_s(log)) >= marks[len(samples)]:
                    samples.append((now, cpu_now(walk, viewer)))
                time.sleep(0.005)
            if walk.returncode != 0 or len(samples) < 2:
                raise SystemExit(f'biped walk exited with {walk.returncode} '
                                 f'({len(samples)} samples):\n{walk.stderr.read()[-3000:]}')
        if viewer is not None and viewer.poll() is not None:
            raise SystemExit(f'biped view exited ({viewer.returncode}): '
                             f'{viewer.stderr.read()[-2000:]}')
    finally:
        stop.set()
        if busy is not None:
            busy.kill()
            busy.wait()
        if viewer is not None:
            viewer.terminate()
            viewer.wait(20)
    if viewer is not None and not received[0]:
        raise SystemExit('the browser\'s connection to biped view received nothing')
    (t0, c0), (t1, c1) = samples
    ticks = (t1 - t0) / PERIOD_S
    out = {n: (c1[n] - c0.get(n, 0.0)) / ticks * 1e3 for n in c1}
    return out, received[0] / 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=15.0)
    parser.add_argument('--repeats', type=int, default=2)
    parser.add_argument('--domain', type=int, default=93)
    parser.add_argument('--out', type=Path, default=Path('bench/results/viewing_cost.json'))
    args = parser.parse_args()
    if args.duration <= 2.0:
        raise SystemExit(f'--duration {args.duration:g}: must be more than 2 s (the start-up '
                         'run is 1 s)')
    if args.repeats < 1:
        raise SystemExit(f'--repeats {args.repeats}: must be at least 1')
    runs: dict[str, list[dict[str, float]]] = {v: [] for v in VARIANTS}
    browser_kbytes = []
    for rep in range(args.repeats):
        for variant in VARIANTS:
            start = time.perf_counter()
            cpu, kbytes = one(variant, args.duration, args.domain)
            runs[variant].append(cpu)
            if variant == 'with_tf_and_viewer':
                browser_kbytes.append(kbytes)
            print(f'[{rep + 1}/{args.repeats}] {variant}: ' + ', '.join(
                f'{n} {v:.3f}' for n, v in cpu.items()) + ' ms per tick' +
                (f', the browser received {kbytes:.0f} kB' if kbytes else '') +
                f' ({time.perf_counter() - start:.0f} s)', flush=True)
    median = {v: {n: statistics.median(r[n] for r in rs if n in r)
                  for n in sorted({k for r in rs for k in r})} for v, rs in runs.items()}
    control = {v: m.get('container', 0.0) for v, m in median.items()}
    print('control path (the container) CPU per 1 ms tick, median: ' + ', '.join(
        f'{v} {c:.3f} ms' for v, c in control.items()))
    save(args.out, {'duration_s': args.duration, 'repeats': args.repeats,
                    'runs': runs, 'median_ms_per_tick': median,
                    'browser_kbytes': browser_kbytes,
                    'control_ms_per_tick': control})
    print(f'-> {args.out}')


if __name__ == '__main__':
    main()
