"""Configuration: typed, ranged, unknown names rejected with the list of valid ones."""
from __future__ import annotations

from pathlib import Path

import pytest

from biped_cli.stack import NODE_SECTIONS, load_stack_config, stack_keys
from biped_core.config import ControllerConfig, PlannerConfig
from biped_core.errors import ConfigError
from biped_core.params import build, flatten
from biped_core.resources import default_config
from biped_sim.config import SimConfig
from biped_sim.params_file import node_parameters, parse_yaml, section_names
from biped_sim.scenario import SCENARIO_KEYS, load_scenario, scenario_path


def test_defaults_round_trip_through_flatten_and_build():
    for cls in (SimConfig, ControllerConfig, PlannerConfig):
        default = cls()
        assert build(cls, flatten(default)) == default


def test_shipped_yaml_declares_every_parameter_explicitly():
    """config/biped.yaml is the one source: each declared parameter appears in it, but the
    sections node_specs marks as not shipped (they are settable from the file all the
    same: the test below; docs/parameters.md lists them with their defaults)."""
    import yaml
    from biped_ros.node_specs import NODES
    tree = yaml.safe_load(default_config().read_text())
    for node in NODE_SECTIONS:
        declared = section_names(NODES[node].file_sections(shipped_only=True))
        given = set(node_parameters(tree, node, declared))
        assert given == declared, (node, declared ^ given)


def test_unknown_key_lists_valid_names():
    with pytest.raises(ConfigError, match=r"unknown parameter\(s\) swing.alfa_m.*"
                                          r"swing.alpha_m"):
        build(PlannerConfig, {'swing.alfa_m': 0.3})


def test_out_of_range_value_names_parameter_and_range():
    with pytest.raises(ConfigError, match=r"'swing.alpha_m'.*out of range.*\[0.0, 0.5\]"):
        build(PlannerConfig, {'swing.alpha_m': 0.9})


@pytest.mark.parametrize('value', ['high', True, None, float('nan')])
def test_non_numbers_are_rejected_for_float_parameters(value):
    with pytest.raises(ConfigError, match='swing.alpha_m'):
        build(PlannerConfig, {'swing.alpha_m': value})


def test_integer_is_accepted_for_float_and_bool_is_not_an_integer():
    assert build(PlannerConfig, {'swing.alpha_m': 0}).swing.alpha_m == 0.0
    with pytest.raises(ConfigError, match='physics.substeps'):
        build(SimConfig, {'physics.substeps': True})


def test_choice_parameter_lists_allowed_values():
    with pytest.raises(ConfigError, match=r"'gait.first_swing'.*'left', 'right'"):
        build(PlannerConfig, {'gait.first_swing': 'both'})


def test_gain_lists_need_six_numbers():
    with pytest.raises(ConfigError, match=r"'gains.kp': expected a list of 6"):
        build(ControllerConfig, {'gains.kp': [1.0, 2.0]})


def test_override_keys_are_unique_across_nodes_and_scenario_but_the_shared_ones():
    """A key more than one node of the stack declares is one quantity (node_specs.SHARED),
    a choice each node makes (PER_NODE) or biped walk's for each run (PER_RUN)."""
    from biped_ros.node_specs import PER_NODE, PER_RUN, SHARED
    names = [n for classes in NODE_SECTIONS.values() for n in section_names(classes)]
    repeated = {n for n in names if names.count(n) > 1}
    assert repeated - set(PER_RUN) == set(SHARED) | set(PER_NODE)
    assert not set(SHARED) & set(PER_NODE)
    assert not set(names) & set(SCENARIO_KEYS)
    cfg = load_stack_config(default_config(), {'introspection.publish_every': 3})
    assert cfg.controller_node.introspection.publish_every == 3
    assert cfg.planner_node.introspection.publish_every == 3


def test_stack_override_applies_and_unknown_override_fails():
    cfg = load_stack_config(default_config(), {'swing.alpha_m': 0.3})
    assert cfg.planner.swing.alpha_m == 0.3
    with pytest.raises(ConfigError, match="unknown parameter 'swing.height'"):
        load_stack_config(default_config(), {'swing.height': 0.3})
    assert 'swing.alpha_m' in stack_keys()


def test_bad_yaml_file_reports_path(tmp_path: Path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('wbos_controller: {ros__parameters: {gains: {kp: [1.0]}}}\n')
    with pytest.raises(ConfigError, match="'gains.kp'"):
        load_stack_config(bad)
    missing = tmp_path / 'missing.yaml'
    with pytest.raises(ConfigError, match='does not exist'):
        load_stack_config(missing)
    broken = tmp_path / 'broken.yaml'
    broken.write_text('a: [1, 2\n')
    with pytest.raises(ConfigError, match='not valid YAML'):
        load_stack_config(broken)


def test_unknown_section_is_rejected(tmp_path: Path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('wbos_controllr: {ros__parameters: {}}\n')
    with pytest.raises(ConfigError, match="unknown section.*wbos_controllr"):
        load_stack_config(bad)


def test_scenario_files_parse_and_unknown_scenario_lists_valid_ones():
    flat = load_scenario(scenario_path('flat'))
    assert flat.scenario.name == 'flat' and flat.scenario.duration_s == 300.0
    with pytest.raises(ConfigError, match=r"unknown scenario 'flatt'.*flat"):
        scenario_path('flatt')
    with pytest.raises(ConfigError, match='push.impulse_Ns'):
        load_scenario(scenario_path('flat'), {'push.impulse_Ns': -1.0})


def test_exponent_floats_parse_as_numbers_in_files_and_overrides():
    from biped_cli.overrides import parse_overrides
    assert parse_yaml('x: 1e-8') == {'x': 1e-8}
    assert parse_overrides(['physics.solver_tolerance=1e-8']) == {
        'physics.solver_tolerance': 1e-8}


def test_shipped_yaml_values_equal_the_documented_defaults():
    """README's parameter table (code defaults) is what config/biped.yaml ships."""
    cfg = load_stack_config(default_config())
    assert cfg.sim == SimConfig() and cfg.controller == ControllerConfig()
    assert cfg.planner == PlannerConfig()


def test_parameter_page_is_current():
    from biped_cli.params_cmd import markdown
    page = (Path(__file__).resolve().parents[1] / 'docs' / 'parameters.md').read_text()
    assert page == markdown(), \
        'docs/parameters.md is stale: .venv/bin/biped params --markdown > docs/parameters.md'


def test_the_config_records_the_default_topics_and_every_name_is_written_once():
    """config/biped.yaml's recorder list is the recorder's default (biped_wire.names); the
    launch file and biped walk use the same default, so no list records what another does
    not (/cmd_vel was missing from one)."""
    import yaml
    from biped_wire import names
    root = Path(__file__).resolve().parents[1]
    tree = yaml.safe_load((root / 'config' / 'biped.yaml').read_text())
    assert tree['recorder']['ros__parameters']['topics'] == list(names.RECORDED_TOPICS)
    assert names.CMD_VEL in names.RECORDED_TOPICS
    assert len(set(names.RECORDED_TOPICS)) == len(names.RECORDED_TOPICS)


def _declared_sections(module: str) -> set[tuple[str, str]]:
    """(config class name, prefix) of every ``declare_config(self, Cls[, prefix=...])`` call
    in biped_ros/<module>.py, and in the base it is built on (managed.py for a
    ManagedStackNode, driver_node.py for a DriverNode)."""
    import ast
    root = Path(__file__).resolve().parents[1] / 'src' / 'biped_ros' / 'biped_ros'
    text = (root / f'{module}.py').read_text()
    trees = [ast.parse(text)]
    for base, module_file in (('ManagedStackNode', 'managed.py'),
                              ('DriverNode', 'driver_node.py')):
        if base in text:
            trees.append(ast.parse((root / module_file).read_text()))
    found = set()
    for tree in trees:
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'declare_config':
                prefix = next((k.value.value for k in node.keywords if k.arg == 'prefix'), '')
                found.add((node.args[1].id, prefix))
    return found


@pytest.mark.parametrize('name', ['sim_bridge', 'state_estimator', 'wbos_controller',
                                  'foot_placement_planner', 'recorder', 'robot_tf',
                                  'ros2_control_adapter', 'driver_template'])
def test_every_node_declares_exactly_the_sections_of_its_spec(name):
    """One source: what a node's code declares is its entry in biped_ros.node_specs, which
    biped params, docs/parameters.md, config/biped.yaml's validation and biped walk's
    params file all read."""
    from biped_ros.node_specs import NODES
    spec = NODES[name]
    expected = {(s.config.__name__, s.prefix) for s in spec.sections}
    assert _declared_sections(spec.module) == expected


def test_every_file_parameter_of_every_node_is_settable_from_the_file_and_from_set(tmp_path):
    """Each key of each node's file sections (node_specs) set with --set, and in a copy of
    config/biped.yaml, reaches that node's section of biped walk's params file; a key biped
    walk sets per run is refused with --set, naming why."""
    import yaml
    from biped_cli.run.dds import params_tree
    from biped_cli.stack import load_stack_config
    from biped_core.errors import ConfigError
    from biped_core.params import schema
    from biped_core.resources import default_config
    from biped_ros.node_specs import NODES, PER_RUN, SHARED
    from biped_sim.scenario import ScenarioConfig

    def changed(info):
        """A valid value other than the default."""
        d = info.default
        if info.spec.choices:
            return next(c for c in info.spec.choices if c != d)
        if isinstance(d, bool):
            return not d
        if isinstance(d, int):
            return d + 1 if info.spec.high is None or d + 1 <= info.spec.high else d - 1
        if isinstance(d, float):
            v = d * 1.5 if d else 0.5
            return v if info.spec.high is None or v <= info.spec.high else (d + info.spec.low) / 2
        if isinstance(d, str):
            return d + 'x'
        items = list(d)
        if items and all(isinstance(x, (int, float)) for x in items):
            return [x * 0.9 for x in items]       # as long as the default (a vector)
        return items[:-1] if len(items) > 1 else ['/x']

    base = yaml.safe_load(default_config().read_text())
    checked = 0
    for name, spec in NODES.items():
        if not spec.stack:
            continue
        for cls in spec.file_sections():
            for info in schema(cls):
                value = changed(info)
                if info.name in PER_RUN:
                    with pytest.raises(ConfigError, match='set by biped walk for each run'):
                        load_stack_config(default_config(), {info.name: value})
                    continue
                tree = yaml.safe_load(yaml.safe_dump(base))
                section = '/**' if info.name in SHARED else name     # one key: in /**
                tree.setdefault(section, {'ros__parameters': {}})['ros__parameters'][
                    info.name] = value
                path = tmp_path / f'{name}_{info.name}.yaml'
                path.write_text(yaml.safe_dump(tree))
                for stack in (load_stack_config(default_config(), {info.name: value}),
                              load_stack_config(path)):
                    params = params_tree(stack, ScenarioConfig(), 'lockstep',
                                         tmp_path / 'r.json', tmp_path / 'bag')
                    got = params[name]['ros__parameters'][info.name]
                    assert got == (list(value) if isinstance(value, tuple) else value), \
                        (name, info.name, got, value)
                checked += 1
    assert checked > 100          # every file key of the six nodes (117 today)


def test_the_shipped_file_writes_each_shared_quantity_once_in_the_common_section():
    import yaml
    from biped_ros.node_specs import SHARED
    from biped_sim.params_file import flatten_yaml
    tree = yaml.safe_load(default_config().read_text())
    common = flatten_yaml(tree['/**']['ros__parameters'])
    for key in SHARED:
        assert key in common, key
        for node, body in tree.items():
            if node != '/**':
                assert key not in flatten_yaml(body['ros__parameters']), (node, key)


def test_nodes_that_disagree_on_one_quantity_are_an_error_naming_them(tmp_path):
    import yaml
    tree = yaml.safe_load(default_config().read_text())
    tree['state_estimator']['ros__parameters']['contact_force_n'] = 25.0
    path = tmp_path / 'apart.yaml'
    path.write_text(yaml.safe_dump(tree))
    with pytest.raises(ConfigError, match=r"contact_force_n is one quantity .*state_estimator "
                                          r"25\.0.*foot_placement_planner 20\.0.*/\*\*"):
        load_stack_config(path)
    # --set and /** give every node the one value
    stack = load_stack_config(default_config(), {'contact_force_n': 25.0,
                                                 'imu.gyro_range_radps': 4.0,
                                                 'safe_damping_nm_per_radps': 3.0})
    assert stack.estimator.contact_force_n == stack.planner.contact_force_n == 25.0
    assert stack.sim.imu.gyro_range_radps == stack.estimator.imu.gyro_range_radps == 4.0
    assert stack.controller.safe_damping_nm_per_radps == 3.0
    assert stack.driver_safety.safe_damping_nm_per_radps == 3.0


def test_a_common_key_that_no_node_declares_is_an_error(tmp_path):
    import yaml
    tree = yaml.safe_load(default_config().read_text())
    tree['/**']['ros__parameters']['contact_force'] = 25.0          # misspelt
    path = tmp_path / 'typo.yaml'
    path.write_text(yaml.safe_dump(tree))
    with pytest.raises(ConfigError, match=r'/\*\* sets contact_force, which no node declares'):
        load_stack_config(path)


def test_a_run_s_command_token_is_read_by_rcl_as_the_string_it_is(tmp_path):
    """rcl's parameter file parser reads a hex string such as 1539394222620e97 as a double
    (a string parameter then refuses it: a walk that failed to start at random); the tokens
    biped walk makes start with a letter and stay strings."""
    rclpy = pytest.importorskip('rclpy', reason='the rcl parser is ROS 2 Python\'s (rclpy)')
    from rclpy.node import Node
    from biped_cli.run.dds import command_token
    tokens = [command_token() for _ in range(50)]
    assert all(t[0].isalpha() and len(t) == 17 for t in tokens) and len(set(tokens)) == 50
    params = tmp_path / 'p.yaml'
    params.write_text('probe:\n  ros__parameters:\n    numeric: 1539394222620e97\n'
                      f'    token: {tokens[0]}\n')
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(params)], context=context)
    try:
        node = Node('probe', context=context)
        with pytest.raises(Exception, match='DOUBLE'):
            node.declare_parameter('numeric', 'a string')
        assert node.declare_parameter('token', 'a string').value == tokens[0]
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
