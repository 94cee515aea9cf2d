"""Real-time hygiene of a node's process: SCHED_FIFO at the node's priority for every thread
(rclpy's and the middleware's), CPU affinity, locked memory, the garbage collector frozen
and off, and the CPUs kept out of deep idle states (/dev/cpu_dma_latency): on this VM a
tick that follows an idle wait otherwise runs up to 1.7x slower (docs/realtime.md).

Applied where the process may (root, or CAP_SYS_NICE / RLIMIT_RTPRIO and RLIMIT_MEMLOCK);
where it may not, one clear warning and normal scheduling: the node still runs. The
control path (bridge, controller) runs above the planner and the planner above the
recorder, so a busy recorder or introspection never delays a command (docs/realtime.md).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import gc
import os
import struct
from dataclasses import dataclass, field

from biped_core.errors import ConfigError

from .node_config import RealtimeConfig

CPU_DMA_LATENCY = '/dev/cpu_dma_latency'
_HELD: list[int] = []            # open /dev/cpu_dma_latency requests of this process
DEFAULT_PRIORITY = {'sim_bridge': 80, 'wbos_controller': 80, 'foot_placement_planner': 70,
                    'recorder': 40}
_MCL_CURRENT, _MCL_FUTURE = 1, 2


@dataclass
class Applied:
    """What took effect (for the node's log and statistics)."""

    policy: str = 'SCHED_OTHER'
    priority: int = 0
    cpus: list[int] = field(default_factory=list)
    memory_locked: bool = False
    cpu_latency_us: int | None = None
    warnings: list[str] = field(default_factory=list)


def parse_cpus(text: str) -> set[int]:
    """'' (any CPU) or comma-separated CPU numbers, e.g. '1' or '0,1'."""
    if not text.strip():
        return set()
    try:
        cpus = {int(c) for c in text.split(',')}
    except ValueError:
        raise ConfigError(f'realtime.cpus {text!r}: expected comma-separated CPU numbers, '
                          'e.g. "1" or "0,1", or "" for any') from None
    available = set(range(os.cpu_count() or 1))
    if not cpus <= available:
        raise ConfigError(f'realtime.cpus {text!r}: CPU(s) {sorted(cpus - available)} do not '
                          f"exist here; CPUs: {sorted(available)}")
    return cpus


def thread_priority(tid: int, priority: int) -> int:
    """The middleware's threads (Fast DDS names them ``dds.*``: the receive threads of each
    transport, events, the SHM watchdog) one level above the executor's: at one SCHED_FIFO
    priority a thread never preempts another, so a busy executor thread held a message that
    had arrived (the controller saw the planner's reference 51 ms late while the planner had
    sent it on time: docs/realtime.md)."""
    try:
        with open(f'/proc/self/task/{tid}/comm') as f:
            name = f.read().strip()
    except OSError:
        return priority
    return min(priority + 1, 99) if name.startswith('dds.') else priority


def apply(config: RealtimeConfig, node_name: str) -> Applied:
    """Apply ``config`` to every thread of this process; returns what took effect."""
    out = Applied()
    cpus = parse_cpus(config.cpus)
    threads = [int(t) for t in os.listdir('/proc/self/task')]
    if cpus:
        for tid in threads:
            os.sched_setaffinity(tid, cpus)
        out.cpus = sorted(cpus)
    gc.collect()
    gc.freeze()                 # start-up objects out of the collector's way
    if config.cpu_latency_us >= 0:
        try:
            fd = os.open(CPU_DMA_LATENCY, os.O_WRONLY)
            os.write(fd, struct.pack('i', config.cpu_latency_us))
            _HELD.append(fd)            # the request holds while the file stays open
            out.cpu_latency_us = config.cpu_latency_us
        except OSError as exc:
            out.warnings.append(f'CPU idle states not limited ({CPU_DMA_LATENCY}: '
                                f'{exc.strerror}): a tick after an idle wait may run up to '
                                '2x slower')
    if not config.enabled:
        return out
    # no collection pauses in the loop: the per-tick objects are acyclic and freed by
    # reference counting (test_realtime.py checks that a run leaves no cyclic garbage)
    gc.disable()
    priority = config.priority or DEFAULT_PRIORITY.get(node_name, 50)
    try:
        for tid in threads:
            os.sched_setscheduler(tid, os.SCHED_FIFO,
                                  os.sched_param(thread_priority(tid, priority)))
        out.policy, out.priority = 'SCHED_FIFO', priority
    except PermissionError:
        out.warnings.append(f'real-time scheduling not permitted (SCHED_FIFO {priority} needs '
                            'root, CAP_SYS_NICE or an RLIMIT_RTPRIO): normal scheduling; set '
                            'realtime.enabled: false to silence this')
    if config.lock_memory:
        libc = ctypes.CDLL(ctypes.util.find_library('c'), use_errno=True)
        if libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) == 0:
            out.memory_locked = True
        else:
            out.warnings.append(f'memory not locked (mlockall: '
                                f'{os.strerror(ctypes.get_errno())}): pages may be swapped')
    return out
