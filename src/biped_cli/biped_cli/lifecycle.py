"""``biped walk`` drives the managed nodes' transitions (biped_ros.managed): configure every
node, then activate every node, over their lifecycle services (lifecycle_msgs/ChangeState), as
a ros2_control controller manager does. A refused transition stops the run with the node's
name and log."""
from __future__ import annotations

import time
from pathlib import Path

from biped_core.errors import BipedError

MANAGED = ('state_estimator', 'wbos_controller', 'foot_placement_planner')


def drive(domain: int, nodes: tuple[str, ...], logs: Path, timeout_s: float = 60.0,
          exited=lambda: '') -> None:
    """Configure, then activate, each of ``nodes`` in ROS domain ``domain``. ``exited()``
    naming a process of the run that ended stops the wait at once."""
    import rclpy
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        node = rclpy.create_node('biped_walk_lifecycle', context=context,
                                 start_parameter_services=False)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        clients = {n: node.create_client(ChangeState, f'/{n}/change_state') for n in nodes}
        deadline = time.monotonic() + timeout_s
        for transition, label in ((Transition.TRANSITION_CONFIGURE, 'configure'),
                                  (Transition.TRANSITION_ACTIVATE, 'activate')):
            for name, client in clients.items():
                while not client.service_is_ready():
                    _check(deadline, exited, f'{name}: no lifecycle service '
                           f'/{name}/change_state')
                    executor.spin_once(timeout_sec=0.05)
                future = client.call_async(ChangeState.Request(
                    transition=Transition(id=transition)))
                while not future.done():
                    _check(deadline, exited, f'{name}: no answer to {label}')
                    executor.spin_once(timeout_sec=0.05)
                if not future.result().success:
                    raise BipedError(f'{name} refused to {label}; see {logs / (name + ".log")} '
                                     '(or container.log when composed)')
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def _check(deadline: float, exited, what: str) -> None:
    if (gone := exited()):
        raise BipedError(f'{what}: {gone}')
    if time.monotonic() > deadline:
        raise BipedError(f'{what} within the timeout')
