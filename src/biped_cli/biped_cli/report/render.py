"""Offscreen MuJoCo pictures of a run: snapshot strips (paper Figs. 6 and 8) and an MP4.

Inputs are recorded states (a bag or a trace), never a live simulation: a state becomes a
MuJoCo ``qpos`` (:func:`qpos_from_state`), a sequence of them becomes RGB frames
(:func:`render_frames`), and frames become a PNG strip or an H.264 video. The scene is the
simulator's own model (``build_spec``, so the same joints, feet and obstacles) plus things only
a picture needs: a sky, a checker floor, lights and a colour per leg.

Software OpenGL (Mesa llvmpipe through EGL) draws every frame on the CPU: the video is most
of a report's time (`bench/make_walk.py` measures a report end to end, docs/benchmarks.md).
"""
from __future__ import annotations

import importlib
import multiprocessing
import os
import sys
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from biped_sim.config import SimConfig  # noqa: E402
from biped_core.errors import BagError  # noqa: E402
from biped_core.quaternion import xyzw_to_wxyz  # noqa: E402
from biped_core.side import Side  # noqa: E402
from biped_core.robot import RobotConfig  # noqa: E402
from biped_core.urdf_tree import UrdfTree  # noqa: E402
from biped_sim.plant_model import FLOOR_NAME, ROOT_JOINT, Box, build_spec  # noqa: E402

# Camera: world-fixed direction (the robot's yaw drift shows), position following the torso.
CAMERA_DISTANCE_M = 3.0
CAMERA_AZIMUTH_DEG = 150.0       # view direction in the world x-y plane: from front-right
CAMERA_ELEVATION_DEG = -12.0     # negative: the camera is above the point it looks at
MIN_EXTENT_M = 1.4               # the paper robot's model is 1.49 m: a smaller one's sky
LOOKAT_BELOW_BASE_M = 0.4        # look at mid-height of the robot, not at the torso origin
STRIP_WIDTH_FRACTION = 0.4       # snapshot panels keep the middle of the frame (the robot)

TORSO_RGBA = (0.85, 0.85, 0.88, 1.0)
LEG_RGBA = {Side.LEFT: (0.20, 0.45, 0.80, 1.0), Side.RIGHT: (0.85, 0.35, 0.20, 1.0)}

_GL_CONTEXT_MODULE = 'mujoco.rendering.classic.gl_context'
_QUAT_SIZE = 4


def use_offscreen_gl() -> None:
    """Make ``mujoco.Renderer`` use EGL, unless the user chose a backend with MUJOCO_GL.

    Why: mujoco picks its OpenGL backend once, when its GL-context module is first imported,
    from the MUJOCO_GL environment variable. Unset means GLFW, which needs an X display that
    headless machines (CI, the build machines) lack; osmesa is broken there; EGL with Mesa
    works everywhere we run. biped_core imports mujoco for the physics long before anything
    is rendered, so if the variable was unset at that import, the backend module is imported
    again here, now with MUJOCO_GL=egl. The variable stays set for the rest of the process.
    """
    if os.environ.setdefault('MUJOCO_GL', 'egl') != 'egl':
        return
    module = sys.modules.get(_GL_CONTEXT_MODULE)
    if module is not None and getattr(module.GLContext, '__module__', '') != 'mujoco.egl':
        importlib.reload(module)


def valid_joint_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Names of the model's one-degree-of-freedom joints (the free joint excluded)."""
    one_dof = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    return tuple(model.joint(i).name for i in range(model.njnt)
                 if model.jnt_type[i] in one_dof)


def qpos_from_state(model: mujoco.MjModel, base_position_world: np.ndarray,
                    base_quat_xyzw: np.ndarray, joint_names: Sequence[str],
                    joint_position_rad: np.ndarray) -> np.ndarray:
    """MuJoCo ``qpos`` (nq,) of a measured state; joints not named stay at 0.

    base_position_world: torso origin in the world [m], (3,).
    base_quat_xyzw: torso orientation, ROS order (x, y, z, w); MuJoCo's free joint stores
        (w, x, y, z), converted here and nowhere else in this module.
    joint_names, joint_position_rad: joint angles [rad] by name, in any order.
    """
    position = np.asarray(base_position_world, dtype=float)
    quat = np.asarray(base_quat_xyzw, dtype=float)
    angles = np.asarray(joint_position_rad, dtype=float)
    if position.shape != (3,) or quat.shape != (_QUAT_SIZE,):
        raise BagError(f'base position must have shape (3,) and quaternion (4,), got '
                       f'{position.shape} and {quat.shape}')
    if angles.shape != (len(joint_names),):
        raise BagError(f'{len(joint_names)} joint names but joint positions of shape '
                       f'{angles.shape}')
    valid = valid_joint_names(model)
    unknown = [n for n in joint_names if n not in valid]
    if unknown:
        raise BagError(f'unknown joint name(s) {unknown}; valid: {", ".join(valid)}')
    root = model.jnt_qposadr[model.joint(ROOT_JOINT).id]
    qpos = np.zeros(model.nq)
    qpos[root:root + 3] = position
    qpos[root + 3:root + 7] = xyzw_to_wxyz(quat)
    for name, angle in zip(joint_names, angles):
        qpos[model.jnt_qposadr[model.joint(name).id]] = angle
    return qpos


def render_model(urdf_path: Path, sim_config: SimConfig,
                 obstacles: tuple[Box, ...] = (), shadows: bool = True,
                 robot: RobotConfig | None = None) -> mujoco.MjModel:
    """The simulator's model (same qpos layout) with a sky, a checker floor, lights, colours;
    ``shadows`` False: the key light casts none (a frame in about half the time); ``robot``:
    the URDF's names (biped_core.robot; the paper robot's by default)."""
    spec = build_spec(urdf_path, sim_config, tuple(obstacles), robot)
    spec.add_texture(name='render_sky', type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.55, 0.70, 0.88],
                     rgb2=[0.95, 0.96, 1.0], width=256, height=1536)
    spec.add_texture(name='render_checker', type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.82, 0.82, 0.80],
                     rgb2=[0.62, 0.64, 0.66], width=256, height=256)
    floor_material = spec.add_material(name='render_floor', texrepeat=[2.0, 2.0],
                                       texuniform=True)
    floor_material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = 'render_checker'
    floor = spec.geom(FLOOR_NAME)
    floor.material = 'render_floor'
    floor.rgba = [1.0, 1.0, 1.0, 1.0]
    tree = UrdfTree.from_file(urdf_path)
    _colour_robot(spec, tree)
    # A spot light above the torso, following it so the feet's shadows stay in the picture
    # (a directional light's shadow map speckles the near floor in this view).
    spec.body(tree.root).add_light(
        name='render_key', type=mujoco.mjtLightType.mjLIGHT_SPOT,
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACK, pos=[0.8, -0.6, 3.0], dir=[-0.8, 0.6, -3.5],
        cutoff=50.0, diffuse=[0.6, 0.6, 0.6], specular=[0.2, 0.2, 0.2], castshadow=shadows)
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.35, 0.35, 0.35]
    spec.visual.headlight.specular = [0.05, 0.05, 0.05]
    # Software GL: every shadow-map texel and multisample costs CPU time (a frame with a
    # 1024 shadow map takes about twice one without; 2048 and multisampling more again).
    spec.visual.quality.shadowsize = 1024
    spec.visual.quality.offsamples = 0
    model = spec.compile()
    # the far plane (50 extents) beyond the sky for a small robot too
    model.stat.extent = max(model.stat.extent, MIN_EXTENT_M)
    return model


def _colour_robot(spec: mujoco.MjSpec, tree: UrdfTree) -> None:
    """Torso light grey; each leg its colour (the side its branch leaves the torso on, as
    the viewer tells them: biped_core.urdf_tree; the bodies are the URDF's links)."""
    for geom in spec.geoms:
        body = geom.parent.name
        if geom.name == FLOOR_NAME or body == 'world' or geom.name.startswith('obstacle_'):
            continue
        side = tree.side_of(body)
        geom.rgba = list(TORSO_RGBA) if side is None else list(LEG_RGBA[side])


def tracking_camera(model: mujoco.MjModel, qpos: np.ndarray,
                    camera: mujoco.MjvCamera, scale: float = 1.0) -> None:
    """Point ``camera`` at the torso of ``qpos`` from CAMERA_DISTANCE_M, world-fixed angles;
    ``scale``: the robot's size against the paper robot's (biped_core.scaling)."""
    root = model.jnt_qposadr[model.joint(ROOT_JOINT).id]
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = qpos[root:root + 3] - [0.0, 0.0, LOOKAT_BELOW_BASE_M * scale]
    camera.distance = CAMERA_DISTANCE_M * scale
    camera.azimuth = CAMERA_AZIMUTH_DEG
    camera.elevation = CAMERA_ELEVATION_DEG


def _open_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    use_offscreen_gl()
    buffer_w, buffer_h = model.vis.global_.offwidth, model.vis.global_.offheight
    if not (0 < width <= buffer_w and 0 < height <= buffer_h):
        raise BagError(f'frame size {width}x{height} outside 1..{buffer_w} x 1..{buffer_h} '
                       '(the offscreen buffer set in biped_sim.plant_model)')
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except (mujoco.FatalError, RuntimeError, ImportError, OSError) as exc:
        raise BagError(f'cannot create an offscreen OpenGL context (MUJOCO_GL='
                       f'{os.environ.get("MUJOCO_GL")!r}): {exc}. Headless machines need '
                       'MUJOCO_GL=egl and an EGL library (Debian: libegl1 with Mesa).') from exc


def render_frames(urdf_path: Path, sim_config: SimConfig, obstacles: tuple[Box, ...],
                  qpos_seq: np.ndarray, width: int = 640, height: int = 360,
                  workers: int | None = None, shadows: bool = True,
                  robot: RobotConfig | None = None, scale: float = 1.0) -> list[np.ndarray]:
    """One RGB image (height, width, 3) uint8 per row of ``qpos_seq`` (N, nq).

    Obstacles are drawn where given, for every frame: pass a terrain box at its raised
    position (a box parked below the floor is hidden by it). Software OpenGL renders on one
    core: the frames are split between ``workers`` processes (default: one per CPU), each
    with its own context.
    """
    model = render_model(urdf_path, sim_config, obstacles, shadows, robot)
    qpos_seq = np.asarray(qpos_seq, dtype=float)
    if qpos_seq.ndim != 2 or qpos_seq.shape[1] != model.nq:
        raise BagError(f'qpos_seq must have shape (N, {model.nq}), got {qpos_seq.shape}')
    workers = min(workers or len(os.sched_getaffinity(0)), max(1, len(qpos_seq) // 20))
    if workers < 2 or 'fork' not in multiprocessing.get_all_start_methods():
        return _render(model, qpos_seq, width, height, scale)
    # forked workers (the model and the states are theirs already) render into one shared
    # buffer: nothing is pickled back
    shape = (len(qpos_seq), height, width, 3)
    shared = multiprocessing.get_context('fork').RawArray('B', int(np.prod(shape)))
    bounds = np.linspace(0, len(qpos_seq), workers + 1).astype(int)
    forked = multiprocessing.get_context('fork')
    procs = [forked.Process(target=_render_into, args=(model, qpos_seq, width, height,
                                                       shared, shape, lo, hi, scale))
             for lo, hi in zip(bounds[:-1], bounds[1:])]
    for proc in procs:
        proc.start()
    for proc in procs:
        proc.join()
    failed = [proc.exitcode for proc in procs if proc.exitcode != 0]
    if failed:
        raise BagError(f'rendering failed in {len(failed)} of {workers} worker processes '
                       f'(exit codes {failed}); MUJOCO_GL={os.environ.get("MUJOCO_GL")!r}')
    frames = np.frombuffer(shared, dtype=np.uint8).reshape(shape)
    return list(frames)


def _render_into(model: mujoco.MjModel, qpos_seq: np.ndarray, width: int, height: int,
                 shared, shape: tuple[int, ...], lo: int, hi: int, scale: float) -> None:
    """A worker: frames lo..hi into the shared buffer, with one rendering thread (the
    workers are the parallelism: llvmpipe's own threads gain little per frame here)."""
    os.environ['LP_NUM_THREADS'] = '1'
    out = np.frombuffer(shared, dtype=np.uint8).reshape(shape)
    for k, frame in enumerate(_render(model, qpos_seq[lo:hi], width, height, scale)):
        out[lo + k] = frame


def _render(model: mujoco.MjModel, qpos_seq: np.ndarray, width: int,
            height: int, scale: float = 1.0) -> list[np.ndarray]:
    """The frames of ``qpos_seq`` in this process (one OpenGL context)."""
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    renderer = _open_renderer(model, width, height)
    frames = []
    try:
        for qpos in qpos_seq:
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            tracking_camera(model, qpos, camera, scale)
            renderer.update_scene(data, camera)
            frames.append(renderer.render())
    finally:
        renderer.close()
    return frames


def write_snapshot_strip(frames: Sequence[np.ndarray], times_s: Sequence[float],
                         out_png: Path, title: str) -> Path:
    """Frames side by side, the time [s] under each (like the paper's Figs. 6 and 8)."""
    if len(frames) == 0 or len(frames) != len(times_s):
        raise BagError(f'a strip needs as many times as frames, at least one; got '
                       f'{len(frames)} frames and {len(times_s)} times')
    height, width = frames[0].shape[:2]
    panel_h_in = 2.4
    fig, axes = plt.subplots(1, len(frames), squeeze=False,
                             figsize=(len(frames) * panel_h_in * width / height, panel_h_in + 0.7))
    for ax, frame, time_s in zip(axes[0], frames, times_s):
        ax.imshow(frame)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel(f'{time_s:.2f} s')
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    out_png = Path(out_png)
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png


def write_video(frames: Sequence[np.ndarray], fps: float, out_mp4: Path) -> Path:
    """H.264 MP4 (yuv420p, plays in browsers) at ``fps`` frames per second.

    yuv420p needs even sizes: an odd last row or column is dropped. x264's ``veryfast``
    preset: half the encoding time of its default, and a smaller file, for these frames.
    """
    import imageio_ffmpeg

    if len(frames) == 0 or fps <= 0:
        raise BagError(f'a video needs at least one frame and fps > 0; got {len(frames)} '
                       f'frames at {fps} fps')
    height, width = (n - n % 2 for n in frames[0].shape[:2])
    out_mp4 = Path(out_mp4)
    writer = imageio_ffmpeg.write_frames(
        str(out_mp4), (width, height), fps=fps, codec='libx264', pix_fmt_in='rgb24',
        pix_fmt_out='yuv420p', quality=6, macro_block_size=2, ffmpeg_log_level='error',
        output_params=['-movflags', '+faststart', '-preset', 'veryfast'])
    writer.send(None)   # start the generator (and ffmpeg)
    try:
        for frame in frames:
            if frame.shape[:2] != frames[0].shape[:2] or frame.dtype != np.uint8:
                raise BagError(f'video frames must all be uint8 of shape {frames[0].shape}, '
                               f'got {frame.dtype} {frame.shape}')
            writer.send(np.ascontiguousarray(frame[:height, :width, :3]))
    finally:
        writer.close()
    return out_mp4


def nearest_indices(times_s: np.ndarray, wanted_s: Sequence[float]) -> np.ndarray:
    """Index of the sample nearest to each wanted time [s] (``times_s`` non-decreasing)."""
    times_s = np.asarray(times_s, dtype=float)
    wanted = np.asarray(wanted_s, dtype=float)
    if times_s.size == 1:
        return np.zeros(wanted.shape, dtype=int)
    right = np.clip(np.searchsorted(times_s, wanted), 1, times_s.size - 1)
    left = right - 1
    return np.where(wanted - times_s[left] <= times_s[right] - wanted, left, right)


def video_times_s(times_s: np.ndarray, center_s: float, duration_s: float,
                  fps: float) -> np.ndarray:
    """Frame times [s] of a real-time window of ``duration_s`` centred on ``center_s``,
    shifted to lie inside the data and cut at its end."""
    first, last = float(times_s[0]), float(times_s[-1])
    start = min(max(center_s - duration_s / 2.0, first), max(first, last - duration_s))
    frame_times = start + np.arange(max(1, round(duration_s * fps))) / fps
    return frame_times[frame_times <= last + 0.5 / fps]


def centre_crop(frame: np.ndarray, width_fraction: float) -> np.ndarray:
    """The middle ``width_fraction`` of an image's columns (the camera centres the robot)."""
    width = frame.shape[1]
    keep = max(1, round(width * width_fraction))
    start = (width - keep) // 2
    return frame[:, start:start + keep]


def render_run(urdf_path: Path, sim_config: SimConfig, obstacles: tuple[Box, ...],
               times_s: np.ndarray, qpos_seq: np.ndarray, out_dir: Path,
               snapshot_times_s: Sequence[float], video_duration_s: float = 10.0,
               fps: int = 30, title: str = '',
               robot: RobotConfig | None = None, scale: float = 1.0) -> dict[str, Path]:
    """``out_dir/snapshots.png`` at the samples nearest to ``snapshot_times_s`` [s], and
    ``out_dir/walk.mp4``: ``video_duration_s`` [s] in real time at ``fps``, subsampled from
    the (1 kHz) data, in a window around the first snapshot time. Prints nothing.

    The strip is drawn with shadows, the video without (half the time a frame).
    """
    times_s = np.asarray(times_s, dtype=float)
    qpos_seq = np.asarray(qpos_seq, dtype=float)
    if times_s.ndim != 1 or times_s.size == 0 or qpos_seq.shape[:1] != times_s.shape:
        raise BagError(f'times_s (N,) and qpos_seq (N, nq) must have the same N >= 1; got '
                       f'{times_s.shape} and {qpos_seq.shape}')
    if np.any(np.diff(times_s) < 0.0):
        raise BagError('times_s must be non-decreasing')
    if len(snapshot_times_s) == 0:
        raise BagError('snapshot_times_s is empty: give at least one time [s]')
    snapshots = nearest_indices(times_s, snapshot_times_s)
    video = nearest_indices(times_s, video_times_s(times_s, float(snapshot_times_s[0]),
                                                   video_duration_s, fps))
    # the strip (a figure) with the key light's shadow, which shows the feet's contacts; the
    # video without: software GL draws a frame in about half the time, and the video is most
    # of a report's time (docs/realtime.md, "make walk")
    # (the video first: its frames are rendered by forked workers, and a process that holds
    # a GL context, as the strip's in-process rendering leaves it, must not be forked)
    moving = render_frames(urdf_path, sim_config, obstacles, qpos_seq[video], shadows=False,
                           robot=robot, scale=scale)
    stills = render_frames(urdf_path, sim_config, obstacles, qpos_seq[snapshots], robot=robot,
                           scale=scale)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    panels = [centre_crop(f, STRIP_WIDTH_FRACTION) for f in stills]
    return {'snapshots': write_snapshot_strip(panels, times_s[snapshots],
                                              out_dir / 'snapshots.png', title),
            'video': write_video(moving, fps, out_dir / 'walk.mp4')}
