"""Split bags (``<dir>_0.mcap``, ``<dir>_1.mcap``, ... with one metadata.yaml, as rosbag2
writes them) and a full disk met by the writer: an event with the bag kept, not a crash."""
from __future__ import annotations

import errno

import pytest

from biped_bag.metadata import TopicInfo, read_metadata
from biped_bag.reader import Bag
from biped_bag.reindex import reindex
from biped_bag.writer import BagWriter
from biped_core.errors import BagError, DiskFullError

pytest.importorskip('rclpy', reason='ROS 2 Python (rclpy) is not installed')

from test_bags import SENSOR, joint_state  # noqa: E402

JS = TopicInfo('/joint_states', 'sensor_msgs/msg/JointState', (SENSOR,))


def write(bag: BagWriter, n: int, start: int = 0) -> None:
    i = bag.add_topic(JS) if start == 0 else 0
    for k in range(start, start + n):
        bag.write(i, k * 1_000_000, joint_state(k), sequence=k + 1)


@pytest.mark.parametrize('limit', [{'max_file_size_bytes': 6000},
                                   {'max_file_duration_ns': 300_000_000}])
def test_a_split_bag_is_one_bag_to_every_reader(tmp_path, limit):
    path = tmp_path / 'split'
    with BagWriter(path, chunk_size_bytes=2048, **limit) as bag:
        write(bag, 2000)
    files = sorted(p.name for p in path.glob('*.mcap'))
    assert len(files) >= 3 and 'split_0.mcap' in files and 'split_1.mcap' in files
    meta = read_metadata(path / 'metadata.yaml')
    assert sorted(meta.relative_file_paths) == files and meta.message_count == 2000
    assert sum(f.message_count for f in meta.files) == 2000
    seqs = [m.sequence for m in Bag(path).messages()]
    assert seqs == list(range(1, 2001))
    from rosbags.rosbag2 import Reader
    with Reader(path) as reader:
        assert [c.topic for c in reader.connections] == ['/joint_states']
        assert sum(1 for _ in reader.messages()) == 2000
    from mcap_ros2.reader import read_ros2_messages
    assert sum(1 for f in files for _ in read_ros2_messages(str(path / f))) == 2000
    if 'max_file_duration_ns' in limit:             # every file spans at most the limit
        assert all(f.duration_ns < 300_000_000 + 50_000_000 for f in meta.files)


def test_reindex_recovers_a_split_bag_whose_last_file_is_torn(tmp_path):
    path = tmp_path / 'split'
    bag = BagWriter(path, chunk_size_bytes=2048, max_file_size_bytes=6000)
    write(bag, 2000)
    last = bag.files[-1]
    bag.close()
    in_last = read_metadata(path / 'metadata.yaml').files[-1].message_count
    (path / 'metadata.yaml').unlink()
    last.write_bytes(last.read_bytes()[:200])                   # a power cut in the last file
    report = reindex(path)
    assert [r.complete for r in report] == [True] * (len(report) - 1) + [False]
    kept = [m.sequence for m in Bag(path).messages()]
    assert kept == list(range(1, 2001 - in_last)) and in_last > 0


def test_the_reserve_stops_the_writer_and_the_bag_still_closes(tmp_path, monkeypatch):
    """Free space down to ``min_free_bytes``: DiskFullError naming the path and the free
    space, every record before it on disk, and close() finishes the bag into the reserve.
    The disk is one only this bag writes to (1 MB less what the bag holds), so another
    process writing to the real one meanwhile cannot move the reserve (statvfs and a real
    full disk: test_recording.py's tmpfs test)."""
    import biped_bag.writer
    path = tmp_path / 'full'
    disk_bytes = 1_000_000
    monkeypatch.setattr(biped_bag.writer, 'free_bytes', lambda _: disk_bytes - sum(
        f.stat().st_size for f in path.glob('*') if f.is_file()))
    bag = BagWriter(path, chunk_size_bytes=2048, flush_interval_ns=10_000_000,
                    min_free_bytes=disk_bytes - 40_000)
    with pytest.raises(DiskFullError, match=r'bytes free.*reserve') as caught:
        write(bag, 100_000)
    assert str(path / 'full_0.mcap') in str(caught.value)
    bag.close()
    kept = [m.sequence for m in Bag(path).messages()]
    assert 100 < len(kept) < 100_000 and kept == list(range(1, len(kept) + 1))


def test_a_write_the_disk_refuses_is_cut_back_to_a_record_boundary(tmp_path, monkeypatch):
    """ENOSPC in the middle of a chunk's write (half of it on disk): the half is cut off,
    DiskFullError raised; the file is then recovered by reindex with every earlier chunk."""
    path = tmp_path / 'enospc'
    bag = BagWriter(path, chunk_size_bytes=2048, flush_interval_ns=10_000_000)
    write(bag, 500)
    raw = bag._file._file._raw
    real_write = raw.write

    def refuse(view):
        real_write(view[:len(view) // 2])
        raise OSError(errno.ENOSPC, 'No space left on device')
    monkeypatch.setattr(bag._file._file, '_raw', type('Raw', (), {
        'write': staticmethod(refuse), 'fileno': raw.fileno, 'close': raw.close})())
    with pytest.raises(DiskFullError, match='the disk is full'):
        write(bag, 500, start=500)
    size = (path / 'enospc_0.mcap').stat().st_size
    assert size == bag._file.size_bytes                         # no torn record left
    with pytest.raises(DiskFullError):                           # not even the summary fits
        bag.close()
    assert not (path / 'metadata.yaml').exists()
    with pytest.raises(BagError, match='reindex'):
        Bag(path)
    assert not reindex(path)[0].complete
    kept = [m.sequence for m in Bag(path).messages()]
    assert kept == list(range(1, len(kept) + 1)) and 400 < len(kept) <= 520
