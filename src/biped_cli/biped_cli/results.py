"""Result files of the benchmarks and sweeps (JSON): each written with the code revision it
measured, and the last result of other code kept beside it (``<name>.previous.json``), so a
report prints each figure beside the one it replaced (bench/report.py)."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[3]      # the workspace (a git checkout, or not)


def code_revision(root: Path = ROOT) -> str | None:
    """The git commit of the code measured (with ``+`` if the tree had changes), if any."""
    try:
        head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=root,
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--untracked-files=no'],
                               cwd=root, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ('+' if dirty.strip() else '')


def previous_path(path: Path) -> Path:
    """Where the result ``path`` replaced is kept."""
    return path.with_name(path.stem + '.previous.json')


def write_result(path: Path, result: dict[str, Any]) -> None:
    """Write ``result`` (with its ``revision``) to ``path``; a result already there of
    another revision becomes the previous one (a rerun of the same code keeps the older
    previous: the figures of that code stand beside what they were before it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_file():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError):
            old = None
        if isinstance(old, dict) and old.get('revision') != result.get('revision'):
            previous_path(path).write_text(path.read_text())
    path.write_text(json.dumps(result, indent=2) + '\n')


def load_previous(path: Path) -> dict[str, Any] | None:
    """The result ``path`` replaced, or None."""
    previous = previous_path(path)
    return json.loads(previous.read_text()) if previous.is_file() else None
