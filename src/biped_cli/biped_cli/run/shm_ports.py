"""Stale Fast DDS shared-memory ports of a domain, removed before a run starts its nodes.

A Fast DDS participant listens on a shared-memory *port* (``/dev/shm/fastrtps_port<N>``,
N from the domain and the participant's index, as the UDP ports: 7400 + 250 domain + ...),
and the file outlives its process. A later participant that gets the same N opens the
existing port as it is, with the capacity of whoever created it ("only used if the port is
created": Fast DDS's SharedMemGlobal::open_port): a port left by a process without the
stack's profile (a test's listener, a ``ros2`` tool, an older run) holds Fast DDS's default
512 message descriptors, not the profile's 4096 (config/fastdds.xml), and the recorder of a
later run that lands on it lost samples in a lock-step walk paced for 4096 (test_recording).
So a run, once it holds its domain (biped_cli.run.domain), removes the ports of that domain
that no process has mapped; its nodes then create their own.
"""
from __future__ import annotations

import re
from pathlib import Path

SHM = Path('/dev/shm')
PROC = Path('/proc')
PORT_BASE, DOMAIN_GAIN = 7400, 250        # the RTPS port mapping (PB, DG)
_PORT = re.compile(r'fastrtps_port(\d+)$')
_MAPPED = re.compile(r'/(fastrtps_port\d+)\b')


def domain_ports(domain: int, shm: Path = SHM) -> list[Path]:
    """The port files of ``domain``."""
    low = PORT_BASE + DOMAIN_GAIN * domain
    found = []
    for path in shm.glob('fastrtps_port*'):
        match = _PORT.match(path.name)
        if match and low <= int(match.group(1)) < low + DOMAIN_GAIN:
            found.append(path)
    return sorted(found)


def mapped_ports(proc: Path = PROC) -> set[str]:
    """The names of the port files some process has mapped (/proc/<pid>/maps)."""
    names: set[str] = set()
    for maps in proc.glob('[0-9]*/maps'):
        try:
            text = maps.read_text()
        except OSError:                   # gone meanwhile, or not ours to read
            continue
        names.update(_MAPPED.findall(text))
    return names


def remove_stale_ports(domain: int, shm: Path = SHM, proc: Path = PROC) -> list[str]:
    """Remove the ports of ``domain`` no process has mapped, with their lock files and named
    mutexes; the names removed."""
    ports = domain_ports(domain, shm)
    if not ports:
        return []
    in_use = mapped_ports(proc)
    removed = []
    for port in ports:
        if port.name in in_use:
            continue
        for path in (port, shm / f'{port.name}_el', shm / f'sem.{port.name}_mutex'):
            try:
                path.unlink()
            except FileNotFoundError:
                pass
            except PermissionError:       # another user's: left as it is (Fast DDS reuses it)
                break
        else:
            removed.append(port.name)
    return removed
