"""biped_cli.run.shm_ports: which shared-memory ports of a domain are stale, and only those
removed (the walk that needs it is test_recording.py's, with ports left by a killed process)."""
from __future__ import annotations

from pathlib import Path

from biped_cli.run.shm_ports import domain_ports, mapped_ports, remove_stale_ports


def port(shm: Path, number: int) -> Path:
    for name in (f'fastrtps_port{number}', f'fastrtps_port{number}_el',
                 f'sem.fastrtps_port{number}_mutex'):
        (shm / name).write_bytes(b'')
    return shm / f'fastrtps_port{number}'


def test_only_the_unmapped_ports_of_the_domain_are_removed_with_their_lock_and_mutex(tmp_path):
    shm, proc = tmp_path / 'shm', tmp_path / 'proc'
    shm.mkdir()
    (proc / '4242').mkdir(parents=True)
    domain = 7                                      # ports 9150 .. 9399
    stale, in_use = port(shm, 9161), port(shm, 9163)
    other_domain, segment = port(shm, 9411), shm / 'fastrtps_0123456789abcdef'
    segment.write_bytes(b'')
    (proc / '4242' / 'maps').write_text(
        f'7f00-7f10 rw-s 00000000 00:1a 12 /dev/shm/{in_use.name}\n'
        f'7f10-7f20 rw-s 00000000 00:1a 13 /dev/shm/{segment.name}\n')
    (proc / 'self').mkdir()                         # not a pid: not read
    assert domain_ports(domain, shm) == [stale, in_use]
    assert mapped_ports(proc) == {in_use.name}
    assert remove_stale_ports(domain, shm, proc) == [stale.name]
    left = {p.name for p in shm.iterdir()}
    assert stale.name not in left and f'{stale.name}_el' not in left
    assert f'sem.{stale.name}_mutex' not in left
    assert {in_use.name, f'{in_use.name}_el', other_domain.name, segment.name} <= left
    assert remove_stale_ports(domain, shm, proc) == []
