"""ros2msg schema text of a message type, with every dependency embedded.

The MCAP ``ros2`` profile stores, per schema: the type's own ``.msg`` text, then for each
dependency once (depth first) a line of 80 ``=``, a line ``MSG: pkg/Name`` and that type's
``.msg`` text. The ``.msg`` files are looked up in the ``share/<pkg>/msg/`` directories of the
prefixes on ``AMENT_PREFIX_PATH`` (a sourced ROS install) and of this Python environment
(the PyPI wheels install them under ``<venv>/share``).
"""
from __future__ import annotations

import os
import re
import sys
from functools import lru_cache
from pathlib import Path

from biped_core.errors import BagError

SEPARATOR = '=' * 80
PRIMITIVES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})
_FIELD = re.compile(r'^\s*([A-Za-z][\w/]*)(?:<=\d+)?(?:\[[^\]]*\])?\s+\w+')


def share_dirs() -> list[Path]:
    """Prefixes' share directories, in lookup order (a sourced ROS first)."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    seen: list[Path] = []
    for prefix in prefixes:
        share = Path(prefix) / 'share'
        if share.is_dir() and share not in seen:
            seen.append(share)
    return seen


def normalize(type_name: str) -> tuple[str, str]:
    """('sensor_msgs', 'JointState') from 'sensor_msgs/msg/JointState' or
    'sensor_msgs/JointState'."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise BagError(f'bad message type {type_name!r}: expected pkg/msg/Name or pkg/Name')


@lru_cache(maxsize=None)
def msg_text(package: str, name: str) -> str:
    """The ``.msg`` file of ``package/name``."""
    for share in share_dirs():
        path = share / package / 'msg' / f'{name}.msg'
        if path.is_file():
            return path.read_text()
    raise BagError(f'no definition of {package}/msg/{name}: looked for {package}/msg/{name}.msg '
                   f'under {[str(s) for s in share_dirs()]}; install the package that '
                   'provides it or source its ROS workspace')


def field_types(text: str, package: str) -> list[tuple[str, str]]:
    """(written type, resolved 'pkg/Name') of every non-primitive field, in order.
    Constants (``int8 A=1``) and comments are skipped; ``Header`` means std_msgs/Header and a
    bare name refers to the same package, as in rosidl."""
    out = []
    for line in text.splitlines():
        body = line.split('#', 1)[0]
        match = _FIELD.match(body)
        if match is None or '=' in body[match.end(1):]:
            continue                                        # blank, comment or constant
        written = match.group(1)
        if written in PRIMITIVES:
            continue
        if '/' in written:
            resolved = written
        elif written == 'Header':
            resolved = 'std_msgs/Header'
        else:
            resolved = f'{package}/{written}'
        out.append((written, resolved))
    return out


def schema_text(type_name: str) -> str:
    """The ros2msg schema of ``type_name`` (see the module docstring)."""
    package, name = normalize(type_name)
    text = msg_text(package, name)
    parts = [text.rstrip('\n')]
    seen: set[str] = set()

    def visit(pkg: str, body: str) -> None:
        for written, resolved in field_types(body, pkg):
            if resolved in seen:
                continue
            seen.add(resolved)
            dep_pkg, dep_name = resolved.split('/')
            dep_text = msg_text(dep_pkg, dep_name)
            parts.append(f'{SEPARATOR}\nMSG: {resolved}\n{dep_text.rstrip(chr(10))}')
            visit(dep_pkg, dep_text)

    visit(package, text)
    return '\n'.join(parts) + '\n'
