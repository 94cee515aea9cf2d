"""Read rosbag2 MCAP bags: a bag directory (metadata.yaml of version 4-9, one or more
``.mcap`` files, e.g. rosbag2's split bags) or a single ``.mcap`` file."""
from __future__ import annotations

import heapq
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator

from mcap.exceptions import McapError
from mcap.reader import make_reader

from biped_core.errors import BagError

from .metadata import BagInfo, FileInfo, TopicInfo, read_metadata
from .qos import parse_profiles


@dataclass(frozen=True, slots=True)
class BagMessage:
    topic: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes                  # serialized CDR, 4-byte header included


class Bag:
    """A bag opened for reading. ``Bag(path).messages(['/joint_states'])``."""

    def __init__(self, path: Path) -> None:
        path = Path(path)
        if not path.exists():
            raise BagError(f'no bag at {path}')
        if path.is_file():
            if path.suffix != '.mcap':
                raise BagError(f'{path} is not an .mcap file or a bag directory')
            self.directory = path.parent
            self.files = [path]
            self.info = _info_from_mcap([path])
            return
        self.directory = path
        meta = path / 'metadata.yaml'
        if not meta.is_file():
            found = sorted(p.name for p in path.glob('*.mcap'))
            hint = (f'; it has {found}: recover with `biped bag reindex {path}`' if found
                    else '')
            raise BagError(f'{path} has no metadata.yaml{hint}')
        self.info = read_metadata(meta)
        if self.info.storage_identifier != 'mcap':
            raise BagError(f'{path}: storage {self.info.storage_identifier!r} is not supported '
                           '(only mcap)')
        self.files = [path / name for name in self.info.relative_file_paths]
        missing = [str(f) for f in self.files if not f.is_file()]
        if missing:
            raise BagError(f'{path}: metadata.yaml lists missing files {missing}')

    @property
    def topics(self) -> dict[str, TopicInfo]:
        return {t.name: t for t, _ in self.info.topics}

    @property
    def counts(self) -> dict[str, int]:
        return {t.name: n for t, n in self.info.topics}

    def schema(self, type_name: str) -> str:
        """The ros2msg schema text stored for ``type_name``."""
        for path in self.files:
            with open(path, 'rb') as f:
                summary = _summary(path, f)
                for schema in summary.schemas.values():
                    if schema.name == type_name:
                        return schema.data.decode()
        raise BagError(f'no schema {type_name!r} in {self.directory}; types: '
                       f'{sorted({t.type for t in self.topics.values()})}')

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Every message (of ``topics``, if given) in log-time order across all files."""
        wanted = None if topics is None else list(topics)
        if wanted is not None:
            unknown = sorted(set(wanted) - set(self.topics))
            if unknown:
                raise BagError(f'topics {unknown} are not in {self.directory}; it has '
                               f'{sorted(self.topics)}')
        streams = [_file_messages(p, wanted) for p in self.files]
        yield from heapq.merge(*streams, key=lambda m: m.log_time_ns)


def _summary(path: Path, stream):
    try:
        summary = make_reader(stream).get_summary()
    except (McapError, ValueError, EOFError) as exc:
        raise BagError(f'{path} is not a complete MCAP file ({exc}); recover it with '
                       f'`biped bag reindex {path.parent}`') from None
    if summary is None:
        raise BagError(f'{path} has no MCAP summary; recover it with '
                       f'`biped bag reindex {path.parent}`')
    return summary


def _file_messages(path: Path, topics: list[str] | None) -> Iterator[BagMessage]:
    """One file's messages in log-time order: straight from the chunk indexes when the
    file has them (10x faster than mcap's record-by-record reader, which dominated the
    reports of long runs), else through mcap's reader."""
    with open(path, 'rb') as f:
        summary = _summary(path, f)
        if summary.chunk_indexes:
            yield from _chunked_messages(f, summary, topics)
            return
        f.seek(0)
        reader = make_reader(f)
        for _, channel, msg in reader.iter_messages(topics=topics, log_time_order=True):
            yield BagMessage(channel.topic, msg.log_time, msg.publish_time, msg.sequence,
                             msg.data)


_CHUNK_HEAD = struct.Struct('<BQQQQI')      # opcode, length, start, end, size, crc
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_RECORD = struct.Struct('<BQ')
_MESSAGE = struct.Struct('<HIQQ')            # channel, sequence, log time, publish time
_MESSAGE_OPCODE = 0x05


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == '':
        return data
    if compression == 'zstd':
        import zstandard
        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == 'lz4':
        import lz4.frame
        return lz4.frame.decompress(data)
    raise BagError(f'unsupported MCAP chunk compression {compression!r}')


def _chunk_messages(f, index, topic_of: dict[int, str]) -> list[BagMessage]:
    f.seek(index.chunk_start_offset)
    raw = f.read(index.chunk_length)
    _, _, _, _, size, _ = _CHUNK_HEAD.unpack_from(raw, 0)
    pos = _CHUNK_HEAD.size
    (n,) = _U32.unpack_from(raw, pos)
    compression = raw[pos + 4:pos + 4 + n].decode()
    pos += 4 + n
    (length,) = _U64.unpack_from(raw, pos)
    pos += 8
    buf = _decompress(compression, raw[pos:pos + length], size)
    out: list[BagMessage] = []
    pos, end = 0, len(buf)
    head = _RECORD.size
    while pos < end:
        opcode, length = _RECORD.unpack_from(buf, pos)
        if opcode == _MESSAGE_OPCODE:
            channel, seq, log_time, pub_time = _MESSAGE.unpack_from(buf, pos + head)
            topic = topic_of.get(channel)
            if topic is not None:
                out.append(BagMessage(topic, log_time, pub_time, seq,
                                      buf[pos + head + _MESSAGE.size:pos + head + length]))
        pos += head + length
    out.sort(key=lambda m: m.log_time_ns)
    return out


def _chunked_messages(f, summary, topics: list[str] | None) -> Iterator[BagMessage]:
    topic_of = {cid: ch.topic for cid, ch in summary.channels.items()
                if topics is None or ch.topic in topics}
    wanted = set(topic_of)
    chunks = sorted(summary.chunk_indexes,
                    key=lambda c: (c.message_start_time, c.chunk_start_offset))
    chunks = [c for c in chunks if not c.message_index_offsets
              or not wanted.isdisjoint(c.message_index_offsets)]
    overlapping = any(b.message_start_time < a.message_end_time
                      for a, b in zip(chunks, chunks[1:]))
    if not overlapping:
        for index in chunks:
            yield from _chunk_messages(f, index, topic_of)
        return
    yield from heapq.merge(*(iter(_chunk_messages(f, c, topic_of)) for c in chunks),
                           key=lambda m: m.log_time_ns)


def _info_from_mcap(paths: list[Path]) -> BagInfo:
    """Bag info of MCAP files without metadata.yaml, from their summaries."""
    topics: dict[str, list] = {}
    files = []
    for path in paths:
        with open(path, 'rb') as f:
            summary = _summary(path, f)
        stats = summary.statistics
        counts = stats.channel_message_counts if stats else {}
        for cid, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            entry = topics.setdefault(channel.topic, [TopicInfo(
                name=channel.topic, type=schema.name if schema else '',
                qos=parse_profiles(channel.metadata.get('offered_qos_profiles', '')),
                type_description_hash=channel.metadata.get('topic_type_hash', '')), 0])
            entry[1] += counts.get(cid, 0)
        start = stats.message_start_time if stats else 0
        end = stats.message_end_time if stats else 0
        files.append(FileInfo(path.name, start, end - start,
                              stats.message_count if stats else 0))
    start = min(f.starting_time_ns for f in files)
    end = max(f.starting_time_ns + f.duration_ns for f in files)
    return BagInfo(version=9, storage_identifier='mcap', starting_time_ns=start,
                   duration_ns=end - start, message_count=sum(f.message_count for f in files),
                   topics=tuple((t, n) for t, n in topics.values()),
                   relative_file_paths=tuple(p.name for p in paths), files=tuple(files))


def describe(bag: Bag) -> str:
    """What ``ros2 bag info`` prints, for ``biped bag info``."""
    info = bag.info
    lines = [f'Files:             {", ".join(info.relative_file_paths)}',
             f'Bag size:          {sum(f.stat().st_size for f in bag.files) / 1e6:.1f} MB',
             'Storage id:        mcap',
             f'Metadata version:  {info.version}',
             f'Duration:          {info.duration_ns / 1e9:.3f} s',
             f'Start:             {info.starting_time_ns / 1e9:.9f} s',
             f'Messages:          {info.message_count}',
             'Topic information:']
    for topic, count in sorted(info.topics, key=lambda tc: tc[0].name):
        qos = topic.qos[0] if topic.qos else None
        qos_text = f'{qos.reliability}, {qos.durability}, depth {qos.depth}' if qos \
            else 'default QoS'
        lines.append(f'  {topic.name:<28} {topic.type:<36} {count:>8} msgs  '
                     f'{topic.serialization_format}  ({qos_text})')
    return '\n'.join(lines)
