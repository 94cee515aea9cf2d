"""metadata.yaml of a rosbag2 bag directory: write version 9, read versions 4-9."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

from biped_core.errors import BagError

from .qos import Qos, parse_profiles

VERSION = 9
TOP = 'rosbag2_bagfile_information'


@dataclass(frozen=True)
class TopicInfo:
    name: str
    type: str                                   # 'sensor_msgs/msg/JointState'
    qos: tuple[Qos, ...] = ()
    serialization_format: str = 'cdr'
    type_description_hash: str = ''


@dataclass(frozen=True)
class FileInfo:
    path: str
    starting_time_ns: int
    duration_ns: int
    message_count: int


@dataclass(frozen=True)
class BagInfo:
    version: int
    storage_identifier: str
    starting_time_ns: int
    duration_ns: int
    message_count: int
    topics: tuple[tuple[TopicInfo, int], ...]   # (topic, message count)
    relative_file_paths: tuple[str, ...]
    files: tuple[FileInfo, ...] = ()
    custom_data: dict[str, str] = field(default_factory=dict)
    ros_distro: str = ''
    compression_format: str = ''
    compression_mode: str = ''

    def to_dict(self) -> dict:
        """Every key of version 9, as rosbag2 Jazzy writes them."""
        return {
            'version': VERSION,
            'storage_identifier': self.storage_identifier,
            'duration': {'nanoseconds': self.duration_ns},
            'starting_time': {'nanoseconds_since_epoch': self.starting_time_ns},
            'message_count': self.message_count,
            'topics_with_message_count': [
                {'topic_metadata': {
                    'name': t.name, 'type': t.type,
                    'serialization_format': t.serialization_format,
                    'offered_qos_profiles': [q.to_dict() for q in t.qos],
                    'type_description_hash': t.type_description_hash},
                 'message_count': n} for t, n in self.topics],
            'compression_format': self.compression_format,
            'compression_mode': self.compression_mode,
            'relative_file_paths': list(self.relative_file_paths),
            'files': [{'path': f.path,
                       'starting_time': {'nanoseconds_since_epoch': f.starting_time_ns},
                       'duration': {'nanoseconds': f.duration_ns},
                       'message_count': f.message_count} for f in self.files],
            'custom_data': dict(self.custom_data) or None,
            'ros_distro': self.ros_distro,
        }

    def serialized(self) -> str:
        """The YAML of :meth:`to_dict` (what the MCAP ``rosbag2`` metadata record holds)."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False)


def write_metadata(directory: Path, info: BagInfo) -> Path:
    """Write ``metadata.yaml`` atomically (a crash never leaves half a file)."""
    path = directory / 'metadata.yaml'
    tmp = path.with_suffix('.yaml.tmp')
    tmp.write_text(yaml.safe_dump({TOP: info.to_dict()}, sort_keys=False))
    tmp.replace(path)
    return path


def _required(d: dict, key: str, where: str):
    if key not in d:
        raise BagError(f'{where}: missing key {key!r}')
    return d[key]


def read_metadata(path: Path) -> BagInfo:
    """Parse a rosbag2 ``metadata.yaml`` of version 4 to 9."""
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f'cannot read {path}: {exc}') from None
    if not isinstance(doc, dict) or TOP not in doc:
        raise BagError(f'{path}: not a rosbag2 metadata file (no {TOP!r} key)')
    d = doc[TOP]
    version = int(_required(d, 'version', str(path)))
    if not 4 <= version <= VERSION:
        raise BagError(f'{path}: metadata version {version} is not supported (4..{VERSION})')
    topics = []
    for entry in _required(d, 'topics_with_message_count', str(path)) or []:
        tm = entry['topic_metadata']
        topics.append((TopicInfo(name=tm['name'], type=tm['type'],
                                 qos=parse_profiles(tm.get('offered_qos_profiles', '')),
                                 serialization_format=tm.get('serialization_format', 'cdr'),
                                 type_description_hash=tm.get('type_description_hash', '')),
                       int(entry['message_count'])))
    files = tuple(FileInfo(f['path'], int(f['starting_time']['nanoseconds_since_epoch']),
                           int(f['duration']['nanoseconds']), int(f['message_count']))
                  for f in d.get('files') or [])
    return BagInfo(
        version=version, storage_identifier=str(_required(d, 'storage_identifier', str(path))),
        starting_time_ns=int(d['starting_time']['nanoseconds_since_epoch']),
        duration_ns=int(d['duration']['nanoseconds']),
        message_count=int(d['message_count']), topics=tuple(topics),
        relative_file_paths=tuple(_required(d, 'relative_file_paths', str(path))),
        files=files, custom_data=dict(d.get('custom_data') or {}),
        ros_distro=str(d.get('ros_distro') or ''),
        compression_format=str(d.get('compression_format') or ''),
        compression_mode=str(d.get('compression_mode') or ''))
