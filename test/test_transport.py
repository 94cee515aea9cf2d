"""The stack's Fast DDS profile (config/fastdds.xml, docs/ros.md "Transport"): Fast DDS reads
it without an error, and biped walk's nodes run with it unless a profile is set already or
the middleware is another."""
from __future__ import annotations

import subprocess
import sys

from biped_cli.run.dds import node_env
from biped_core.resources import fastdds_profile

NODE = ('import rclpy; rclpy.init(); node = rclpy.create_node("transport_probe"); '
        'node.create_publisher(__import__("std_msgs.msg", fromlist=["String"]).String, '
        '"/probe", 10); rclpy.shutdown(); print("created")')


def test_fast_dds_reads_the_profile_without_an_error():
    env = {**node_env(), 'FASTRTPS_DEFAULT_PROFILES_FILE': str(fastdds_profile()),
           'ROS_DOMAIN_ID': '97'}
    proc = subprocess.run([sys.executable, '-c', NODE], env=env, capture_output=True,
                          text=True, timeout=60)
    said = proc.stdout + proc.stderr                # Fast DDS logs to either
    assert proc.returncode == 0 and 'created' in proc.stdout, said
    assert 'XMLPARSER' not in said and 'Error' not in said, said


def test_a_broken_profile_is_reported_by_fast_dds(tmp_path):
    """The check above can fail: Fast DDS does name a profile it cannot parse."""
    bad = tmp_path / 'bad.xml'
    bad.write_text('<dds><profiles><participant profile_name="p" is_default_profile="true">'
                   '<rtps><no_such_tag>1</no_such_tag></rtps></participant></profiles></dds>')
    env = {**node_env(), 'FASTRTPS_DEFAULT_PROFILES_FILE': str(bad), 'ROS_DOMAIN_ID': '97'}
    proc = subprocess.run([sys.executable, '-c', NODE], env=env, capture_output=True,
                          text=True, timeout=60)
    assert 'XMLPARSER' in proc.stdout + proc.stderr


def test_the_walks_nodes_get_the_profile_unless_one_is_set(monkeypatch):
    for name in ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE',
                 'RMW_IMPLEMENTATION'):
        monkeypatch.delenv(name, raising=False)
    assert node_env()['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(fastdds_profile())
    assert fastdds_profile().is_file()
    monkeypatch.setenv('FASTDDS_DEFAULT_PROFILES_FILE', '/mine.xml')
    env = node_env()
    assert env['FASTDDS_DEFAULT_PROFILES_FILE'] == '/mine.xml'
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in env
    monkeypatch.delenv('FASTDDS_DEFAULT_PROFILES_FILE')
    monkeypatch.setenv('RMW_IMPLEMENTATION', 'rmw_cyclonedds_cpp')
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in node_env()
