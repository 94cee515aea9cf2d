"""Where the robot description and configuration files are found.

In a source checkout (``pip install -e``) they are the workspace's top-level ``urdf/`` and
``config/``; after ``colcon build`` they are installed to ``share/biped_core/``.
"""
from __future__ import annotations

from pathlib import Path

from .errors import ConfigError

_SOURCE_ROOT = Path(__file__).resolve().parents[3]
URDF_NAME = 'passive_foot_biped.urdf'


def share_dir() -> Path:
    """The directory holding ``urdf/`` and ``config/``."""
    if (_SOURCE_ROOT / 'config' / 'biped.yaml').is_file():
        return _SOURCE_ROOT
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('biped_core'))
    except (ImportError, LookupError) as exc:
        raise ConfigError('cannot find config/biped.yaml: not in a source checkout and '
                          'biped_core is not installed in an ament index') from exc


def default_urdf() -> Path:
    return share_dir() / 'urdf' / URDF_NAME


def default_config() -> Path:
    return share_dir() / 'config' / 'biped.yaml'


def scenario_path(name_or_path: str) -> Path:
    """A scenario by name (``config/scenarios/NAME.yaml``) or by file path."""
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml'):
        if not path.is_file():
            raise ConfigError(f'scenario file {path} does not exist')
        return path
    candidate = share_dir() / 'config' / 'scenarios' / f'{name_or_path}.yaml'
    if not candidate.is_file():
        valid = sorted(p.stem for p in (share_dir() / 'config' / 'scenarios').glob('*.yaml'))
        raise ConfigError(f'unknown scenario {name_or_path!r}; valid: {", ".join(valid)}')
    return candidate
