"""One stack per ROS domain. Two stacks in one domain drive each other's robots (each bridge
would also see the other's controller, each controller the other's states), so a run claims
its domain before it starts anything:

1. **On this computer, atomically**: a lock per domain id (``flock`` on
   ``<tmp>/biped-domains/<id>.lock``), held until the run exits; the kernel drops it with
   the process, so a crash releases it. The file names the holder (pid, command), for the
   message that refuses a second run. (ROS's domain_coordinator binds a port per domain for
   the same purpose; a port cannot say who holds it.)
2. **Stacks it cannot lock out** (on other hosts, or started with ``ros2 run``): a discovery
   probe. A run tags its own nodes with an enclave of its own
   (``--ros-args --enclave /biped_<token>``, a name in the graph when DDS security is off),
   so the probe can listen while the run's nodes start and tell them from another stack's
   (:class:`Probe`). It listens at least LISTEN_S, and until it has seen one of the run's
   own nodes and OWN_GRACE_S more (at most OWN_NODES_S): a fixed time alone missed a node on
   a loaded 2-core machine, where the run's starting processes take the CPU discovery needs.
   Seeing its own nodes shows discovery at work on this host; it does not prove that every
   other node was seen (another host's come over the network), so the grace. With security
   on, enclaves are the user's, and the probe listens LISTEN_S first.

With ``ROS_DOMAIN_ID`` set, a claimed or busy domain refuses the run, naming it and the other
run; without it, domain 0 is tried first (where ROS tools look by default), then free ones,
and the run says which it took.
"""
from __future__ import annotations

import fcntl
import json
import os
import random
import secrets
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from biped_core.errors import BipedError

from .shm_ports import remove_stale_ports

STACK_NODES = frozenset({'sim_bridge', 'state_estimator', 'wbos_controller',
                         'foot_placement_planner', 'recorder', 'container', 'driver_template',
                         'conformance_kit', 'ros2_control_adapter', 'player', 'robot_tf'})
LISTEN_S = 2.5                 # discovery on this host: 0.1-2 s (a loaded machine)
OWN_NODES_S = 60.0             # the run's own nodes not seen by then: discovery is broken
OWN_GRACE_S = 1.0              # listened after the first of them (their data came first)
POLL_S = 0.1
DOMAINS = range(1, 102)        # the domain ids whose ports do not collide (docs/ros.md)
LOCK_DIR = Path(tempfile.gettempdir()) / 'biped-domains'


def security_enabled(env: dict[str, str]) -> bool:
    return env.get('ROS_SECURITY_ENABLE', '').lower() == 'true'


@dataclass
class DomainLock:
    """This process's claim of a domain on this computer (released at exit, or by
    :meth:`release`)."""

    domain: int
    fd: int

    def release(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)           # closing drops the flock
            self.fd = -1


def lock_domain(domain: int, what: str) -> DomainLock | str:
    """The lock of ``domain``, or who holds it (a description) when another process does."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    try:
        os.chmod(LOCK_DIR, 0o1777)      # one directory for every user of this computer
    except OSError:
        pass
    path = LOCK_DIR / f'{domain}.lock'
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = holder_of(fd)
        os.close(fd)
        return holder
    os.ftruncate(fd, 0)
    os.pwrite(fd, json.dumps({'pid': os.getpid(), 'command': what,
                              'since': time.strftime('%Y-%m-%d %H:%M:%S')}).encode(), 0)
    return DomainLock(domain, fd)


def holder_of(fd: int) -> str:
    try:
        info = json.loads(os.pread(fd, 4096, 0) or b'{}')
        return f"pid {info['pid']}: {info['command']} (since {info['since']})"
    except (OSError, ValueError, KeyError):
        return 'a process that did not say which'


def stack_nodes_in(domain: int, listen_s: float = LISTEN_S, ignore_enclave: str = '',
                   stop: threading.Event | None = None) -> list[str]:
    """The biped nodes running in ``domain`` (as seen from this host), but those of the
    enclave ``ignore_enclave`` (this run's own). With an enclave, it listens until it has
    also seen one of that enclave's nodes and OWN_GRACE_S after that (BipedError when none
    is seen in OWN_NODES_S)."""
    import rclpy
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        node = rclpy.create_node('biped_walk_domain_probe', context=context,
                                 start_parameter_services=False)
        start = time.monotonic()
        found: set[str] = set()
        own_at = None if ignore_enclave else start      # when an own node was first seen
        while not found and not (stop and stop.is_set()):
            now = time.monotonic()
            if own_at is not None and now - start >= listen_s and now - own_at >= OWN_GRACE_S:
                break
            if own_at is None and now - start >= OWN_NODES_S:
                raise BipedError(f'none of this run\'s own nodes (enclave {ignore_enclave}) '
                                 f'appeared in ROS domain {domain} in {OWN_NODES_S:.0f} s: '
                                 'discovery on this host is not working (docs/ros.md, '
                                 '"Discovery")')
            time.sleep(POLL_S)
            for name, _, enclave in node.get_node_names_and_namespaces_with_enclaves():
                if ignore_enclave and enclave == ignore_enclave:
                    if own_at is None:
                        own_at = time.monotonic()
                elif name in STACK_NODES:
                    found.add(name)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return sorted(found)


@dataclass
class Probe:
    """The discovery probe of a claimed domain, listening in a thread while the run's own
    nodes (tagged with ``enclave``) start; :meth:`result` is the other stacks' nodes."""

    domain: int
    enclave: str
    _found: list[str] = field(default_factory=list)
    _error: BaseException | None = None
    _stop: threading.Event = field(default_factory=threading.Event)

    def __post_init__(self) -> None:
        self._thread = threading.Thread(target=self._listen, name='domain_probe', daemon=True)
        self._thread.start()

    def _listen(self) -> None:
        try:
            self._found = stack_nodes_in(self.domain, ignore_enclave=self.enclave,
                                         stop=self._stop)
        except BaseException as exc:                # reported by result(), in the run
            self._error = exc

    def result(self, given_up: Callable[[], bool] = lambda: False) -> list[str] | None:
        """The other stacks' nodes; None when ``given_up()`` turned true while it listened
        and it had found none (one of the run's processes exited: the run reports that, not
        the probe)."""
        while self._thread.is_alive():
            self._thread.join(POLL_S)
            if self._thread.is_alive() and given_up():
                self._stop.set()
                self._thread.join()
                return self._found or None          # a stack found meanwhile still says so
        if self._error is not None:
            if isinstance(self._error, BipedError):
                raise self._error
            raise BipedError(f'the probe of ROS domain {self.domain} failed: {self._error}')
        return self._found


@dataclass
class Claim:
    """A run's domain: its lock, the enclave its nodes carry ('' with DDS security on),
    the note for the user ('' when it is the domain asked for), and the probe still
    listening (None when it has listened already)."""

    domain: int
    lock: DomainLock
    enclave: str
    note: str
    probe: Probe | None

    def ros_args(self) -> list[str]:
        """What each of the run's nodes gets after ``--ros-args``."""
        return ['--enclave', self.enclave] if self.enclave else []

    def confirm(self, given_up: Callable[[], bool] = lambda: False) -> None:
        """Wait for the probe: BipedError naming another stack's nodes in the domain. It
        stops listening when ``given_up()`` (a process of the run exited: the caller says
        so)."""
        if self.probe is not None:
            busy = self.probe.result(given_up)
            self.probe = None
            if busy:
                self.lock.release()
                raise BipedError(busy_message(self.domain, busy))

    def release(self) -> None:
        self.lock.release()


def busy_message(domain: int, nodes: list[str]) -> str:
    return (f'ROS_DOMAIN_ID={domain} already has a biped stack running (nodes {nodes}): '
            'two stacks in one domain drive each other\'s robots. Stop it, or set another '
            'ROS_DOMAIN_ID (1-101)')


def claim_domain(env: dict[str, str], what: str = '') -> Claim:
    """The domain this run may use, locked, and its probe: listening in the background when
    the run's nodes can be told from another stack's (call :meth:`Claim.confirm` before the
    run acts), else done before this returns. A domain another biped run holds is skipped
    when none was asked for (the note says so) and refuses the run when it was asked for; a
    stack the probe finds refuses it."""
    what = what or ' '.join(Path(a).name if i == 0 else a for i, a in enumerate(sys.argv))
    asked = env.get('ROS_DOMAIN_ID')
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE',
                          env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST'))
    candidates = [int(asked)] if asked else [0, *random.sample(list(DOMAINS), len(DOMAINS))]
    claimed: list[str] = []
    for domain in candidates:
        lock = lock_domain(domain, what)
        if isinstance(lock, DomainLock):
            break
        if asked:
            raise BipedError(f'ROS_DOMAIN_ID={domain} is claimed by another biped run on '
                             f'this computer ({lock}): two stacks in one domain drive each '
                             'other\'s robots. Wait for it, stop it, or set another '
                             'ROS_DOMAIN_ID (1-101)')
        claimed.append(f'{domain} ({lock})')
    else:
        raise BipedError(f'every ROS domain is claimed on this computer: {"; ".join(claimed)}')
    note = (f'ROS domain(s) {", ".join(claimed)} claimed by other biped runs; this run uses '
            f'ROS_DOMAIN_ID={domain}') if claimed else ''
    remove_stale_ports(domain)      # the nodes create their ports with the stack's profile
    if security_enabled(env):               # enclaves are the user's: probe before starting
        busy = stack_nodes_in(domain)
        if busy:
            lock.release()
            raise BipedError(busy_message(domain, busy))
        return Claim(domain, lock, '', note, None)
    enclave = f'/biped_{secrets.token_hex(6)}'
    return Claim(domain, lock, enclave, note, Probe(domain, enclave))
