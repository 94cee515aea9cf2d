"""Regenerate the golden bag (run it when a change of behaviour is intended):

    .venv/bin/python test/golden/regenerate.py

Records a 2 s lock-step walk of the flat scenario over DDS with the shipped parameters,
keeping the estimator's inputs (/imu, /joint_states, /foot_contact/*), its output (/odom),
the controller's and planner's outputs (/joint_commands, /planner/swing_reference), and
/sim/scenario, /sim/com, /sim/odom (what `biped walk` needs for its report).
test_golden.py feeds the sensors through the core's estimator and walking stack and requires
the estimates and the outputs back.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
BAG = HERE / 'flat_2s'
TOPICS = ['/imu', '/joint_states', '/odom', '/foot_contact/left', '/foot_contact/right',
          '/joint_commands', '/planner/swing_reference', '/sim/scenario', '/sim/com',
          '/sim/odom']


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'walk'
        proc = subprocess.run(
            [sys.executable, '-m', 'biped_cli.main', 'walk', '--mode', 'dds', '--scenario',
             'flat', '--duration', '2', '--out', str(out), '--no-figures', '--no-progress',
             '--set', f'topics={TOPICS}'],
            env={**os.environ, 'ROS_DOMAIN_ID': os.environ.get('ROS_DOMAIN_ID', '97')})
        if proc.returncode != 0:
            return proc.returncode
        shutil.rmtree(BAG, ignore_errors=True)
        shutil.copytree(out / 'bag', BAG)
    size = sum(p.stat().st_size for p in BAG.iterdir())
    print(f'golden bag: {BAG} ({size / 1e6:.2f} MB)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
