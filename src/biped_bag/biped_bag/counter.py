"""Did the recorder get everything? Per topic, compare what arrived with the publisher's
sequence numbers (DDS numbers each writer's samples 1, 2, 3, ...).

With one publisher on a topic, ``lost = last - first + 1 - received`` counts samples sent
while the recorder was subscribed but never received, and ``first - 1`` counts samples sent
before it was subscribed. With several publishers the numbers interleave (the message info
rclpy gives carries no publisher id), so only the count is reported.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass
class TopicCount:
    received: int = 0
    first_sequence: int | None = None
    last_sequence: int | None = None
    out_of_order: int = 0
    publishers: int = 1

    def add(self, sequence: int | None) -> None:
        self.received += 1
        if sequence is None or sequence <= 0:
            return
        if self.first_sequence is None:
            self.first_sequence = self.last_sequence = sequence
            return
        if sequence <= self.last_sequence:
            self.out_of_order += 1
        else:
            self.last_sequence = sequence

    @property
    def checked(self) -> bool:
        return self.publishers == 1 and self.first_sequence is not None \
            and self.out_of_order == 0

    @property
    def lost(self) -> int | None:
        """Samples sent while subscribed that never arrived (None: cannot tell)."""
        if not self.checked:
            return None
        return self.last_sequence - self.first_sequence + 1 - self.received

    @property
    def missed_before_start(self) -> int | None:
        return self.first_sequence - 1 if self.checked else None

    def summary(self) -> dict:
        return {**asdict(self), 'lost': self.lost, 'missed_before_start':
                self.missed_before_start}


def totals(counts: dict[str, TopicCount]) -> dict:
    """Whole-bag verdict: ``complete`` when every checked topic lost nothing and missed
    nothing before the recorder subscribed."""
    checked = {t: c for t, c in counts.items() if c.checked}
    lost = sum(c.lost for c in checked.values())
    missed = sum(c.missed_before_start for c in checked.values())
    return {'received': sum(c.received for c in counts.values()), 'lost': lost,
            'missed_before_start': missed, 'checked_topics': sorted(checked),
            'unchecked_topics': sorted(set(counts) - set(checked)),
            'complete': lost == 0 and missed == 0}
