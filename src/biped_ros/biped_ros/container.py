"""container: nodes of the stack composed in one process, as a ROS 2 component container
composes nodes (by default the simulator bridge, the state estimator, the WBOS controller
and the foot placement planner).

They are the same node classes and still talk over the same DDS topics; Fast DDS delivers
between nodes of one process without a transport, and one thread runs them all
(biped_ros.executor), so a tick costs a fraction of the CPU of separate processes
(docs/realtime.md). Other nodes (the recorder, a user's tools) see the usual graph.
Parameters come from the same params file, each node reading its own section:

    ros2 run biped_ros container [--nodes sim_bridge wbos_controller]
        --ros-args --params-file config/biped.yaml
"""
from __future__ import annotations

import argparse
import sys


from .foot_placement_planner import FootPlacementPlannerNode
from .ros2_control_adapter import Ros2ControlAdapterNode
from .node_tools import run_nodes, spin_events
from .sim_bridge import SimBridgeNode, spin_bridge
from .state_estimator import StateEstimatorNode
from .wbos_controller import WbosControllerNode

NODES = {'ros2_control_adapter': Ros2ControlAdapterNode, 'state_estimator': StateEstimatorNode,
         'wbos_controller': WbosControllerNode,
         'foot_placement_planner': FootPlacementPlannerNode,
         'sim_bridge': SimBridgeNode}        # constructed in this order: the bridge last
DEFAULT = ('state_estimator', 'wbos_controller', 'foot_placement_planner', 'sim_bridge')


def main(args: list[str] | None = None) -> int:
    argv = sys.argv[1:] if args is None else args
    split = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    parser = argparse.ArgumentParser(prog='container', description=__doc__.splitlines()[0])
    parser.add_argument('--nodes', nargs='+', default=list(DEFAULT), metavar='NODE',
                        help=f'the nodes to compose, of {", ".join(NODES)}')
    chosen = parser.parse_args(argv[:split]).nodes
    unknown = sorted(set(chosen) - set(NODES))
    if unknown:
        print(f'container: error: unknown node(s) {unknown}; choose from {list(NODES)}',
              file=sys.stderr)
        return 2
    make = [cls for name, cls in NODES.items() if name in chosen]
    spin = spin_bridge if 'sim_bridge' in chosen else spin_events
    return run_nodes('container', lambda: [cls() for cls in make], spin,
                     [sys.argv[0], *argv[split:]])


if __name__ == '__main__':
    raise SystemExit(main())
