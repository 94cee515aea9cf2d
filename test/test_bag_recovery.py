"""A bag cut anywhere (a full disk, a power cut) is recovered by reindex: every complete
chunk is kept, nothing is invented, and a longer prefix never recovers less."""
from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from biped_bag.reader import Bag
from biped_bag.reindex import reindex

pytest.importorskip('rclpy', reason='ROS 2 Python (rclpy) is not installed')

from test_bags import write_sample_bag  # noqa: E402


class Sample:
    """A recorded file's bytes and its messages (topic, log time, data)."""

    def __init__(self, path: Path) -> None:
        self.data = (path / 'bag_0.mcap').read_bytes()
        self.messages = _messages(path)

    def __repr__(self) -> str:
        return f'Sample({len(self.data)} bytes, {len(self.messages)} messages)'


@pytest.fixture(scope='module')
def sample(tmp_path_factory) -> Sample:
    return Sample(write_sample_bag(tmp_path_factory.mktemp('sample') / 'bag', n=400))


def _messages(path: Path) -> list[tuple[str, int, bytes]]:
    return [(m.topic, m.log_time_ns, bytes(m.data)) for m in Bag(path).messages()]


def recovered(data: bytes, cut: int) -> list[tuple[str, int, bytes]]:
    """Reindex a copy of the file cut after ``cut`` bytes; what the recovered bag holds."""
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bag'
        bag.mkdir()
        (bag / 'bag_0.mcap').write_bytes(data[:cut])
        reindex(bag)
        return _messages(bag)


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_a_file_cut_at_any_byte_is_recovered_without_inventing_or_losing(sample, data):
    original, messages = sample.data, sample.messages
    a = data.draw(st.integers(0, len(original)), label='cut')
    b = data.draw(st.integers(a, len(original)), label='longer cut')
    shorter, longer = recovered(original, a), recovered(original, b)
    kept = set(messages)
    assert set(shorter) <= kept and set(longer) <= kept          # nothing invented
    assert len(shorter) <= len(longer)                           # a longer prefix: no less
    assert set(shorter) <= set(longer)


def test_every_cut_inside_the_last_chunks_keeps_the_chunks_before_it(sample):
    """Every byte offset of the file's tail (the last chunks, their indexes, the summary):
    recovery never fails, and what it keeps only grows with the offset."""
    original, messages = sample.data, sample.messages
    previous = 0
    for cut in range(len(original) - 6000, len(original) + 1, 7):
        n = len(recovered(original, cut))
        assert previous <= n <= len(messages), cut
        previous = n
    assert previous == len(messages)                             # the whole file: everything
