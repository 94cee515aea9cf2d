"""biped walk warms the report while a DDS walk runs (biped_cli.report.warmup): its modules
are imported by a thread of its own once started, and by none when the report is off."""
from __future__ import annotations

import subprocess
import sys

SCRIPT = '''
import sys
from biped_cli.report.warmup import MODULES, Warmup
assert not any(m in sys.modules for m in MODULES), 'imported before the warm-up'
off = Warmup(enabled=False)
off.start(); off.join()
assert not any(m in sys.modules for m in MODULES), 'a disabled warm-up imported'
on = Warmup(enabled=True)
on.start(); on.start(); on.join()
assert all(m in sys.modules for m in MODULES), [m for m in MODULES if m not in sys.modules]
print('ok')
'''


def test_the_report_modules_are_imported_by_the_warm_up_only_when_started():
    done = subprocess.run([sys.executable, '-c', SCRIPT], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == 'ok', done.stderr
