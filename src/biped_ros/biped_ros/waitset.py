"""rcl wait sets over one kind of entity, for the loops that serve them themselves
(biped_ros.executor, the recorder): a node's subscriptions, its services, its QoS events.
rclpy's public wait is its executors'; a wait set of one kind alone is rclpy's private
``rclpy.impl`` API, used here and nowhere else."""
from __future__ import annotations

from typing import Sequence

from rclpy.context import Context
from rclpy.event_handler import EventHandler
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.exceptions import InvalidHandle
from rclpy.service import Service
from rclpy.subscription import Subscription


class _OneKindWait:
    """An rcl wait set of one kind of entity (its place in rclpy's WaitSet arguments:
    subscriptions, guard conditions, timers, clients, services, events), made again only
    when their number changes, cleared for each use."""

    KIND = 0

    def __init__(self, context: Context) -> None:
        self._context = context
        self._wait_set = None
        self._size = -1

    def _cleared(self, count: int):
        if count != self._size:
            sizes = [0] * 6
            sizes[self.KIND] = count
            self._wait_set = _rclpy.WaitSet(*sizes, self._context.handle)
            self._size = count
        self._wait_set.clear_entities()
        return self._wait_set


class SubscriptionWait(_OneKindWait):
    """Wait until one of ``subscriptions`` has a message, or the timeout. The wait set is
    made again only when the number of subscriptions changes."""

    KIND = 0

    def wait(self, subscriptions: Sequence[Subscription], timeout_s: float) -> None:
        wait_set = self._cleared(len(subscriptions))
        for subscription in subscriptions:
            wait_set.add_subscription(subscription.handle)
        wait_set.wait(round(timeout_s * 1e9))


class ServiceWait(_OneKindWait):
    """Which of ``services`` have a request, without waiting: one rcl wait set over them
    alone. rclpy's executor builds a wait set of every entity of every node (the QoS event
    handlers of each publisher and subscription among them) for each poll and runs one
    callback per poll: 0.5-0.9 ms of CPU here (AMD EPYC VM) for the four nodes of the
    container, this about a fifth of it for their 44 services (``bench/middleware_cost.py``
    measures both)."""

    KIND = 4

    def ready(self, services: Sequence[Service]) -> list[Service]:
        if not services:
            return []
        wait_set = self._cleared(len(services))
        for service in services:
            wait_set.add_service(service.handle)
        wait_set.wait(0)
        pointers = wait_set.get_ready_entities('service')
        if not pointers:
            return []
        return [s for s in services if s.handle.pointer in pointers]


def serve(service: Service) -> bool:
    """Answer one request of ``service`` (as rclpy's executor does, for a callback that
    returns the response); False when it had none (or was destroyed meanwhile)."""
    try:
        with service.handle:
            request, header = service.handle.service_take_request(service.srv_type.Request)
    except InvalidHandle:
        return False
    if header is None:
        return False
    response = service.callback(request, service.srv_type.Response())
    service.send_response(response, header)
    return True


class EventWait(_OneKindWait):
    """The QoS event handlers of publishers and subscriptions (incompatible QoS, a type
    mismatch, ...: rclpy.event_handler.EventHandler) served through one rcl wait set of
    their events, without rclpy's executor: each ready event taken and its callback run."""

    KIND = 5

    def serve(self, handlers: Sequence[EventHandler]) -> int:
        if not handlers:
            return 0
        wait_set = self._cleared(len(handlers))
        for handler in handlers:
            handler.add_to_wait_set(wait_set)
        wait_set.wait(0)
        served = 0
        for handler in handlers:
            if handler.is_ready(wait_set):
                data = handler.take_data()
                if data:
                    run_to_end(handler.execute(data))
                    served += 1
        return served


def run_to_end(coroutine) -> None:
    """Run a coroutine that awaits nothing that is not done at once (an event handler's
    ``execute`` around a plain callback) to its end."""
    try:
        coroutine.send(None)
    except StopIteration:
        return
    coroutine.close()
    raise RuntimeError('an event callback awaited; the take executor runs plain callbacks')
