"""QoS profiles as rosbag2 stores them.

Metadata version 9 writes policies as strings (``reliable``, ``keep_last``); version <= 8
wrote integers (rmw enum values). Readers must accept both; this writer writes version 9
only: strings in ``metadata.yaml`` (a list) and in the MCAP channel metadata
``offered_qos_profiles`` (the same list as a YAML string).
"""
from __future__ import annotations

from dataclasses import dataclass

import yaml

from biped_core.errors import BagError

HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'deprecated', 'manual_by_topic', 'unknown',
              'best_available')


@dataclass(frozen=True)
class Qos:
    history: str = 'keep_last'
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline_ns: int = 0          # 0: not set (the rmw default)
    lifespan_ns: int = 0
    liveliness: str = 'automatic'
    liveliness_lease_duration_ns: int = 0
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for value, allowed, what in ((self.history, HISTORY, 'history'),
                                     (self.reliability, RELIABILITY, 'reliability'),
                                     (self.durability, DURABILITY, 'durability'),
                                     (self.liveliness, LIVELINESS, 'liveliness')):
            if value not in allowed:
                raise BagError(f'QoS {what} {value!r} is not one of {allowed}')

    def to_dict(self) -> dict:
        def duration(ns: int) -> dict[str, int]:
            return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}
        return {'history': self.history, 'depth': self.depth,
                'reliability': self.reliability, 'durability': self.durability,
                'deadline': duration(self.deadline_ns), 'lifespan': duration(self.lifespan_ns),
                'liveliness': self.liveliness,
                'liveliness_lease_duration': duration(self.liveliness_lease_duration_ns),
                'avoid_ros_namespace_conventions': self.avoid_ros_namespace_conventions}


def _policy(value: object, names: tuple[str, ...], what: str) -> str:
    if isinstance(value, bool):
        raise BagError(f'QoS {what}: {value!r} is neither a name nor an rmw enum value')
    if isinstance(value, int):
        if not 0 <= value < len(names):
            raise BagError(f'QoS {what} value {value} is outside 0..{len(names) - 1}')
        return names[value]
    if isinstance(value, str) and value.lower() in names:
        return value.lower()
    raise BagError(f'QoS {what} {value!r} is not one of {names} (or their rmw enum values)')


def _ns(d: object) -> int:
    if not isinstance(d, dict):
        return 0
    return int(d.get('sec', 0)) * 1_000_000_000 + int(d.get('nsec', 0))


def from_dict(item: dict) -> Qos:
    """One profile of either metadata version (integers <= 8, strings 9)."""
    return Qos(history=_policy(item.get('history', 1), HISTORY, 'history'),
               depth=int(item.get('depth', 0)),
               reliability=_policy(item.get('reliability', 1), RELIABILITY, 'reliability'),
               durability=_policy(item.get('durability', 2), DURABILITY, 'durability'),
               deadline_ns=_ns(item.get('deadline')), lifespan_ns=_ns(item.get('lifespan')),
               liveliness=_policy(item.get('liveliness', 1), LIVELINESS, 'liveliness'),
               liveliness_lease_duration_ns=_ns(item.get('liveliness_lease_duration')),
               avoid_ros_namespace_conventions=bool(
                   item.get('avoid_ros_namespace_conventions', False)))


def parse_profiles(value: object) -> tuple[Qos, ...]:
    """``offered_qos_profiles`` as found in a bag: a YAML string (channel metadata, and
    metadata.yaml <= 8), a list (metadata.yaml 9), or empty (default QoS)."""
    if value in (None, ''):
        return ()
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise BagError(f'offered_qos_profiles is not YAML: {exc}') from None
    if not isinstance(value, list):
        raise BagError(f'offered_qos_profiles must be a list of profiles, got {value!r}')
    return tuple(from_dict(item) for item in value)


def dump_profiles(profiles: tuple[Qos, ...]) -> str:
    """The channel-metadata string (version 9 strings); '' for no profile."""
    if not profiles:
        return ''
    return yaml.safe_dump([p.to_dict() for p in profiles], sort_keys=False).strip()
