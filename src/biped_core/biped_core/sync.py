"""The one stamp synchronizer of the nodes: messages of several streams matched by stamp.

A node receives the parts of one tick on separate topics (the controller /joint_states and
/odom, the planner those and both foot contacts) and may receive them in any order. A
:class:`StampSync` collects them by stamp and hands out *frames*: every required stream at
one stamp, plus optionally a *partner* matched by rule (the controller's plan). Two timing
policies, the only difference between lock-step and real time in the nodes:

- LOCKSTEP: every complete stamp, oldest first (nothing is skipped: deterministic). The
  partner is the one stamped with the previous frame (the first frame: its own stamp), the
  previous-plan rule of biped_core.stack; a frame waits for it until it comes, or until a
  later partner shows that it never will (the frame then goes out without one).
- REALTIME: only the newest complete stamp (an older one would give a stale command; the
  backlog is dropped); the partner is the newest at or before the frame's stamp, waited for
  only until the first one has come (a controller starts commanding once it has a plan).

A stream item older than the last frame is stale and dropped (counted in ``stale``). Pure:
no clock, no ROS; the nodes put decoded messages in and act on the frames.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any, Sequence

from .errors import ConfigError

MAX_PENDING_STAMPS = 1000    # incomplete stamps kept at most (a stream that stopped)


class TimingPolicy(Enum):
    LOCKSTEP = 'lockstep'
    REALTIME = 'realtime'


@dataclass(slots=True)
class Frame:
    stamp_ns: int
    items: dict[str, Any]            # one item per required stream
    partner: Any | None = None       # the matched partner item; None: none (yet, or lost)


class StampSync:
    def __init__(self, policy: TimingPolicy, streams: Sequence[str],
                 partner: str | None = None) -> None:
        if not streams or len(set(streams)) != len(streams) or partner in streams:
            raise ConfigError(f'a stamp synchronizer needs distinct streams and a partner '
                              f'that is not one of them, got {list(streams)} and {partner!r}')
        self.policy = policy
        self._streams = tuple(streams)
        self._partner_name = partner
        self._pending: dict[int, dict[str, Any]] = {}
        self._complete: list[int] = []           # stamps with every stream, arrival order
        self._partners: dict[int, Any] = {}
        self.last_stamp_ns: int | None = None
        self.stale = 0

    def put(self, stream: str, stamp_ns: int, item: Any) -> bool:
        """Add one decoded message; False (and counted) if it is stale."""
        if stream == self._partner_name:
            self._partners[stamp_ns] = item
            return True
        if stream not in self._streams:
            raise ConfigError(f'unknown stream {stream!r}; streams: {list(self._streams)}')
        if self.last_stamp_ns is not None and stamp_ns <= self.last_stamp_ns:
            self.stale += 1
            return False
        items = self._pending.setdefault(stamp_ns, {})
        complete = len(items) == len(self._streams)
        items[stream] = item
        if not complete and len(items) == len(self._streams):
            self._complete.append(stamp_ns)
        if len(self._pending) > MAX_PENDING_STAMPS:
            oldest = min(self._pending)
            del self._pending[oldest]
            if oldest in self._complete:
                self._complete.remove(oldest)
        return True

    def next_frame(self) -> Frame | None:
        """The next frame to act on, consumed; None if there is none yet."""
        complete = self._complete
        if not complete:
            return None
        lockstep = self.policy is TimingPolicy.LOCKSTEP
        stamp = min(complete) if lockstep else max(complete)
        partner = None
        if self._partner_name is not None:
            ready, partner = self._match_partner(stamp)
            if not ready:
                return None
        frame = Frame(stamp, self._pending.pop(stamp), partner)
        self._consume(stamp)
        return frame

    def waiting_for(self) -> tuple[int, list[str]] | None:
        """What the oldest held stamp waits for: (stamp, the missing streams, or the
        partner), or None when nothing is held."""
        if self._complete:
            return min(self._complete), [self._partner_name or '']
        if not self._pending:
            return None
        stamp = min(self._pending)
        return stamp, [s for s in self._streams if s not in self._pending[stamp]]

    def discard_before(self, stamp_ns: int) -> None:
        """Forget everything stamped before ``stamp_ns``: for the node that owns the clock
        (the driver), whose tick has moved on; an answer to an earlier tick is stale."""
        floor = stamp_ns - 1
        if self.last_stamp_ns is None or floor > self.last_stamp_ns:
            self._consume(floor)

    def _match_partner(self, stamp: int) -> tuple[bool, Any | None]:
        """(whether the frame may go now, its partner or None)."""
        partners = self._partners
        if self.policy is TimingPolicy.LOCKSTEP:
            wanted = stamp if self.last_stamp_ns is None else self.last_stamp_ns
            if wanted in partners:
                return True, partners[wanted]
            return any(s > wanted for s in partners), None     # lost, or still to come
        usable = [s for s in partners if s <= stamp]
        if usable:
            return True, partners[max(usable)]
        return self.last_stamp_ns is not None or bool(partners), None

    def _consume(self, stamp: int) -> None:
        """Forget every stream item up to ``stamp`` and every partner older than it except
        the newest (its age tells a silent partner, e.g. a planner that died)."""
        self.last_stamp_ns = stamp
        for s in [s for s in self._pending if s <= stamp]:
            del self._pending[s]
        self._complete = [s for s in self._complete if s > stamp]
        newest = max(self._partners, default=None)
        for s in [s for s in self._partners if s < stamp and s != newest]:
            del self._partners[s]
