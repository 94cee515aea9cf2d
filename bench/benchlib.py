"""What every benchmark shares: where it ran, the command that ran it, its JSON result.

Each result file in bench/results/ carries ``machine`` and ``command`` (and the date), so
docs/benchmarks.md, written from these files by bench/report.py, states for every figure
the command and the machine that produced it.
"""
from __future__ import annotations

import os
import platform
import sys
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from biped_cli.results import code_revision, write_result


def machine() -> dict[str, object]:
    cpu = 'unknown'
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return {'cpu': cpu, 'cores': os.cpu_count(), 'python': platform.python_version(),
            'platform': platform.platform()}


def command_line() -> str:
    """How this benchmark was started, as a user types it."""
    script = Path(sys.argv[0])
    shown = f'bench/{script.name}' if script.parent.name == 'bench' else str(script)
    root = f'{Path(__file__).resolve().parents[1]}/'
    return ' '.join(['.venv/bin/python', shown, *(a.replace(root, '') for a in sys.argv[1:])])


def revision() -> str | None:
    """The git commit of the code measured (with ``+`` if the tree had changes), if any."""
    return code_revision(Path(__file__).resolve().parents[1])


def save(path: Path, result: dict[str, Any]) -> None:
    """Write ``result`` with the machine, the command, the code revision and the date."""
    out = {'command': command_line(), 'machine': machine(), 'revision': revision(),
           'date': datetime.now(timezone.utc).strftime('%Y-%m-%d'), **result}
    write_result(path, out)         # the result of other code kept as <name>.previous.json
