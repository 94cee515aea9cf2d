"""Where the robot description and the parameter file are found.

In a source checkout (``pip install -e``, ``colcon build --symlink-install``) they are the
workspace's top-level ``urdf/`` and ``config/``; after an install (``colcon build``, ``pip
install``) ``share/biped_core/`` of the same prefix as this package. Found from this file's
location only: no environment variable, no ament index (the core imports no ROS module).
"""
from __future__ import annotations

from pathlib import Path

from .errors import ConfigError

_HERE = Path(__file__).resolve()
_SOURCE_ROOT = _HERE.parents[3]                 # <workspace>/src/biped_core/biped_core/
_PREFIX = _HERE.parents[4]                      # <prefix>/lib/pythonX.Y/site-packages/...
URDF_NAME = 'passive_foot_biped.urdf'


def share_dir() -> Path:
    """The directory holding ``urdf/`` and ``config/``."""
    for candidate in (_SOURCE_ROOT, _PREFIX / 'share' / 'biped_core'):
        if (candidate / 'config' / 'biped.yaml').is_file():
            return candidate
    raise ConfigError(f'cannot find config/biped.yaml: neither in the source checkout '
                      f'{_SOURCE_ROOT} nor installed in {_PREFIX / "share" / "biped_core"}')


def named_file(name_or_path: str | Path, folder: str, what: str) -> Path:
    """``config/<folder>/<name>.yaml`` by name, or the path of such a file (``what``: the
    kind of file, for the errors: 'scenario', 'robot')."""
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml'):
        if not path.is_file():
            raise ConfigError(f'{what} file {path} does not exist')
        return path
    directory = share_dir() / 'config' / folder
    candidate = directory / f'{name_or_path}.yaml'
    if not candidate.is_file():
        valid = sorted(p.stem for p in directory.glob('*.yaml'))
        raise ConfigError(f'unknown {what} {str(name_or_path)!r}; valid: {", ".join(valid)}, '
                          f'or the path of a {what} file (.yaml)')
    return candidate


def default_urdf() -> Path:
    return share_dir() / 'urdf' / URDF_NAME


def default_config() -> Path:
    return share_dir() / 'config' / 'biped.yaml'


def fastdds_profile() -> Path:
    """The stack's Fast DDS profile (config/fastdds.xml: docs/ros.md, "Transport")."""
    return share_dir() / 'config' / 'fastdds.xml'
