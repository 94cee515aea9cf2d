"""``biped report BAG``: report.json, the paper's figures, snapshots, an MP4 and report.html,
all from a bag (``biped walk`` calls it at the end of a DDS run)."""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from biped_bag.reader import Bag
from biped_core.errors import BagError
from biped_core.resources import default_config
from biped_sim.disturbance import PARKED_DEPTH_M, obstacles
from biped_sim.plant_model import Box, build_spec
from biped_sim.report import summarize

from biped_cli.report.background import Background
from biped_cli.report.outputs import Outputs
from biped_cli.report.bag_run import BagRun, load_bag_run
from biped_cli.robots import Robot
from biped_cli.stack import load_stack_config

SNAPSHOTS = 6                    # frames in the snapshot strip
VIDEO_FPS = 24                   # film's rate: software rendering is most of a report's time


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bag', type=Path, help='bag directory of a `biped walk` run')
    parser.add_argument('--out', type=Path, default=None,
                        help='output directory (default: the bag directory\'s parent)')
    parser.add_argument('--no-render', action='store_true',
                        help='skip the MuJoCo snapshots and the MP4 (the slow part)')
    parser.add_argument('--robot', default=None, metavar='NAME|PATH',
                        help='the robot of the run (config/robots/NAME.yaml or a robot file, '
                        'docs/robots.md): its URDF must be the bag\'s /robot_description; '
                        'default the paper\'s, passive_foot_biped')


def run(args: argparse.Namespace) -> int:
    out = args.out or Path(args.bag).resolve().parent
    from biped_cli.robots import DEFAULT_ROBOT, load_robot
    report = write_bag_report(Path(args.bag), out, {'mode': 'bag'},
                              render_media=not args.no_render,
                              robot=load_robot(args.robot or DEFAULT_ROBOT))
    print(f'report: {out / "report.json"}\nhtml:   {report["html"]}')
    return 1 if report['fell'] else 0


def recorder_summary(bag: Bag) -> dict[str, Any] | None:
    text = bag.info.custom_data.get('biped.recorder')
    if not text:
        return None
    data = json.loads(text)
    lost = {name: count['lost'] for name, count in data.get('topics', {}).items()
            if count.get('lost')}
    return {**{k: data[k] for k in ('received', 'lost', 'missed_before_start', 'complete',
                                    'checked_topics', 'unchecked_topics')},
            'lost_by_topic': dict(sorted(lost.items(), key=lambda item: -item[1]))}


def snapshot_times(run: BagRun) -> list[float]:
    """Around the first push (paper Fig. 6), the obstacle (Fig. 8), else the first 2 s of
    walking after settling."""
    scen = run.result.scenario
    end = run.result.sim_time_s
    if run.result.pushes:
        start = run.result.pushes[0].time_s - 0.2
    elif scen.terrain.enabled:
        start = scen.terrain.time_s
    else:
        start = min(scen.settle_time_s, max(0.0, end - 2.0))
    times = np.linspace(start, min(start + 2.0, end), SNAPSHOTS)
    return [float(t) for t in times]


def render_media_files(run: BagRun, out: Path, robot: Robot) -> dict[str, Path]:
    from biped_cli.report.render import qpos_from_state, render_run

    stack = load_stack_config(default_config())
    # the boxes where they stand once raised (the video and strip start at or after that)
    boxes = tuple(Box((b.center_world[0], b.center_world[1], b.center_world[2] + PARKED_DEPTH_M),
                      b.half_size) for b in obstacles(run.result.scenario.terrain))
    model = build_spec(robot.urdf, stack.sim, boxes, robot.config).compile()
    times = run.base_time_s
    if times.size == 0 or run.joint_time_s.size == 0:
        return {}
    fps = VIDEO_FPS
    keep = np.unique(np.searchsorted(times, np.arange(times[0], times[-1], 1.0 / fps)))
    joint_index = np.minimum(np.searchsorted(run.joint_time_s, times[keep]),
                             run.joint_time_s.size - 1)
    qpos = np.array([qpos_from_state(model, run.base_position_world[i], run.base_quat_xyzw[i],
                                     run.joint_names, run.joint_position_rad[j])
                     for i, j in zip(keep, joint_index)])
    return render_run(robot.urdf, stack.sim, boxes, times[keep], qpos, out,
                      snapshot_times(run), fps=fps, title=run.result.scenario.name,
                      robot=robot.config,
                      scale=robot.similarity.length if robot.similarity else 1.0)


def write_bag_report(bag_path: Path, out: Path, extra: dict[str, Any],
                     render_media: bool = True, figures: bool = True,
                     driver: dict[str, Any] | None = None,
                     robot: Robot | None = None) -> dict[str, Any]:
    """Summarise the bag into ``out``: report.json (``extra`` fields first), figures,
    snapshots + MP4 (``render_media``) and report.html. ``driver``: the outcome fields of
    the driver's own result (biped_cli.run.outcome), which override the bag's (a lossy
    recording must not decide whether the robot fell). ``robot``: the run's (the paper's by
    default): the bag's /robot_description must be its URDF. Returns the report."""
    from biped_cli.report.figures import write_figures

    from biped_cli.robots import DEFAULT_ROBOT, load_robot
    robot = robot or load_robot(DEFAULT_ROBOT)
    bag = Bag(bag_path)
    run = load_bag_run(bag)
    if run.description is not None and run.description != robot.urdf.read_text():
        raise BagError(f'{bag_path}: its /robot_description is not the URDF of the robot '
                       f'{robot.name} ({robot.urdf}); give the run\'s robot (--robot)')
    out.mkdir(parents=True, exist_ok=True)
    report: dict[str, Any] = {**extra, **summarize(run.result), **(driver or {}),
                              'bag': str(bag_path), 'recorder': recorder_summary(bag)}
    outputs = Outputs(report)
    # the video renders in its own process while the figures are drawn here
    media_job = Background(render_media_files, run, out, robot) if render_media else None
    images = outputs.attempt('figures', write_figures, run.result, out,
                             default=[]) if figures else []
    media = outputs.attempt('snapshots and video', media_job.result,
                            default={}) if media_job is not None else {}
    images += [media['snapshots']] if 'snapshots' in media else []
    report['figures'] = [str(p) for p in images]
    report['video'] = str(media['video']) if 'video' in media else None
    report['html'] = str(out / 'report.html')
    write_report_files(outputs, out, images, media.get('video'))
    return report


def write_report_files(outputs: Outputs, out: Path, images: list[Path],
                       video: Path | None) -> None:
    """report.json and report.html, each written if the disk lets it."""
    from biped_cli.report.html_report import write_html
    report = outputs.report
    outputs.attempt(str(out / 'report.json'), (out / 'report.json').write_text,
                    json.dumps(report, indent=2) + '\n', default=0)
    outputs.attempt(str(out / 'report.html'), write_html, out, report, images, video,
                    default=None)
