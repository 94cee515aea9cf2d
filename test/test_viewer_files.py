"""config/biped.rviz and config/foxglove_layout.json name what the stack publishes: its
topics, frames and message fields (no RViz or Foxglove here: checked against the stack's
topic list and the message definitions)."""
from __future__ import annotations

import json
from pathlib import Path

import yaml

from biped_ros.node_config import RECORDED_TOPICS, RobotTfConfig

ROOT = Path(__file__).resolve().parents[1]
TYPES = {'/wbos/com': 'nav_msgs/msg/Odometry', '/sim/com': 'nav_msgs/msg/Odometry',
         '/planner/foot_target': 'geometry_msgs/msg/PointStamped'}


def _displays(config: dict) -> list[dict]:
    return config['Visualization Manager']['Displays']


def test_the_rviz_config_shows_the_robot_its_truth_and_the_markers():
    config = yaml.safe_load((ROOT / 'config' / 'biped.rviz').read_text())
    assert config['Visualization Manager']['Global Options']['Fixed Frame'] == 'odom'
    displays = {d['Class']: [] for d in _displays(config)}
    for d in _displays(config):
        displays[d['Class']].append(d)
    models = displays['rviz_default_plugins/RobotModel']
    assert {m['Description Topic']['Value'] for m in models} == {'/robot_description'}
    assert all(m['Description Topic']['Durability Policy'] == 'Transient Local' for m in models)
    prefixes = {m['TF Prefix'] for m in models}
    assert prefixes == {'', RobotTfConfig().truth_prefix.rstrip('/')}
    markers = displays['rviz_default_plugins/MarkerArray'][0]['Topic']['Value']
    assert markers in RECORDED_TOPICS
    assert 'rviz_default_plugins/TF' in displays


def _field_exists(type_name: str, path: list[str]) -> bool:
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    for name in path:
        fields = dict(store.fielddefs[type_name][1])
        if name not in fields:
            return False
        node, detail = fields[name]
        if node.name != 'NAME':                                 # a plain value: the leaf
            return name == path[-1]
        type_name = detail                                      # a nested message
    return True


def test_the_foxglove_layout_plots_fields_that_exist_and_shows_the_robot():
    layout = json.loads((ROOT / 'config' / 'foxglove_layout.json').read_text())
    panels = layout['configById']
    three_d = panels['3D!robot']
    assert set(three_d['topics']) <= set(RECORDED_TOPICS)
    assert three_d['followTf'] == 'base_link'
    ids = json.dumps(layout['layout'])
    assert all(panel in ids for panel in panels)                  # every panel is placed
    paths = [p['value'] for panel in panels.values() for p in panel.get('paths', [])]
    assert len(paths) == 4
    for value in paths:
        topic, *fields = value.split('.')
        assert topic in RECORDED_TOPICS and topic in TYPES, value
        assert _field_exists(TYPES[topic], fields), value
