"""The launch file for ``ros2 launch`` on a full ROS 2 install."""
from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'src' / 'biped_ros' / 'launch' / 'walk.launch.py'


def test_launch_file_starts_the_installed_executables():
    """Checked without launch: the executables it names are the package's entry points."""
    tree = ast.parse(LAUNCH.read_text())
    executables = {kw.value.value for node in ast.walk(tree) if isinstance(node, ast.Call)
                   for kw in node.keywords if kw.arg == 'executable'}
    setup = (ROOT / 'src' / 'biped_ros' / 'setup.py').read_text()
    assert executables == {'sim_bridge', 'state_estimator', 'wbos_controller',
                           'foot_placement_planner', 'recorder', 'robot_tf'}
    for exe in executables:
        assert f"'{exe} = biped_ros.{exe}:main'" in setup


@pytest.mark.skipif(importlib.util.find_spec('launch_ros') is None,
                    reason='launch/launch_ros are not on PyPI; the orchestration they do is '
                           'tested by test_dds.py through `biped walk --mode dds`')
def test_launch_description_builds():
    spec = importlib.util.spec_from_file_location('walk_launch', LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert len(module.generate_launch_description().entities) == 8
