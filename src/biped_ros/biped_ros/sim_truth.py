"""What only a simulator knows, published for bags and reports (never read by the
controller or planner): /sim/odom (the true base state, as /odom; relayed to /odom only
with ``sensing.ground_truth``), /sim/com (the true CoM), /sim/push (the push force on the
ticks it acts), /sim/scenario (the scenario as YAML, latched).

/sim/odom and /sim/com are off the control path: every ``every`` ticks (the bridge's
``truth_every``), each a message the control process and every subscriber pays for
(docs/realtime.md); the bridge's own trace keeps every tick, and the outcome of a run comes
from it (biped_cli.run.outcome). A ground-truth relay reads /sim/odom as its state: then it is
published every tick."""
from __future__ import annotations

from typing import Callable

import numpy as np
import yaml
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile
from std_msgs.msg import String

from biped_core.params import flatten
from biped_sim.scenario import ScenarioConfig
from biped_wire import names
from biped_wire.cdr import odometry_template, wrench_stamped_template
from biped_wire.convert import StateEncoder

from . import topics


class SimTruthPublisher:
    def __init__(self, node: Node, scenario: ScenarioConfig, qos: QoSProfile,
                 every: int = 1, base_every: int | None = None) -> None:
        """``qos``: the 1 kHz streams' (topics.stream_qos); ``every``: publish /sim/com
        (and /sim/odom) on ticks whose stamp is a multiple of it; ``base_every``:
        /sim/odom's own (1 for a ground-truth relay)."""
        self.every = every
        self.base_every = every if base_every is None else base_every
        self.odom = node.create_publisher(Odometry, names.SIM_ODOM, qos)
        self.com = node.create_publisher(Odometry, names.SIM_COM, qos)
        self.push = node.create_publisher(WrenchStamped, names.SIM_PUSH, topics.event_qos())
        scenario_pub = node.create_publisher(String, names.SIM_SCENARIO, topics.LATCHED_ONCE)
        scenario_pub.publish(String(data=yaml.safe_dump(flatten(scenario), sort_keys=False)))
        self._com = odometry_template(names.ODOM_FRAME, names.COM_FRAME)
        self._push = wrench_stamped_template(names.ODOM_FRAME)
        self._odom = StateEncoder(())

    def publish_base(self, base: Callable[[], tuple[np.ndarray, int]], tick: int) -> None:
        """The true floating base of tick ``tick`` (/sim/odom), on its ticks (``base()``
        only then: its 13 values and stamp, ScenarioSim.truth_base_values)."""
        if tick % self.base_every == 0:
            self.odom.publish(self._odom.odometry_values(*base()))

    def publish(self, tick: int, stamp_ns: int,
                com: Callable[[], tuple[np.ndarray, np.ndarray]],
                push_force_world: np.ndarray | None) -> None:
        """The true CoM of tick ``tick`` (/sim/com: ``com()``, its position and velocity,
        world frame) on its ticks; a push on every tick it acts (a push is an event: never
        decimated)."""
        if tick % self.every == 0:
            com_world, com_velocity_world = com()
            self._com.set('pose', com_world.tolist() + [0.0, 0.0, 0.0, 1.0])
            self._com.set('twist', com_velocity_world.tolist() + [0.0, 0.0, 0.0])
            self.com.publish(self._com.serialize(stamp_ns))
        if push_force_world is not None:
            self._push.set('wrench', list(push_force_world) + [0.0, 0.0, 0.0])
            self.push.publish(self._push.serialize(stamp_ns))

    def flush(self, timeout_s: float = 2.0) -> None:
        for pub in (self.odom, self.com, self.push):
            pub.wait_for_all_acked(Duration(seconds=timeout_s))
