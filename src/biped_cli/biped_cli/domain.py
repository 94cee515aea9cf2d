"""One stack per ROS domain: before ``biped walk --mode dds`` starts its nodes, it looks for
another biped stack in the domain it would use. Two stacks in one domain drive each other's
robots (each bridge would also see the other's controller): with ``ROS_DOMAIN_ID`` set, the
run is refused; without it, a free domain is chosen and named."""
from __future__ import annotations

import os
import random
import time

from biped_core.errors import BipedError

STACK_NODES = frozenset({'sim_bridge', 'state_estimator', 'wbos_controller',
                         'foot_placement_planner', 'recorder', 'container', 'driver_template',
                         'conformance_kit'})
LISTEN_S = 2.5                 # discovery on this host: 0.1-2 s (a loaded machine)
POLL_S = 0.1
DOMAINS = range(1, 102)        # the domain ids whose ports do not collide (docs/ros.md)


def stack_nodes_in(domain: int, listen_s: float = LISTEN_S) -> list[str]:
    """The biped nodes running in ``domain`` (as seen from this host)."""
    import rclpy
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        node = rclpy.create_node('biped_walk_domain_probe', context=context,
                                 start_parameter_services=False)
        deadline = time.monotonic() + listen_s
        found: set[str] = set()
        while not found and time.monotonic() < deadline:   # a found stack ends the wait
            time.sleep(POLL_S)
            found = set(node.get_node_names()) & STACK_NODES
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return sorted(found)


def claim_domain(env: dict[str, str]) -> tuple[int, str]:
    """The domain this run may use, and a note for the user ('' when it is the asked one).
    Raises BipedError when the asked domain already has a stack."""
    asked = env.get('ROS_DOMAIN_ID')
    domain = int(asked) if asked else 0
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE',
                          env.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST'))
    busy = stack_nodes_in(domain)
    if not busy:
        return domain, ''
    if asked:
        raise BipedError(f'ROS_DOMAIN_ID={domain} already has a biped stack running (nodes '
                         f'{busy}): two stacks in one domain drive each other\'s robots. Stop '
                         'it, or set another ROS_DOMAIN_ID (1-101)')
    for candidate in random.sample(list(DOMAINS), 8):
        if not stack_nodes_in(candidate):
            return candidate, (f'domain 0 has a biped stack running (nodes {busy}); this run '
                               f'uses ROS_DOMAIN_ID={candidate}')
    raise BipedError(f'domain 0 has a biped stack running (nodes {busy}) and no free domain '
                     'was found; set ROS_DOMAIN_ID')
