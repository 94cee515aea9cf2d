"""``package://NAME/path`` in a URDF: the file ``share/NAME/path`` of the prefix that has
NAME in its ament index (``share/ament_index/resource_index/packages/NAME``), as ROS tools
resolve it. The prefixes: ``AMENT_PREFIX_PATH`` (a sourced ROS 2), then this Python's own
(``sys.prefix``, and the ``cmeel.prefix`` that pip wheels of ROS packages install into, such
as example-robot-data's)."""
from __future__ import annotations

import os
import re
import site
import sys
from pathlib import Path

from biped_core.errors import ConfigError

_URI = re.compile(r'package://([^/"\s]+)/')


def prefixes() -> list[Path]:
    found = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    found.append(Path(sys.prefix))
    for packages in [*site.getsitepackages(), site.getusersitepackages()]:
        found.append(Path(packages) / 'cmeel.prefix')
    return found


def package_share(name: str) -> Path:
    """``share/NAME`` of the first prefix whose ament index has NAME."""
    searched = prefixes()
    for prefix in searched:
        if (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / name).is_file():
            return prefix / 'share' / name
    raise ConfigError(f'package://{name}/: no package {name!r} in the ament index of '
                      f'{", ".join(str(p) for p in searched)} (install it, e.g. pip install '
                      f'{name}, or source the ROS 2 workspace that has it)')


def resolve_package_uris(text: str, source: str) -> str:
    """``text`` (a URDF) with every ``package://NAME/`` replaced by its share directory;
    ``source`` names the URDF in the error of a package that is not there."""
    shares: dict[str, str] = {}

    def share(match: re.Match) -> str:
        name = match.group(1)
        if name not in shares:
            try:
                shares[name] = str(package_share(name)) + '/'
            except ConfigError as exc:
                raise ConfigError(f'{source}: {exc}') from None
        return shares[name]
    return _URI.sub(share, text)
