"""Robot files: ``config/robots/<name>.yaml`` (or a path), a URDF and the names of its legs
and feet (biped_core.robot.RobotConfig; docs/robots.md)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from biped_core.errors import ConfigError
from biped_core.params import build, flatten_yaml
from biped_core.resources import named_file, share_dir
from biped_core.robot import RobotConfig, legs
from biped_core.scaling import SCENARIO, STACK, Similarity
from biped_sim.scenario import SCENARIO_KEYS

DEFAULT_ROBOT = 'passive_foot_biped'


@dataclass(frozen=True)
class Robot:
    """A robot file read: its URDF, its names and, for a robot of another size than the
    paper's, the similarity the stack's parameters are scaled by (biped_core.scaling) and
    the parameters it sets itself (the keys of ``biped params`` and of a scenario, as
    ``--set``; after the scaling, before the user's ``--set``)."""

    name: str
    urdf: Path
    config: RobotConfig
    similarity: Similarity | None = None
    parameters: Mapping[str, Any] = field(default_factory=dict)

    def stack_overrides(self, file_values: Mapping[str, Any]) -> dict[str, Any]:
        """The stack parameters this robot changes: the file's values scaled, then its own."""
        scaled = {} if self.similarity is None else self.similarity.scaled(file_values, STACK)
        return {**scaled, **{k: v for k, v in self.parameters.items() if k not in SCENARIO_KEYS}}

    def scenario_overrides(self, file_values: Mapping[str, Any]) -> dict[str, Any]:
        """The scenario values this robot changes (a fall height, a push, an obstacle)."""
        scaled = {} if self.similarity is None else \
            self.similarity.scaled(file_values, SCENARIO)
        return {**scaled, **{k: v for k, v in self.parameters.items() if k in SCENARIO_KEYS}}


KEYS = {'urdf': 'the URDF: a path (relative to the workspace for a shipped robot, else to '
                'the file) or package://NAME/...',
        'robot': 'the names of its legs and feet (biped_core.robot.RobotConfig)',
        'size': 'com_height_m: its nominal CoM height [m]; the stack\'s parameters are scaled '
                'from the paper robot\'s by dynamic similarity (biped_core.scaling); none: '
                'the paper robot\'s size',
        'parameters': 'parameters it sets itself, as --set (after the scaling)'}


def robot_file(name_or_path: str | Path) -> Path:
    """``config/robots/<name>.yaml`` of the workspace, or the path of a robot file."""
    return named_file(name_or_path, 'robots', 'robot')


def load_robot(name_or_path: str | Path = DEFAULT_ROBOT) -> Robot:
    """A robot by name or by its file's path; its ``urdf`` is relative to the workspace for a
    shipped robot, to the file's folder otherwise, or ``package://NAME/...``."""
    path = robot_file(name_or_path)
    try:
        tree = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f'robot file {path}: not YAML: {exc}') from None
    if not isinstance(tree, dict) or not {'urdf', 'robot'} <= set(tree) <= set(KEYS):
        raise ConfigError(f'robot file {path}: expected the keys urdf and robot, and '
                          f'optionally size and parameters ({KEYS}), got '
                          f'{sorted(tree) if isinstance(tree, dict) else tree!r}')
    try:
        config = build(RobotConfig, flatten_yaml(tree['robot']))
        legs(config)
    except ConfigError as exc:
        raise ConfigError(f'robot file {path}: {exc}') from None
    urdf = urdf_of(path, str(tree['urdf']))
    similarity = None
    size = tree.get('size')
    if size is not None:
        if not isinstance(size, dict) or set(size) != {'com_height_m'}:
            raise ConfigError(f'robot file {path}: size needs com_height_m (its nominal CoM '
                              f'height [m]) and nothing else, got {size!r}')
        from biped_core.model import RobotModel
        mass = RobotModel(urdf, robot=config).total_mass_kg
        try:
            similarity = Similarity.of(float(size['com_height_m']), mass)
        except (TypeError, ValueError, ConfigError) as exc:
            raise ConfigError(f'robot file {path}: size: {exc}') from None
    parameters = tree.get('parameters') or {}
    if not isinstance(parameters, dict):
        raise ConfigError(f'robot file {path}: parameters must map keys (of biped params or '
                          f'a scenario) to values, got {parameters!r}')
    return Robot(path.stem, urdf, config, similarity, flatten_yaml(parameters))


def urdf_of(robot_file_path: Path, urdf: str) -> Path:
    if urdf.startswith('package://'):
        from biped_sim.packages import package_share
        name, _, rest = urdf[len('package://'):].partition('/')
        try:
            found = package_share(name) / rest
        except ConfigError as exc:
            raise ConfigError(f'robot file {robot_file_path}: urdf {urdf}: {exc}') from None
    else:
        shipped = robot_file_path.parent == share_dir() / 'config' / 'robots'
        found = (share_dir() if shipped else robot_file_path.parent) / urdf
    if not found.is_file():
        raise ConfigError(f'robot file {robot_file_path}: urdf {found} does not exist')
    return found


def stack_values(stack) -> dict[str, Any]:
    """A StackConfig's values by the keys of ``biped params`` (the sections the scaling
    names: the simulator, the driver's safety, the estimator, the controller, the planner;
    a key two of them share holds one value, biped_cli.stack.check_shared)."""
    from biped_core.params import flatten
    values: dict[str, Any] = {}
    for config in (stack.sim, stack.driver_safety, stack.estimator, stack.controller,
                   stack.planner):
        values.update(flatten(config))
    return values


def robot_stack_config(robot: Robot, config_path: Path, scenario_parameters: Mapping[str, Any],
                       user: Mapping[str, Any]):
    """The stack for ``robot``: config/biped.yaml with the scenario's parameters (both tuned
    for the paper's robot) scaled to the robot's size (biped_core.scaling), then the robot
    file's own parameters, then the user's ``--set`` (``user``)."""
    from biped_cli.stack import load_stack_config
    if robot.similarity is None and not robot.parameters:
        return load_stack_config(config_path, {**scenario_parameters, **user})
    paper = load_stack_config(config_path, scenario_parameters)
    return load_stack_config(config_path, {**scenario_parameters,
                                           **robot.stack_overrides(stack_values(paper)),
                                           **user})


def robot_scenario(robot: Robot, path: Path, user: Mapping[str, Any]):
    """A scenario file for ``robot``: its values scaled to the robot's size, then the robot
    file's own scenario keys, then the user's ``--set`` (biped_sim.scenario.load_scenario)."""
    from biped_core.params import flatten
    from biped_sim.scenario import load_scenario
    if robot.similarity is None and not robot.parameters:
        return load_scenario(path, user)
    paper = load_scenario(path).scenario
    return load_scenario(path, {**robot.scenario_overrides(flatten(paper)), **user})
