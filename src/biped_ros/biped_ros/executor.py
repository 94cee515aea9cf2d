"""The nodes' executor: subscriptions taken straight from their queues, the rest by rclpy.

A message delivered through a wait set and ``take_message`` costs a fraction of one
delivered through rclpy's EventsExecutor, and between two nodes of one process Fast DDS
delivers synchronously (`bench/message_cost.py`, `bench/middleware_cost.py`; the figures in
docs/benchmarks.md). So :class:`TakeExecutor` drains each subscription's queue
of its nodes, calling the subscription's callback with the (raw) message, and waits on one
wait set of them when nothing has come. The services are served every ``service_period_s``:
the middleware counts each service's requests as they come (biped_native._rcl.RequestWatch,
its new-request callback), and only a service with one is taken from
(biped_ros.waitset.serve). An rcl wait set over them costs about 85 us even for one
(`bench/middleware_cost.py`), and a take attempt on each of the container's 49 services
every poll cost about 27 us a tick on the slower VM. The publishers' and subscriptions' QoS
event handlers are served every ``others_period_s`` through another wait set (EventWait); an
inner rclpy executor serves what is left
(timers, guard conditions, clients, other waitables), at that period too, where a node has
any (the stack's nodes have none): one poll of rclpy's executor builds a wait set of every
entity of every node and costs 0.5-0.9 ms of CPU for the container's four nodes here (AMD
EPYC VM, up to 7 ms), and ran one callback per poll; the services' own poll costs about a
fifth of it (`bench/middleware_cost.py`). One thread, no locks: a callback always runs to
its end before the next one starts.

A wait costs CPU even when something is ready, every sleep and wake-up of a thread costs
more, and one poll of the services costs most (rclpy walks every entity of every node;
`bench/middleware_cost.py`). A driver on the wall clock
therefore calls :meth:`spin_until`: it takes what has come, polls the services when the tick
leaves room for it, and sleeps once, to the deadline, instead of waking for every message.
"""
from __future__ import annotations

import time
from collections import deque
from typing import Callable

from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.service import Service
from rclpy.subscription import Subscription

from rclpy.event_handler import EventHandler

from .sources import rcl_module
from .waitset import EventWait, SubscriptionWait, serve

SERVICE_PERIOD_S = 0.01     # the services' requests (the emergency stop's among them)
OTHERS_PERIOD_S = 1.0       # QoS events (incompatible QoS, type); timers, guard conditions
SERVICE_POLL_S = 0.0006     # spin_until polls the services when this much time is left ...
SERVICE_OVERDUE_S = 0.1     # ... or, whatever is left, once they wait this long
LATER_S = 0.0006            # a deferred call (TakeExecutor.later) runs when this much is left


def request_watch():
    """biped_native._rcl.RequestWatch, or ConfigError saying how to build it."""
    from biped_core.errors import ConfigError
    watch = getattr(rcl_module(), 'RequestWatch', None)
    if watch is None:
        raise ConfigError('the installed biped_native._rcl has no RequestWatch (built from '
                          'older sources); run `make setup` to rebuild it')
    return watch()


class _Others(SingleThreadedExecutor):
    """rclpy's executor for what is neither a subscription, a service nor a QoS event
    (timers, guard conditions, clients, other waitables): the subscriptions are
    TakeExecutor's alone (a state stream's message taken here would bypass its source check,
    biped_ros.sources), and so are the services and the events (their own wait sets)."""

    def can_execute(self, entity) -> bool:
        return not isinstance(entity, (Subscription, Service, EventHandler)) and \
            super().can_execute(entity)


class TakeExecutor:
    def __init__(self, context: Context | None = None,
                 service_period_s: float = SERVICE_PERIOD_S,
                 others_period_s: float = OTHERS_PERIOD_S) -> None:
        from rclpy.utilities import get_default_context
        self._context = context or get_default_context()
        self._nodes: list[Node] = []
        self._subs: list = []
        self._plan: list = []           # (subscription, state stream) of the others
        self._wait = SubscriptionWait(self._context)
        self._service_list: list[Service] = []       # in the order the watch has them
        self._requests = request_watch()              # which services have a request
        self._event_list: list[EventHandler] = []
        self._event_wait = EventWait(self._context)
        self._rclpy_needed = False      # timers, guard conditions, clients, other waitables
        self._others = _Others(context=self._context)
        self._service_period_s = service_period_s
        self._others_period_s = others_period_s
        self._next_service_poll = 0.0
        self._next_others_poll = 0.0
        self._taker = None              # biped_native._rcl's take, for state streams
        self._streams = None            # the compiled streams in one loop (_rcl.StreamSet)
        self._stream_owners: list = []  # (NativeInputs, its input) by the set's index
        self._groups: list = []         # the NativeInputs by the set's group
        self._empty = None              # _rcl.STREAM_EMPTY
        self._later: deque[tuple[float, Callable[[], None]]] = deque()

    def add_node(self, node: Node) -> bool:
        """Spin ``node``; its ``biped_later`` is :meth:`later` (biped_ros.diagnostics)."""
        node.biped_later = self.later
        destroy = node.destroy_subscription

        def destroy_subscription(subscription, _destroy=destroy) -> bool:
            self._subs = []              # the compiled set holds its rcl subscription:
            self._streams = None         # listed again before the next drain
            return _destroy(subscription)
        node.destroy_subscription = destroy_subscription
        self._nodes.append(node)
        self._others.add_node(node)
        self._refresh()
        return True

    def _refresh(self) -> None:
        """Every subscription and service of the nodes (the recorder and others add them as
        they go)."""
        self._service_list = [s for node in self._nodes for s in node.services]
        self._requests.watch([s.handle.pointer for s in self._service_list])
        waitables = [w for node in self._nodes for w in node.waitables]
        self._event_list = [w for w in waitables if isinstance(w, EventHandler)]
        self._rclpy_needed = len(self._event_list) < len(waitables) or any(
            any(True for _ in node.timers) or any(True for _ in node.guards)
            or any(True for _ in node.clients) for node in self._nodes)
        subs = [s for node in self._nodes for s in node.subscriptions]
        if self._streams is None or [id(s) for s in subs] != [id(s) for s in self._subs]:
            self._subs = subs
            self._plan = []
            native = []
            for sub in subs:
                stream = getattr(sub, 'biped_stream', None)
                if stream is not None:
                    native.append((sub, stream))
                else:
                    self._plan.append((sub, getattr(sub, 'biped_sources', None)))
            if self._taker is None and any(p[1] is not None for p in self._plan):
                from .sources import taker
                self._taker = taker()
            self._compile_streams(native)

    def _compile_streams(self, native: list) -> None:
        """The compiled message paths' streams (biped_ros.synced.NativeInputs) in one
        compiled loop, in the nodes' order."""
        self._stream_owners, self._groups = [], []
        if not native:
            self._streams = ()
            return
        from .sources import rcl_module
        rcl = rcl_module()
        self._empty, streams = rcl.STREAM_EMPTY, rcl.StreamSet()
        for sub, (inputs, k) in native:
            if inputs not in self._groups:
                self._groups.append(inputs)
            streams.add(inputs.stream(k), sub.handle.pointer, self._groups.index(inputs))
            self._stream_owners.append((inputs, k))
        self._streams = streams

    def drain(self) -> int:
        """Take every queued message of every subscription and run its callback. A state
        stream (biped_ros.sources) is taken with the publisher it came from, and only its
        source's messages reach the callback; the streams into compiled message paths are
        drained first, all in one compiled loop (biped_native._rcl.StreamSet) that returns
        here only for an event (biped_ros.synced.NativeInputs.on_event)."""
        taken = 0
        if self._streams is None:
            self._refresh()
        if self._streams:
            streams, owners, empty = self._streams, self._stream_owners, self._empty
            while (event := streams.drain()) != empty:
                inputs, k = owners[streams.index]
                inputs.on_event(k, event)
                if self._streams is not streams:        # a subscription was destroyed
                    return taken + 1
            if took := streams.took:
                for group, inputs in enumerate(self._groups):
                    if took >> group & 1:
                        inputs.after_take()
                        taken += 1
        for sub, streams in self._plan:
            callback = sub.callback
            if streams is not None:
                sources, topic = streams
                take, pointer = self._taker.take, sub.handle.pointer
                while (got := take(pointer)) is not None:
                    if sources.accept(topic, got[1]):
                        callback(got[0])
                    taken += 1
                continue
            handle, msg_type, raw = sub.handle, sub.msg_type, sub.raw
            while (got := handle.take_message(msg_type, raw)) is not None:
                callback(got[0])
                taken += 1
        return taken

    def later(self, call: Callable[[], None]) -> None:
        """Run ``call`` in a tick's slack: the periodic work of a node that is not its tick
        (its statistics, a progress line with a graph query: 0.2-0.4 ms each here) out of
        the time between a state and its command. :meth:`spin_until` runs one a tick when
        LATER_S are left before the deadline, or whatever is left once it waited
        SERVICE_OVERDUE_S; :meth:`spin_once` at once."""
        self._later.append((time.monotonic(), call))

    def _run_later(self, deadline_s: float | None) -> None:
        if not self._later:
            return
        queued, call = self._later[0]
        if deadline_s is None or deadline_s - time.perf_counter() > LATER_S or \
                time.monotonic() - queued > SERVICE_OVERDUE_S:
            self._later.popleft()
            call()

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Run what is ready; if nothing is, wait up to ``timeout_sec`` for a message (the
        parameter services are served at least every ``service_period_s``)."""
        if not self._context.ok():          # SIGINT/SIGTERM: rclpy shut the context down
            raise ExternalShutdownException()
        now = time.monotonic()
        if now >= self._next_service_poll:
            self._serve(now)
        while self._later:
            self._run_later(None)
        if self.drain() or not self._subs:
            if not self._subs and timeout_sec:
                time.sleep(min(timeout_sec, self._service_period_s))
            return
        wait_s = self._service_period_s if timeout_sec is None else \
            min(max(timeout_sec, 0.0), max(self._next_service_poll - now, 0.0))
        self._wait.wait(self._subs, wait_s)
        self.drain()

    def spin_until(self, deadline_s: float) -> None:
        """Take what has come, serve the services if they are due and the tick has room
        for it, sleep to ``deadline_s`` (time.perf_counter) and take what came meanwhile:
        one wake-up per tick."""
        if not self._context.ok():
            raise ExternalShutdownException()
        self.drain()
        now = time.monotonic()
        due = now - self._next_service_poll
        if due >= 0.0 and (deadline_s - time.perf_counter() > SERVICE_POLL_S
                           or due > SERVICE_OVERDUE_S):
            self._serve(now)
            self.drain()
        if self._later:
            self._run_later(deadline_s)
            self.drain()
        left = deadline_s - time.perf_counter()
        if left > 0.0:
            time.sleep(left)
        self.drain()

    def _serve(self, now: float) -> None:
        """Answer every pending service request; every ``others_period_s`` the QoS events,
        and one callback of the rest where there is a rest (rclpy's executor: one a poll).
        The nodes' entities are listed again after a request was served (a lifecycle
        transition subscribes and publishes) and every ``others_period_s``: listing them
        walks every entity of every node, a poll's largest part when done at each."""
        served = False
        services = self._service_list
        for index in self._requests.pending():
            while serve(services[index]):
                served = True
        if served:
            self._refresh()
        self._next_service_poll = now + self._service_period_s
        if now >= self._next_others_poll:
            self._refresh()
            self._event_wait.serve(self._event_list)
            if self._rclpy_needed:
                self._others.spin_once(timeout_sec=0.0)
            self._next_others_poll = now + self._others_period_s

    def shutdown(self) -> None:
        self._others.shutdown()
