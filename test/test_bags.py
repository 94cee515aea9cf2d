"""rosbag2-compatible bags: our writer is read by independent readers (rosbags,
mcap + mcap_ros2), our reader reads bags rosbag2 wrote itself, and a bag whose writer was
SIGKILLed is recovered by reindex."""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from biped_bag.counter import TopicCount, totals
from biped_bag.metadata import TopicInfo, read_metadata
from biped_bag.msgdefs import SEPARATOR, schema_text
from biped_bag.qos import Qos, dump_profiles, parse_profiles
from biped_bag.reader import Bag
from biped_bag.reindex import reindex
from biped_bag.writer import BagWriter
from biped_core.errors import BagError

pytest.importorskip('rclpy', reason='ROS 2 Python (rclpy) is not installed')

from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

# copied unchanged from rosbag2's own test bags (Apache-2.0)
FIXTURES = Path(__file__).resolve().parent / 'fixtures' / 'rosbag2'
V9_KEYS = {'version', 'storage_identifier', 'duration', 'starting_time', 'message_count',
           'topics_with_message_count', 'compression_format', 'compression_mode',
           'relative_file_paths', 'files', 'custom_data', 'ros_distro'}
RELIABLE = Qos(depth=100)
LATCHED = Qos(depth=1, durability='transient_local')
SENSOR = Qos(depth=5, reliability='best_effort')


def joint_state(k: int) -> bytes:
    msg = JointState(name=['a', 'b'], position=[0.1 * k, 0.2], velocity=[0.0, 1.0],
                     effort=[float(k), -1.0])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
    return serialize_message(msg)


def write_sample_bag(path: Path, n: int = 500) -> Path:
    with BagWriter(path, chunk_size_bytes=8192) as bag:
        js = bag.add_topic(TopicInfo('/joint_states', 'sensor_msgs/msg/JointState', (SENSOR,)))
        chatter = bag.add_topic(TopicInfo('/chatter', 'std_msgs/msg/String', (RELIABLE,)))
        desc = bag.add_topic(TopicInfo('/robot_description', 'std_msgs/msg/String',
                                       (LATCHED,)))
        bag.write(desc, 0, serialize_message(String(data='<robot/>')))
        for k in range(n):
            bag.write(js, k * 1_000_000, joint_state(k), sequence=k + 1)
            if k % 10 == 0:
                bag.write(chatter, k * 1_000_000 + 1, serialize_message(String(data=f'{k}')))
    return path


def test_our_bag_is_read_by_rosbags_with_types_counts_and_qos(tmp_path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    path = write_sample_bag(tmp_path / 'bag')
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert {t: (c.msgtype, c.msgcount) for t, c in conns.items()} == {
            '/joint_states': ('sensor_msgs/msg/JointState', 500),
            '/chatter': ('std_msgs/msg/String', 50),
            '/robot_description': ('std_msgs/msg/String', 1)}
        qos = conns['/joint_states'].ext.offered_qos_profiles[0]
        assert qos.reliability.name == 'BEST_EFFORT' and qos.depth == 5
        assert conns['/robot_description'].ext.offered_qos_profiles[0].durability.name == \
            'TRANSIENT_LOCAL'
        last = None
        for conn, stamp, raw in reader.messages(connections=[conns['/joint_states']]):
            last = store.deserialize_cdr(raw, conn.msgtype)
        assert list(last.effort) == [499.0, -1.0] and list(last.name) == ['a', 'b']


def test_our_bag_decodes_with_mcap_ros2_and_embeds_every_dependency(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    path = write_sample_bag(tmp_path / 'bag')
    mcap_file = path / 'bag_0.mcap'
    with open(mcap_file, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == 'ros2'
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        assert schemas['sensor_msgs/msg/JointState'].encoding == 'ros2msg'
        text = schemas['sensor_msgs/msg/JointState'].data.decode()
        assert f'{SEPARATOR}\nMSG: std_msgs/Header\n' in text
        assert 'MSG: builtin_interfaces/Time' in text
        channels = {c.topic: c for c in summary.channels.values()}
        assert channels['/chatter'].message_encoding == 'cdr'
        assert set(channels['/chatter'].metadata) == {'offered_qos_profiles',
                                                      'topic_type_hash'}
        assert yaml.safe_load(channels['/chatter'].metadata['offered_qos_profiles'])[0][
            'reliability'] == 'reliable'                       # version 9: strings
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert 'serialized_metadata' in meta['rosbag2']
        assert yaml.safe_load(meta['rosbag2']['serialized_metadata'])['version'] == 9
        decoded = [m.decoded_message for m in reader.iter_decoded_messages(
            topics=['/joint_states'])]
    assert len(decoded) == 500 and decoded[7].position[0] == pytest.approx(0.7)


def test_metadata_yaml_has_every_version_9_key_and_matches_the_files(tmp_path):
    path = write_sample_bag(tmp_path / 'bag')
    doc = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert set(doc) == V9_KEYS and doc['version'] == 9
    assert doc['message_count'] == 551 and doc['relative_file_paths'] == ['bag_0.mcap']
    assert doc['files'][0]['message_count'] == 551
    assert doc['duration']['nanoseconds'] == 499 * 1_000_000
    js = next(t for t in doc['topics_with_message_count']
              if t['topic_metadata']['name'] == '/joint_states')
    assert js['topic_metadata']['offered_qos_profiles'][0]['reliability'] == 'best_effort'


@pytest.mark.parametrize('name,counts', [
    ('talker', {'/topic': 10, '/rosout': 10, '/parameter_events': 0}),
    ('wbag', {t * 3: n for t, n in zip('ABCDEFGH', (804, 742, 742, 753, 804, 772, 731, 726))}),
])
def test_bags_written_by_rosbag2_are_read_whole(name, counts):
    bag = Bag(FIXTURES / name)
    assert bag.info.version == 4 and bag.counts == counts
    got: dict[str, int] = {}
    times = []
    for msg in bag.messages():
        got[msg.topic] = got.get(msg.topic, 0) + 1
        times.append(msg.log_time_ns)
    assert got == {t: n for t, n in counts.items() if n}
    assert times == sorted(times)                  # one time order across the split files
    assert 'MSG: builtin_interfaces/Time' in bag.schema('rcl_interfaces/msg/Log') \
        if name == 'talker' else True


def test_integer_qos_of_old_bags_and_string_qos_of_version_9_read_the_same():
    ints = parse_profiles('- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n'
                          '  liveliness: 1\n')
    strings = parse_profiles(dump_profiles(ints))
    assert ints == strings and ints[0] == Qos(depth=10)
    with pytest.raises(BagError, match=r"reliability 'sometimes'.*'reliable'"):
        parse_profiles([{'reliability': 'sometimes'}])
    with pytest.raises(BagError, match='outside 0..4'):
        parse_profiles([{'reliability': 9}])


def test_unknown_type_names_the_search_path():
    with pytest.raises(BagError, match=r'no definition of nope_msgs/msg/Nothing.*share'):
        schema_text('nope_msgs/msg/Nothing')
    with pytest.raises(BagError, match='expected pkg/msg/Name'):
        schema_text('JointState')


def test_writer_refuses_a_non_empty_directory_and_reader_explains_a_missing_metadata(tmp_path):
    path = write_sample_bag(tmp_path / 'bag')
    with pytest.raises(BagError, match='exists and is not empty'):
        BagWriter(path)
    (path / 'metadata.yaml').unlink()
    with pytest.raises(BagError, match='biped bag reindex'):
        Bag(path)
    with pytest.raises(BagError, match=r"topics \['/nope'\] are not in"):
        list(Bag(path / 'bag_0.mcap').messages(['/nope']))


KILLED_WRITER = textwrap.dedent('''
    import os, signal, sys
    from pathlib import Path
    sys.path[:0] = {paths!r}
    from test_bags import joint_state
    from biped_bag.metadata import TopicInfo
    from biped_bag.writer import BagWriter
    bag = BagWriter(Path(sys.argv[1]), chunk_size_bytes=4096, flush_interval_ns=10_000_000)
    i = bag.add_topic(TopicInfo('/joint_states', 'sensor_msgs/msg/JointState'))
    for k in range(3000):
        bag.write(i, k * 1_000_000, joint_state(k), sequence=k + 1)
    os.kill(os.getpid(), signal.SIGKILL)
''')


def test_reindex_recovers_every_complete_chunk_after_sigkill(tmp_path):
    script = tmp_path / 'writer.py'
    script.write_text(KILLED_WRITER.format(paths=[str(Path(__file__).parent)]))
    path = tmp_path / 'killed'
    proc = subprocess.run([sys.executable, str(script), str(path)], capture_output=True)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert not (path / 'metadata.yaml').exists()
    with pytest.raises(BagError, match='reindex'):
        Bag(path)
    report = reindex(path)
    assert len(report) == 1 and not report[0].complete
    recovered = report[0].messages
    # chunks close every 10 ms of log time or 4 KiB: only the last one can be lost
    assert 2900 <= recovered < 3000
    bag = Bag(path)
    assert bag.counts == {'/joint_states': recovered}
    seqs = [m.sequence for m in bag.messages()]
    assert seqs == list(range(1, recovered + 1))
    assert (path / 'killed_0.mcap.torn').is_file()
    from rosbags.rosbag2 import Reader
    with Reader(path) as reader:
        assert sum(1 for _ in reader.messages()) == recovered
    # a complete bag is kept as it is
    good = write_sample_bag(tmp_path / 'good')
    before = (good / 'good_0.mcap').read_bytes()
    assert reindex(good)[0].complete and (good / 'good_0.mcap').read_bytes() == before
    assert read_metadata(good / 'metadata.yaml').message_count == 551


def test_sequence_counter_finds_gaps_and_late_starts():
    c = TopicCount()
    for s in (3, 4, 6, 7):
        c.add(s)
    assert (c.lost, c.missed_before_start) == (1, 2)
    whole = TopicCount()
    for s in range(1, 11):
        whole.add(s)
    shared = TopicCount(publishers=2)
    for s in (1, 1, 2):
        shared.add(s)
    verdict = totals({'/a': whole, '/b': shared})
    assert verdict['complete'] and verdict['unchecked_topics'] == ['/b']
    assert not totals({'/a': c})['complete']


def test_bag_info_cli_prints_counts_and_json(tmp_path):
    path = write_sample_bag(tmp_path / 'bag')
    out = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'bag', 'info', str(path),
                          '--json'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    assert {t['name']: t['count'] for t in info['topics']}['/joint_states'] == 500
    missing = subprocess.run([sys.executable, '-m', 'biped_cli.main', 'bag', 'info',
                              str(tmp_path / 'nope')], capture_output=True, text=True,
                             timeout=60)
    assert missing.returncode == 2 and 'no bag at' in missing.stderr


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_every_index_of_our_mcap_points_at_the_record_it_names(tmp_path, compression):
    """biped_bag.mcap_writer writes Message and MessageIndex records itself (the mcap library
    builds the others): check every chunk index, message index entry and the statistics
    against the decompressed chunks, for a file of several chunks with log times out of
    order inside a chunk."""
    import io
    import zlib

    import lz4.frame
    import zstandard
    from mcap.data_stream import ReadDataStream
    from mcap.reader import make_reader
    from mcap.records import Message, MessageIndex
    from mcap.stream_reader import StreamReader, breakup_chunk

    path = tmp_path / 'bag'
    times = []
    with BagWriter(path, chunk_size_bytes=2048, compression=compression) as bag:
        js = bag.add_topic(TopicInfo('/joint_states', 'sensor_msgs/msg/JointState', (SENSOR,)))
        chatter = bag.add_topic(TopicInfo('/chatter', 'std_msgs/msg/String', (RELIABLE,)))
        for k in range(300):
            t = k * 1_000_000 + (500_000 if k % 7 == 3 else 0) - (900_000 if k % 11 == 5 else 0)
            bag.write(js, t, joint_state(k), t + 5, sequence=k + 1)
            times.append(t)
            if k % 3 == 0:
                bag.write(chatter, t + 1, serialize_message(String(data=str(k))), t + 1, k)
                times.append(t + 1)
    blob = (path / 'bag_0.mcap').read_bytes()
    summary = make_reader(io.BytesIO(blob)).get_summary()
    stats = summary.statistics
    assert stats.message_count == len(times) == 400
    assert (stats.message_start_time, stats.message_end_time) == (min(times), max(times))
    assert stats.channel_message_counts == {1: 300, 2: 100}
    assert stats.chunk_count == len(summary.chunk_indexes) > 10
    decompress = {'zstd': lambda d, n: zstandard.ZstdDecompressor().decompress(d, n),
                  'lz4': lambda d, n: lz4.frame.decompress(d), '': lambda d, n: d}
    seen = 0
    for ci in summary.chunk_indexes:
        raw = blob[ci.chunk_start_offset:ci.chunk_start_offset + ci.chunk_length]
        chunk = next(iter(StreamReader(io.BytesIO(raw), skip_magic=True,
                                       emit_chunks=True).records))
        data = decompress[chunk.compression](chunk.data, chunk.uncompressed_size)
        assert zlib.crc32(data) == chunk.uncompressed_crc and len(data) == ci.uncompressed_size
        logs = [m.log_time for m in breakup_chunk(chunk, validate_crc=True)
                if isinstance(m, Message)]
        assert (ci.message_start_time, ci.message_end_time) == (min(logs), max(logs))
        for channel_id, offset in ci.message_index_offsets.items():
            assert blob[offset] == 0x07
            stream = ReadDataStream(io.BytesIO(blob[offset + 9:]))
            index = MessageIndex.read(stream)
            assert index.channel_id == channel_id
            for log_time, at in index.records:
                assert data[at] == 0x05
                msg = Message.read(ReadDataStream(io.BytesIO(data[at + 9:])),
                                   int.from_bytes(data[at + 1:at + 9], 'little'))
                assert (msg.channel_id, msg.log_time) == (channel_id, log_time)
                seen += 1
    assert seen == 400
    # and the readers that use those indexes give every message back, in log-time order
    ordered = [m.log_time for _, _, m in make_reader(io.BytesIO(blob)).iter_messages()]
    assert ordered == sorted(times)
