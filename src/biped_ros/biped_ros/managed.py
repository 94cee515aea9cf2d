"""Managed (lifecycle) nodes: the estimator, the controller and the planner, as ros2_control's
controllers are (docs/driver.md, "Managed nodes").

    unconfigured --configure--> inactive --activate--> active --deactivate--> inactive
    configure:   declare and validate the node's parameters, build its parts, subscribe
    activate:    the first time, create the publishers (a driver waiting for them, as the
                 simulator bridge does, starts only once the node is active); then act
    deactivate:  answer every input with the safe output (the controller: joint damping;
                 the planner: "no plan"; the estimator: /odom marked invalid), so a driver
                 in lock-step never waits for an answer that does not come

``autostart`` (default true: what `ros2 run` users expect) configures and activates at
start; `biped walk` sets it false and drives the transitions (lifecycle_msgs/ChangeState).
Cleanup is not supported (the node's parameters are read once): restart the node.
"""
from __future__ import annotations

from rclpy.lifecycle import LifecycleNodeMixin, LifecycleState, TransitionCallbackReturn

from biped_core.errors import BipedError

from .node_config import LifecycleConfig, NodeConfig
from .node_tools import StackNode
from .params import declare_config

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


class TickCondition:
    """A node attribute that decides whether its ticks need Python (lifecycle active, an
    emergency stop): every change reaches the node's ``ticks_changed``."""

    def __set_name__(self, owner: type, name: str) -> None:
        self._attribute = '_' + name

    def __get__(self, node, owner: type | None = None):
        return self if node is None else getattr(node, self._attribute)

    def __set__(self, node, value) -> None:
        setattr(node, self._attribute, value)
        node.ticks_changed()


class ManagedStackNode(LifecycleNodeMixin, StackNode):
    active = TickCondition()          # lifecycle active: the node acts

    def __init__(self, name: str) -> None:
        StackNode.__init__(self, name)
        LifecycleNodeMixin.__init__(self, enable_communication_interface=True)
        self.node_cfg = declare_config(self, NodeConfig)
        self.stats_path = self.node_cfg.stats_path
        self.realtime = self.node_cfg.realtime
        self._publishing = False
        self.active = False
        self.configure_error: BipedError | None = None
        if declare_config(self, LifecycleConfig).autostart:
            self.trigger_configure()
            if self.configure_error is not None:
                raise self.configure_error
            self.trigger_activate()

    def ticks_changed(self) -> None:
        """What decides whether a tick needs Python changed: a node whose ordinary ticks
        are compiled (biped_ros.synced.NativeInputs.tick_compiled) enables them while
        :meth:`compiled_ticks_allowed`."""
        ticker = getattr(getattr(self, 'inputs', None), 'ticker', None)
        if ticker is not None:
            ticker.enabled = self._publishing and self.active and self.compiled_ticks_allowed()

    def compiled_ticks_allowed(self) -> bool:
        """Whether, publishing and active, the node's ticks may go without Python (hook)."""
        return True

    # --- what a node implements -----------------------------------------------------------
    def configure(self) -> None:
        """Declare and validate parameters, build the parts, subscribe (raise BipedError)."""
        raise NotImplementedError

    def create_publishers(self) -> None:
        """The node's publishers (created at the first activation)."""
        raise NotImplementedError

    def on_inactive(self) -> None:
        """Called when the node is deactivated (e.g. send the safe command at once)."""

    # --- the transitions ------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self.configure()
        except BipedError as exc:
            self.configure_error = exc
            self.get_logger().error(f'configure failed: {exc}')
            return FAILURE
        self.get_logger().info('configured')
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        if not self._publishing:
            self.create_publishers()
            self._publishing = True
        self.active = True
        self.get_logger().info('active')
        return SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        self.on_inactive()
        self.get_logger().warning('inactive: answering with the safe output')
        return SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().error('cleanup is not supported (parameters are read once): '
                                'restart the node')
        return FAILURE

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        return SUCCESS
