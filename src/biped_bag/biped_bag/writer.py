"""Write a rosbag2 bag directory: ``metadata.yaml`` (version 9) + ``<dir>_0.mcap``.

The MCAP file follows the ``ros2`` profile of rosbag2's MCAP storage: ``ros2msg`` schemas
with every dependency embedded, ``cdr`` channels carrying ``offered_qos_profiles`` and
``topic_type_hash``, messages whose data are the serialized CDR bytes, and a ``rosbag2``
metadata record with ``serialized_metadata`` (so rosbag2 parses the QoS strings as
version 9). Crash safety: the file is written unbuffered and a chunk is closed at least every
``flush_interval_ns`` of log time, so after a SIGKILL every closed chunk is on disk and
:func:`biped_bag.reindex.reindex` recovers it.
"""
from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Callable

from biped_core.errors import BagError

from .mcap_writer import COMPRESSIONS, McapWriter
from .metadata import BagInfo, FileInfo, TopicInfo, write_metadata
from .msgdefs import schema_text
from .qos import dump_profiles

LIBRARY = 'biped_bag 0.1.0'


class _DirectFile:
    """A write-through file for the MCAP writer: every record goes to the kernel at once
    (nothing waits in a user-space buffer when the process is killed)."""

    def __init__(self, path: Path) -> None:
        self._raw = open(path, 'wb', buffering=0)

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[self._raw.write(view):]
        return len(data)

    def close(self) -> None:
        self._raw.close()


class McapFile:
    """One ``ros2``-profile MCAP file of a bag."""

    def __init__(self, path: Path, *, compression: str = 'zstd',
                 chunk_size_bytes: int = 1 << 20, flush_interval_ns: int = 1_000_000_000,
                 schema_source: Callable[[str], str] = schema_text) -> None:
        if compression not in COMPRESSIONS:
            raise BagError(f'bag compression {compression!r} is not one of '
                           f'{sorted(COMPRESSIONS)}')
        self.path = Path(path)
        self._file = _DirectFile(self.path)
        self._mcap = McapWriter(self._file, chunk_size=chunk_size_bytes,
                                compression=compression)
        self._mcap.start(profile='ros2', library=LIBRARY)
        self._flush_interval_ns = flush_interval_ns
        self._schema_source = schema_source
        self._schemas: dict[str, int] = {}
        self.topics: list[TopicInfo] = []
        self._channel_ids: list[int] = []
        self.counts: list[int] = []
        self._last_flush_ns: int | None = None
        self.closed = False

    def add_topic(self, topic: TopicInfo) -> int:
        """Register a topic; returns the index to pass to :meth:`write`."""
        if any(t.name == topic.name for t in self.topics):
            raise BagError(f'topic {topic.name} is already in the bag')
        schema_id = self._schemas.get(topic.type)
        if schema_id is None:
            text = self._schema_source(topic.type)
            schema_id = self._mcap.register_schema(topic.type, 'ros2msg', text.encode())
            self._schemas[topic.type] = schema_id
        self._channel_ids.append(self._mcap.register_channel(
            topic.name, 'cdr', schema_id,
            {'offered_qos_profiles': dump_profiles(topic.qos),
             'topic_type_hash': topic.type_description_hash}))
        self.topics.append(topic)
        self.counts.append(0)
        return len(self.topics) - 1

    def write(self, index: int, log_time_ns: int, data: bytes,
              publish_time_ns: int | None = None, sequence: int = 0) -> None:
        """One serialized message (CDR bytes with their 4-byte header)."""
        self._mcap.add_message(self._channel_ids[index], log_time_ns, data,
                               log_time_ns if publish_time_ns is None else publish_time_ns,
                               sequence & 0xFFFFFFFF)
        self.counts[index] += 1
        if self._last_flush_ns is None:
            self._last_flush_ns = log_time_ns
        elif log_time_ns - self._last_flush_ns >= self._flush_interval_ns:
            self._mcap.flush()
            self._last_flush_ns = log_time_ns

    @property
    def has_messages(self) -> bool:
        return self._mcap.time_range() is not None

    def file_info(self) -> FileInfo:
        """Start and duration from the MCAP writer's own book of log times."""
        start, end = self._mcap.time_range() or (0, 0)
        return FileInfo(self.path.name, start, end - start, sum(self.counts))

    def close(self, info: BagInfo) -> None:
        """Finish: the ``rosbag2`` metadata record, summary and indexes."""
        if self.closed:
            return
        self.closed = True
        self._mcap.add_metadata('rosbag2', {'serialized_metadata': info.serialized(),
                                            'ROS_DISTRO': info.ros_distro})
        self._mcap.finish()
        self._file.close()


def bag_info(files: list[McapFile], ros_distro: str, custom: dict[str, str]) -> BagInfo:
    """metadata.yaml content for the given files (counts summed per topic name)."""
    infos = [f.file_info() for f in files if f.has_messages] or \
        [files[0].file_info()]
    start = min(i.starting_time_ns for i in infos)
    end = max(i.starting_time_ns + i.duration_ns for i in infos)
    topics: dict[str, tuple[TopicInfo, int]] = {}
    for f in files:
        for topic, n in zip(f.topics, f.counts):
            prev = topics.get(topic.name)
            topics[topic.name] = (topic, n + (prev[1] if prev else 0))
    return BagInfo(version=9, storage_identifier='mcap', starting_time_ns=start,
                   duration_ns=end - start, message_count=sum(n for _, n in topics.values()),
                   topics=tuple(topics.values()),
                   relative_file_paths=tuple(f.path.name for f in files),
                   files=tuple(f.file_info() for f in files), custom_data=custom,
                   ros_distro=ros_distro)


class BagWriter:
    """``with BagWriter(dir) as bag: i = bag.add_topic(info); bag.write(i, t_ns, data)``."""

    def __init__(self, directory: Path, *, ros_distro: str = 'jazzy',
                 custom_data: dict[str, str] | None = None, **file_options) -> None:
        directory = Path(directory)
        if directory.exists() and any(directory.iterdir()):
            raise BagError(f'bag directory {directory} exists and is not empty; choose a new '
                           'one (a bag is never appended to)')
        directory.mkdir(parents=True, exist_ok=True)
        self.directory = directory
        self._file = McapFile(directory / f'{directory.name}_0.mcap', **file_options)
        self._ros_distro = ros_distro
        self._custom = dict(custom_data or {})
        self.add_topic = self._file.add_topic
        self.write = self._file.write

    def set_custom_data(self, key: str, value: str) -> None:
        self._custom[str(key)] = str(value)

    @property
    def counts(self) -> dict[str, int]:
        return {t.name: n for t, n in zip(self._file.topics, self._file.counts)}

    def close(self) -> Path:
        """Finish the MCAP file and write metadata.yaml; returns the bag directory."""
        if not self._file.closed:
            info = bag_info([self._file], self._ros_distro, self._custom)
            self._file.close(info)
            write_metadata(self.directory, info)
        return self.directory

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
