"""Write a rosbag2 bag directory: ``metadata.yaml`` (version 9) + ``<dir>_0.mcap``,
``<dir>_1.mcap``, ... (split by size or duration, as rosbag2's ``--max-bag-size`` and
``--max-bag-duration``).

The MCAP file follows the ``ros2`` profile of rosbag2's MCAP storage: ``ros2msg`` schemas
with every dependency embedded, ``cdr`` channels carrying ``offered_qos_profiles`` and
``topic_type_hash``, messages whose data are the serialized CDR bytes, and a ``rosbag2``
metadata record with ``serialized_metadata`` (so rosbag2 parses the QoS strings as
version 9). Crash safety: the file is written unbuffered and a chunk is closed at least every
``flush_interval_ns`` of log time, so after a SIGKILL every closed chunk is on disk and
:func:`biped_bag.reindex.reindex` recovers it.

A full disk is an event, not a crash: before each write the file system's free space is
checked against ``min_free_bytes`` (room kept for closing the bag and for the run's other
outputs), and a write the disk refuses anyway (ENOSPC) is cut back to the last complete
record. Either way :class:`DiskFullError` is raised, the file ends at a record boundary and
:meth:`BagWriter.close` still closes it where the reserve allows (else reindex recovers it).
"""
from __future__ import annotations

import errno
import os
from pathlib import Path
from types import TracebackType
from typing import Callable

from biped_core.errors import BagError, DiskFullError

from .mcap_writer import COMPRESSIONS, McapWriter
from .metadata import BagInfo, FileInfo, TopicInfo, write_metadata
from .msgdefs import schema_text
from .qos import dump_profiles

LIBRARY = 'biped_bag 0.1.0'


def free_bytes(path: Path) -> int:
    """Bytes an unprivileged writer may still use on the file system holding ``path``."""
    stat = os.statvfs(path)
    return stat.f_bavail * stat.f_frsize


class _DirectFile:
    """A write-through file for the MCAP writer: every record goes to the kernel at once
    (nothing waits in a user-space buffer when the process is killed). A write that would
    leave less than ``min_free_bytes`` free, or that the disk refuses, raises DiskFullError
    with the file cut back to where the write began (a record boundary)."""

    def __init__(self, path: Path, min_free_bytes: int = 0) -> None:
        self.path = path
        self._raw = open(path, 'wb', buffering=0)
        self.min_free_bytes = min_free_bytes
        self.size = 0

    def write(self, data: bytes) -> int:
        if self.min_free_bytes:
            free = free_bytes(self.path.parent)
            if free - len(data) < self.min_free_bytes:
                raise DiskFullError(f'{self.path}: {free} bytes free, a record of {len(data)} '
                                    f'would leave less than the reserve of '
                                    f'{self.min_free_bytes} bytes')
        view = memoryview(data)
        try:
            while view:
                view = view[self._raw.write(view):]
        except OSError as exc:
            if exc.errno not in (errno.ENOSPC, errno.EDQUOT):
                raise
            os.ftruncate(self._raw.fileno(), self.size)      # no torn record left behind
            os.lseek(self._raw.fileno(), self.size, os.SEEK_SET)
            raise DiskFullError(f'{self.path}: the disk is full ({exc.strerror}; '
                                f'{free_bytes(self.path.parent)} bytes free)') from None
        self.size += len(data)
        return len(data)

    def close(self) -> None:
        self._raw.close()


class McapFile:
    """One ``ros2``-profile MCAP file of a bag."""

    def __init__(self, path: Path, *, compression: str = 'zstd',
                 chunk_size_bytes: int = 1 << 20, flush_interval_ns: int = 1_000_000_000,
                 schema_source: Callable[[str], str] = schema_text,
                 min_free_bytes: int = 0) -> None:
        if compression not in COMPRESSIONS:
            raise BagError(f'bag compression {compression!r} is not one of '
                           f'{sorted(COMPRESSIONS)}')
        self.path = Path(path)
        self._file = _DirectFile(self.path, min_free_bytes)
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
        self.torn = False                # closing failed: the file ends without its summary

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
        """One serialized message (CDR bytes with their 4-byte header). Counted first: it is
        in the chunk even when closing the full chunk then meets a full disk (the chunk is
        written at close, into the reserve)."""
        self.counts[index] += 1
        self._mcap.add_message(self._channel_ids[index], log_time_ns, data,
                               log_time_ns if publish_time_ns is None else publish_time_ns,
                               sequence & 0xFFFFFFFF)
        if self._last_flush_ns is None:
            self._last_flush_ns = log_time_ns
        elif log_time_ns - self._last_flush_ns >= self._flush_interval_ns:
            self._mcap.flush()
            self._last_flush_ns = log_time_ns

    @property
    def size_bytes(self) -> int:
        """Bytes on disk (complete records only)."""
        return self._file.size

    def start_ns(self) -> int | None:
        span = self._mcap.time_range()
        return None if span is None else span[0]

    @property
    def has_messages(self) -> bool:
        return self._mcap.time_range() is not None

    def file_info(self) -> FileInfo:
        """Start and duration from the MCAP writer's own book of log times."""
        start, end = self._mcap.time_range() or (0, 0)
        return FileInfo(self.path.name, start, end - start, sum(self.counts))

    def close(self, info: BagInfo) -> None:
        """Finish: the ``rosbag2`` metadata record, summary and indexes (into the free-space
        reserve: that is what it is kept for). A disk too full even for that raises
        DiskFullError; the file then ends at a record boundary (reindex recovers it)."""
        if self.closed:
            if self.torn:
                raise DiskFullError(f'{self.path} could not be finished (the disk was full)')
            return
        self.closed = True
        self._file.min_free_bytes = 0
        try:
            self._mcap.add_metadata('rosbag2', {'serialized_metadata': info.serialized(),
                                                'ROS_DISTRO': info.ros_distro})
            self._mcap.finish()
        except DiskFullError:
            self.torn = True
            raise
        finally:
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
    """``with BagWriter(dir) as bag: i = bag.add_topic(info); bag.write(i, t_ns, data)``.

    ``max_file_size_bytes`` / ``max_file_duration_ns`` (0: no limit) split the bag into
    ``<dir>_0.mcap``, ``<dir>_1.mcap``, ... at the first chunk boundary past the limit, every
    file with every topic, one ``metadata.yaml`` for all (rosbag2's layout)."""

    def __init__(self, directory: Path, *, ros_distro: str = 'jazzy',
                 custom_data: dict[str, str] | None = None, max_file_size_bytes: int = 0,
                 max_file_duration_ns: int = 0, **file_options) -> None:
        directory = Path(directory)
        if directory.exists() and any(directory.iterdir()):
            raise BagError(f'bag directory {directory} exists and is not empty; choose a new '
                           'one (a bag is never appended to)')
        directory.mkdir(parents=True, exist_ok=True)
        self.directory = directory
        self._options = file_options
        self._max_bytes = max_file_size_bytes
        self._max_ns = max_file_duration_ns
        self._files = [McapFile(directory / f'{directory.name}_0.mcap', **file_options)]
        self._file = self._files[0]
        self._ros_distro = ros_distro
        self._custom = dict(custom_data or {})
        self._split = bool(max_file_size_bytes or max_file_duration_ns)
        self.write = self._write_split if self._split else self._file.write

    def add_topic(self, topic: TopicInfo) -> int:
        return self._file.add_topic(topic)

    def _write_split(self, index: int, log_time_ns: int, data: bytes,
                     publish_time_ns: int | None = None, sequence: int = 0) -> None:
        current = self._file
        if current.has_messages and self._due(current, log_time_ns):
            self._next_file()
        self._file.write(index, log_time_ns, data, publish_time_ns, sequence)

    def _due(self, current: McapFile, log_time_ns: int) -> bool:
        if self._max_bytes and current.size_bytes >= self._max_bytes:
            return True
        start = current.start_ns()
        return bool(self._max_ns) and start is not None and log_time_ns - start >= self._max_ns

    def _next_file(self) -> None:
        """Close the current file and go on in the next, with the same topics (and indexes)."""
        done = self._file
        done.close(bag_info(self._files, self._ros_distro, self._custom))
        nxt = McapFile(self.directory / f'{self.directory.name}_{len(self._files)}.mcap',
                       **self._options)
        for topic in done.topics:
            nxt.add_topic(topic)
        self._files.append(nxt)
        self._file = nxt

    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    def set_custom_data(self, key: str, value: str) -> None:
        self._custom[str(key)] = str(value)

    @property
    def counts(self) -> dict[str, int]:
        totals: dict[str, int] = {}
        for f in self._files:
            for t, n in zip(f.topics, f.counts):
                totals[t.name] = totals.get(t.name, 0) + n
        return totals

    def close(self) -> Path:
        """Finish the MCAP file and write metadata.yaml; returns the bag directory. On a disk
        too full even to finish the file, DiskFullError is raised and no metadata.yaml
        written: the file ends at a record boundary, and ``biped bag reindex`` recovers it
        (a reader of the bag says so)."""
        if not self._file.closed:
            info = bag_info(self._files, self._ros_distro, self._custom)
            self._file.close(info)
            write_metadata(self.directory, info)
        return self.directory

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
