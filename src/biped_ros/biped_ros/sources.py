"""One source per state stream (docs/safety.md): each input topic of the estimator, the
controller and the planner is taken from one publisher endpoint.

Two robots' streams on one topic (a second walk, a bag replayed into a live domain, a
forgotten driver) fused into one state make the robot fall. rmw gives every message the GID
of the endpoint that published it; rclpy's take keeps it to itself, so the executor takes
these inputs through biped_native._rcl, and :class:`StreamSources` keeps, per topic, the
endpoint the first message came from. A message of another endpoint is dropped; each such
endpoint is reported once, naming its node (an ERROR in the log and on /diagnostics).

Not security (SROS2 is): it stops an accidental second source, not a determined one.
"""
from __future__ import annotations

import time
from typing import Callable

from rclpy.node import Node

try:
    from biped_native import _rcl
except ImportError as exc:          # not built: reported when asked for
    _rcl, _IMPORT_ERROR = None, exc
else:
    _IMPORT_ERROR = None


def rcl_module():
    """biped_native._rcl (the compiled take), or ConfigError saying how to build it."""
    from biped_core.errors import ConfigError
    if _rcl is None:
        raise ConfigError(f'telling the publishers of a stream apart needs biped_native._rcl, '
                          f'which is not installed ({_IMPORT_ERROR}); run `make setup`')
    return _rcl


def taker():
    """The compiled take (biped_native._rcl.Taker)."""
    return rcl_module().Taker()


NAME_WAIT_S = 2.0      # a new endpoint's node name arrives after the endpoint itself
NAME_RETRY_S = 0.1


class StreamSources:
    """Per topic, the endpoint its messages are taken from (the first that sent one)."""

    def __init__(self, node: Node, on_foreign: Callable[[str], None]) -> None:
        self._node = node
        self._on_foreign = on_foreign
        self._source: dict[str, bytes] = {}
        self._reported: set[bytes] = set()
        self._pending: dict[bytes, tuple[float, float]] = {}   # first seen, last asked
        self.dropped: dict[str, int] = {}          # topic -> messages of other endpoints

    def accept(self, topic: str, gid: bytes) -> bool:
        source = self._source.setdefault(topic, gid)
        if gid == source:
            return True
        self.dropped[topic] = self.dropped.get(topic, 0) + 1
        if gid not in self._reported:
            self._report(topic, gid, source)
        return False

    def _report(self, topic: str, gid: bytes, source: bytes) -> None:
        """Once per endpoint, naming its node: the graph names an endpoint's node a moment
        after the endpoint itself, so the report waits for the name (NAME_WAIT_S at most)."""
        now = time.monotonic()
        first, asked = self._pending.get(gid, (now, 0.0))
        if now - asked < NAME_RETRY_S:
            return
        name = self.name_of(topic, gid)
        if name is None and now - first < NAME_WAIT_S:
            self._pending[gid] = (first, now)
            return
        self._pending.pop(gid, None)
        self._reported.add(gid)
        self._on_foreign(f'a second publisher of {topic}: '
                         f'{name or f"an endpoint of a node not named in the graph ({gid.hex()})"}'
                         f' (its messages are not used; {topic} is taken from '
                         f'{self.name_of(topic, source) or "the first publisher"} only)')

    def name_of(self, topic: str, gid: bytes) -> str | None:
        """The node of endpoint ``gid`` on ``topic``, from the graph (None: not known yet)."""
        for info in self._node.get_publishers_info_by_topic(topic):
            if bytes(info.endpoint_gid)[:len(gid)] == gid:
                if info.node_name == '_NODE_NAME_UNKNOWN_':
                    return None
                return f'node {info.node_namespace.rstrip("/")}/{info.node_name}'
        return None


def attach(subscription, sources: StreamSources, topic: str) -> None:
    """Mark ``subscription`` as one of ``sources``' streams: biped_ros.executor takes it with
    the compiled take and gives its callback only the source's messages."""
    subscription.biped_sources = (sources, topic)
