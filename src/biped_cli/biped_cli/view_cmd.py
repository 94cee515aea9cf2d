"""``biped view [BAG]``: the robot in a browser, served locally by viser (no internet, no
ROS install needed for a bag; docs/viewing.md).

Live (no BAG): the domain's /tf, /tf_static, /robot_description and /viz/markers, as RViz
would show them, during ``biped walk`` or beside any running graph; a process of its own
that reads only robot_tf's 100 Hz topics, so the control path does not pay for it. A bag:
every recorded moment, with a time slider and a play switch. The estimate is drawn in
colour (left leg red, right leg blue), the simulator's truth as a translucent green
ghost, the foot target orange, the CoM blue with its ground point, the support polygon
green.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

from biped_core.errors import BipedError, ConfigError
from biped_core.urdf_tree import UrdfTree

from .view_scene import TRUTH_COLOUR, MarkScene, RobotScene, setup

FRAME_RATE_HZ = 30.0
SCREENSHOT_LIMIT_S = 120.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bag', nargs='?', type=Path, default=None,
                        help='a bag to replay (default: live, from ROS_DOMAIN_ID)')
    parser.add_argument('--port', type=int, default=8080, help='HTTP port (default 8080)')
    parser.add_argument('--host', default='127.0.0.1',
                        help='address to serve on (default 127.0.0.1; 0.0.0.0 for others)')
    parser.add_argument('--time', type=float, default=None, metavar='S',
                        help='bag: the moment to show first [s from its start]')
    parser.add_argument('--play', action='store_true', help='bag: play from the start')
    parser.add_argument('--no-truth', action='store_true',
                        help='do not draw the simulator\'s true robot')
    parser.add_argument('--seconds', type=float, default=None,
                        help='stop after this many seconds (default: until Ctrl-C)')
    parser.add_argument('--screenshot', type=Path, default=None, metavar='PNG',
                        help='take a picture of the view in headless Chromium (a live view: '
                        'of its newest moment), write it to PNG and stop')


def _port(value: int) -> int:
    if not 1 <= value <= 65535:
        raise ConfigError(f'--port {value}: must be in [1, 65535]')
    return value


NICE = 10          # below the stack's nodes where both share a computer (docs/viewing.md)


ALL_CPUS = frozenset(os.sched_getaffinity(0))


def keep_off_the_control_cpu() -> None:
    """Where the viewer shares the robot's computer: a lower priority (nice), and the CPUs
    biped walk leaves to the recorder and robot_tf (all but the last, which the control path
    has: biped_cli.dds.placement)."""
    os.nice(NICE)
    cpus = sorted(ALL_CPUS)
    if len(cpus) > 1:
        os.sched_setaffinity(0, cpus[:-1])


def _as_launched() -> None:
    """In the screenshot's browser, before it starts: the CPUs and priority biped view was
    started with (Chromium confined to one CPU at nice 10 stalled its page's virtual time)."""
    os.sched_setaffinity(0, ALL_CPUS)
    try:
        os.nice(-NICE)
    except PermissionError:
        pass


def run(args: argparse.Namespace) -> int:
    port = _port(args.port)
    keep_off_the_control_cpu()
    if args.seconds is not None and args.seconds <= 0:
        raise ConfigError(f'--seconds {args.seconds:g}: must be > 0')
    if args.bag is not None:
        from .view_sources import BagTimeline
        source = BagTimeline(args.bag)
        urdf = source.urdf
        if not urdf:
            raise BipedError(f'{args.bag} has no /robot_description: the viewer draws the '
                             'robot from it')
    else:
        from .view_sources import LiveGraph
        domain = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0)
        source = LiveGraph(domain)
        print(f'biped view: waiting for /robot_description on ROS_DOMAIN_ID {domain} ...',
              flush=True)
        deadline = time.monotonic() + 60.0
        while not source.urdf:
            if time.monotonic() > deadline:
                source.close()
                raise BipedError(f'no /robot_description on ROS_DOMAIN_ID {domain} within 60 '
                                 's: is a stack running there (biped walk --mode dds)?')
            time.sleep(0.05)
        urdf = source.urdf
    import viser
    tree = UrdfTree(urdf, '/robot_description')
    server = viser.ViserServer(host=args.host, port=port, verbose=False)
    try:
        return _serve(server, tree, source, args)
    finally:
        server.stop()
        if args.bag is None:
            source.close()


def _serve(server, tree: UrdfTree, source, args) -> int:
    setup(server)
    robot = RobotScene(server, tree, 'estimate')
    truth = None if args.no_truth else RobotScene(server, tree, 'truth', 'sim/',
                                                  rgb=TRUTH_COLOUR, opacity=0.35)
    marks = MarkScene(server)
    bag = args.bag is not None
    if bag:
        length_s = (source.end_ns - source.start_ns) * 1e-9
        first = 0.0 if args.time is None else args.time
        if not 0.0 <= first <= length_s:
            raise ConfigError(f'--time {first:g}: the bag holds [0, {length_s:.2f}] s')
        slider = server.gui.add_slider('time [s]', min=0.0, max=round(length_s, 2),
                                       step=0.01, initial_value=round(first, 2))
        playing = server.gui.add_checkbox('play', initial_value=args.play)
    url = f'http://{"localhost" if args.host in ("127.0.0.1", "0.0.0.0") else args.host}:' \
          f'{server.get_port()}'
    print(f'biped view: {url} ({"bag " + str(args.bag) if bag else "live"}; Ctrl-C to stop)',
          flush=True)
    end = None if args.seconds is None else time.monotonic() + args.seconds
    period = 1.0 / FRAME_RATE_HZ
    camera, camera_deadline = None, None
    try:
        while end is None or time.monotonic() < end:
            if camera is not None and camera.poll() is not None:
                return finish_screenshot(camera, args.screenshot)
            if camera is not None and time.monotonic() > camera_deadline:
                raise BipedError(f'Chromium did not write {args.screenshot} within '
                                 f'{SCREENSHOT_LIMIT_S:.0f} s')
            if args.screenshot is not None and camera is None and \
                    robot.placed == len(tree.links):     # live: once the robot is there
                camera = screenshot(url, args.screenshot)
                camera_deadline = time.monotonic() + SCREENSHOT_LIMIT_S
            tick = time.monotonic()
            if not server.get_clients() and robot.placed == len(tree.links):
                time.sleep(period)          # nobody looks: the scene waits for a browser
                continue
            if bag:
                if playing.value:
                    slider.value = round((slider.value + period) % (slider.max + period), 2)
                estimate, true, markers = source.at(source.start_ns
                                                    + round(slider.value * 1e9))
            else:
                estimate, true, markers = source.now()
            robot.show(estimate)
            if truth is not None:
                truth.show(true)
            marks.show(markers)
            time.sleep(max(0.0, period - (time.monotonic() - tick)))
    finally:
        if camera is not None:           # interrupted, or done: none of its processes stays
            try:
                os.killpg(camera.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            camera.wait()
    print('biped view: stopped', file=sys.stderr)
    return 0


CHROMIUM = ('chromium', 'chromium-browser', 'google-chrome')
CHROMIUM_FLAGS = ('--headless', '--no-sandbox', '--disable-gpu', '--disable-quic',
                  '--no-first-run', '--disable-background-networking',
                  '--disable-component-update', '--disable-sync', '--hide-scrollbars')


def screenshot(url: str, png: Path, size: str = '1000,700'):
    """Headless Chromium taking a picture of ``url`` (its WebGL in software) after 15 s of
    the page's time; returns its process."""
    import shutil
    import subprocess
    import tempfile
    browser = next((b for b in map(shutil.which, CHROMIUM) if b), None)
    if browser is None:
        raise BipedError(f'--screenshot needs Chromium ({" or ".join(CHROMIUM)} on PATH; '
                         'Debian: apt-get install chromium)')
    png = png.resolve()
    png.parent.mkdir(parents=True, exist_ok=True)
    png.unlink(missing_ok=True)
    profile = tempfile.mkdtemp(prefix='biped-view-chromium-')
    return subprocess.Popen([browser, *CHROMIUM_FLAGS, f'--user-data-dir={profile}',
                             f'--window-size={size}', '--virtual-time-budget=15000',
                             f'--screenshot={png}', url], preexec_fn=_as_launched,
                            start_new_session=True,        # its helpers go with it
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish_screenshot(camera, png: Path) -> int:
    output = camera.stdout.read() if camera.stdout else ''
    if camera.returncode != 0 or not png.is_file():
        raise BipedError(f'Chromium exited with code {camera.returncode} without writing '
                         f'{png}:\n{output[-1500:]}')
    print(f'biped view: screenshot {png}', flush=True)
    return 0
