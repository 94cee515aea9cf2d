"""The MuJoCo model, generated from the URDF with MjSpec (the URDF is the one source).

Added on top of the URDF: a free joint on ``base_link``, a ground plane, a torque motor per
actuated joint (control range = URDF effort limit), the foot contact geoms turned into
capsules (a URDF cylinder) or spheres (a mesh or a sphere: a point foot, the sphere that
holds the mesh) with torsional friction (condim 4, paper section II), an accelerometer at
the torso origin (for /imu), and options from SimConfig. The robot's other collision
geometry (meshes included) touches the environment, not the robot itself. Meshes named
``package://NAME/...`` are found through the ament index (biped_sim.packages).
The ankles stay passive joints with the URDF damping.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from biped_core.errors import ConfigError
from biped_core.robot import RobotConfig, legs
from biped_core.side import Side

from .config import SimConfig
from .packages import resolve_package_uris

FLOOR_NAME = 'floor'
ROOT_JOINT = 'root'
IMU_SITE = 'imu'
IMU_ACCELEROMETER = 'imu_accelerometer'
# MuJoCo's contact bits: two geoms touch when one's contype meets the other's conaffinity.
# The feet keep the default (1, 1); the robot's other collision geometry has its own type and
# no affinity, and the floor and the obstacles the affinity of both: a shin touches the
# floor, never the other leg.
ROBOT_BODY_BIT = 2


@dataclass(frozen=True)
class Box:
    """A static box obstacle [m] (terrain the controller knows nothing about)."""

    center_world: tuple[float, float, float]
    half_size: tuple[float, float, float]


def foot_geom_name(side: Side) -> str:
    """The contact geom of a foot (ours, not the URDF's)."""
    return f'{side.value}_foot_contact'


def load_urdf(urdf_path: Path) -> mujoco.MjSpec:
    """The URDF as an MjSpec, every URDF alike: ``package://`` meshes resolved (their paths
    kept), the visual geometry kept (the renders), no link fused into its parent (a foot
    fixed to its shank stays a body: its contact force is the foot's), the inertias as
    given (the paper robot's URDF says so itself, in its ``<mujoco>`` element)."""
    urdf_path = Path(urdf_path)
    text = urdf_path.read_text()
    if 'package://' in text:
        text = resolve_package_uris(text, str(urdf_path))
        start = text.index('>', text.index('<robot')) + 1
        # MuJoCo's URDF importer keeps only a mesh's file name unless told otherwise
        text = text[:start] + '<mujoco><compiler strippath="false"/></mujoco>' + text[start:]
        spec = mujoco.MjSpec.from_string(text)
    else:
        spec = mujoco.MjSpec.from_file(str(urdf_path))
    spec.compiler.discardvisual = False
    spec.compiler.fusestatic = False
    spec.compiler.balanceinertia = False
    return spec


def point_foot(spec: mujoco.MjSpec, geom) -> None:
    """A foot's contact geom: a URDF cylinder becomes the capsule of its radius and length
    (a URDF has no capsule), a mesh the sphere about its bounding box, a sphere stays one."""
    if geom.type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
    elif geom.type == mujoco.mjtGeom.mjGEOM_MESH:
        vertices = _mesh_vertices(spec, geom.meshname)
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, np.asarray(geom.quat, dtype=float))
        center = np.asarray(geom.pos) + rotation.reshape(3, 3) @ ((low + high) / 2.0)
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [float(np.max(high - low) / 2.0), 0.0, 0.0]
        geom.pos = center.tolist()
        geom.meshname = ''
    elif geom.type != mujoco.mjtGeom.mjGEOM_SPHERE:
        raise ConfigError(f'a foot\'s collision geom must be a cylinder, a sphere or a mesh, '
                          f'got {geom.type.name}')


def _mesh_vertices(spec: mujoco.MjSpec, name: str) -> np.ndarray:
    """A mesh's vertices in its file's frame, scaled (MuJoCo compiles them about the mesh's
    centre and principal axes: a model of the mesh alone puts them back)."""
    mesh = spec.mesh(name)
    alone = mujoco.MjSpec()
    alone.compiler.meshdir = spec.compiler.meshdir
    alone.add_mesh(name=name, file=mesh.file, scale=list(mesh.scale))
    alone.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name)
    model = alone.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start, count = model.mesh_vertadr[0], model.mesh_vertnum[0]
    local = np.asarray(model.mesh_vert[start:start + count], dtype=float)
    return local @ data.geom_xmat[0].reshape(3, 3).T + data.geom_xpos[0]


def build_spec(urdf_path: Path, config: SimConfig, obstacles: tuple[Box, ...] = (),
               robot: RobotConfig | None = None) -> mujoco.MjSpec:
    """``robot``: the names of the URDF's legs and feet (the paper's robot by default)."""
    robot = robot if robot is not None else RobotConfig()
    spec = load_urdf(urdf_path)
    spec.option.timestep = config.physics_timestep_s
    spec.option.integrator = getattr(mujoco.mjtIntegrator,
                                     'mjINT_' + config.physics.integrator.upper())
    spec.option.cone = getattr(mujoco.mjtCone, 'mjCONE_' + config.physics.cone.upper())
    spec.option.impratio = config.physics.impratio
    spec.option.noslip_iterations = config.physics.noslip_iterations
    spec.option.iterations = config.physics.solver_iterations
    spec.option.tolerance = config.physics.solver_tolerance
    spec.body(robot.base_frame).add_freejoint(name=ROOT_JOINT)
    contact = config.contact
    friction = [contact.friction, contact.torsional_friction_m, 0.0]
    solref = [contact.solref_timeconst_s, contact.solref_dampratio]
    world = spec.worldbody
    environment = 1 | ROBOT_BODY_BIT            # the feet and the rest of the robot touch it
    world.add_geom(name=FLOOR_NAME, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                   friction=friction, condim=4, solref=solref, rgba=[0.8, 0.8, 0.8, 1],
                   conaffinity=environment)
    if obstacles:
        # The obstacles move at run time (raise_obstacle): MuJoCo's mid-phase collision
        # check would keep using the bounding volumes compiled where they were parked, and
        # a foot could pass into a raised box without any contact (found by the terrain
        # sweep, docs/sweeps.md). Without obstacles the option is left alone.
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_MIDPHASE
    for i, box in enumerate(obstacles):
        world.add_geom(name=f'obstacle_{i}', type=mujoco.mjtGeom.mjGEOM_BOX,
                       pos=list(box.center_world), size=list(box.half_size),
                       friction=friction, condim=4, solref=solref, rgba=[0.1, 0.1, 0.1, 1],
                       conaffinity=environment)
    for side, leg in legs(robot).items():
        name = leg.foot_body
        foot = spec.body(name)
        if foot is None:
            raise ConfigError(f'foot body {name!r} is no link of {urdf_path}')
        collision = [g for g in foot.geoms if g.contype != 0]
        if len(collision) != 1:
            raise ConfigError(f'{name} needs exactly one collision geom in {urdf_path}, has '
                              f'{len(collision)}')
        geom = collision[0]
        geom.name = foot_geom_name(side)
        point_foot(spec, geom)
        geom.condim = 4
        geom.friction = friction
        geom.solref = solref
    own = {foot_geom_name(s) for s in Side}
    for geom in spec.body(robot.base_frame).find_all(mujoco.mjtObj.mjOBJ_GEOM):
        if geom.contype != 0 and geom.name not in own:
            # the environment's, not the robot's own: it touches what has ENVIRONMENT_BIT
            geom.contype, geom.conaffinity = ROBOT_BODY_BIT, 0
    limits = robot.effort_limits_nm or (None,) * len(robot.actuated_joints)
    for name, given in zip(robot.actuated_joints, limits):
        joint = spec.joint(name)
        if given is not None:                    # the actuator's, not the URDF's
            joint.actfrcrange = [-given, given]
        limit = float(joint.actfrcrange[1])      # URDF <limit effort=...>, or the robot's
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.ctrllimited = True
        act.ctrlrange = [-limit, limit]
    imu = spec.body(robot.base_frame).add_site(name=IMU_SITE, pos=[0.0, 0.0, 0.0])
    spec.add_sensor(name=IMU_ACCELEROMETER, type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=imu.name)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    return spec
