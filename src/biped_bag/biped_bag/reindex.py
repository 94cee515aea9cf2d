"""Recover a bag whose writer died (SIGKILL, power loss, a full disk): ``biped bag reindex BAG``.

Each ``.mcap`` file of the directory is read record by record from the start; every complete
chunk (its length on disk and its CRC intact) and every complete message outside a chunk is
kept, reading stops at the first torn record, whatever record the cut tears (a file cut at
any byte is recovered: test_bag_recovery.py).
A file that was closed properly is kept as it is. A torn file is rewritten as a complete MCAP
file (summary, indexes, ``rosbag2`` record) with the same name, the original is kept next to
it as ``<name>.mcap.torn``, and ``metadata.yaml`` is rewritten from what was recovered.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from biped_core.errors import BagError

from .metadata import TopicInfo, read_metadata, write_metadata
from .qos import parse_profiles
from .writer import McapFile, bag_info


@dataclass(frozen=True)
class FileRecovery:
    name: str
    complete: bool               # the file was closed properly and kept unchanged
    messages: int
    chunks: int


def _file_order(path: Path) -> tuple[int, str]:
    match = re.search(r'_(\d+)\.mcap$', path.name)
    return (int(match.group(1)) if match else 0, path.name)


def _is_complete(path: Path) -> bool:
    try:
        with open(path, 'rb') as f:
            return make_reader(f).get_summary() is not None
    except Exception:        # noqa: BLE001 - a torn file fails in many ways (struct, mcap, zstd)
        return False


def _salvage(path: Path) -> tuple[dict, dict, list[Message], dict, int]:
    """Schemas, channels, messages of every complete chunk, rosbag2 metadata, chunk count."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    custom: dict[str, str] = {}
    chunks = 0
    with open(path, 'rb') as f:
        reader = StreamReader(f, emit_chunks=True, validate_crcs=False)
        records = iter(reader.records)
        while True:
            try:
                record = next(records)
                inner = breakup_chunk(record, validate_crc=True) if isinstance(record, Chunk) \
                    else [record]
            except StopIteration:
                break
            except Exception:    # noqa: BLE001 - the torn tail: the reader fails there in many
                break            # ways (struct, McapError, EOFError, zstd, a bad length)
            chunks += isinstance(record, Chunk)
            for r in inner:
                if isinstance(r, Schema):
                    schemas[r.id] = r
                elif isinstance(r, Channel):
                    channels[r.id] = r
                elif isinstance(r, Message):
                    messages.append(r)
                elif isinstance(r, Metadata) and r.name == 'rosbag2':
                    custom.update(r.metadata)
    return schemas, channels, messages, custom, chunks


def _rewrite(path: Path, schemas: dict, channels: dict, messages: list[Message]) -> McapFile:
    texts = {s.name: s.data.decode() for s in schemas.values()}
    out = McapFile(path.with_suffix('.mcap.tmp'), schema_source=texts.__getitem__)
    out.path = path                  # the name it will have (metadata lists it)
    index: dict[int, int] = {}
    for cid, channel in sorted(channels.items()):
        schema = schemas.get(channel.schema_id)
        if schema is None:
            continue
        index[cid] = out.add_topic(TopicInfo(
            name=channel.topic, type=schema.name,
            qos=parse_profiles(channel.metadata.get('offered_qos_profiles', '')),
            type_description_hash=channel.metadata.get('topic_type_hash', '')))
    for msg in sorted(messages, key=lambda m: m.log_time):
        if msg.channel_id in index:
            out.write(index[msg.channel_id], msg.log_time, msg.data, msg.publish_time,
                      msg.sequence)
    return out


def reindex(directory: Path, ros_distro: str = 'jazzy') -> list[FileRecovery]:
    """Recover every complete chunk of the bag in ``directory`` and rewrite metadata.yaml."""
    directory = Path(directory)
    paths = sorted(directory.glob('*.mcap'), key=_file_order)
    if not paths:
        raise BagError(f'{directory} holds no .mcap file to reindex')
    custom: dict[str, str] = {}
    if (directory / 'metadata.yaml').is_file():
        try:
            custom = read_metadata(directory / 'metadata.yaml').custom_data
        except BagError:
            custom = {}
    files: list[McapFile] = []
    report: list[FileRecovery] = []
    for path in paths:
        schemas, channels, messages, _, chunks = _salvage(path)
        out = _rewrite(path, schemas, channels, messages)
        complete = _is_complete(path)
        files.append(out)
        report.append(FileRecovery(path.name, complete, len(messages), chunks))
    info = bag_info(files, ros_distro, custom)
    for path, out, rec in zip(paths, files, report):
        out.close(info)
        tmp = path.with_suffix('.mcap.tmp')
        if rec.complete:
            tmp.unlink()
        else:
            path.rename(path.with_suffix('.mcap.torn'))
            tmp.rename(path)
    write_metadata(directory, info)
    return report
