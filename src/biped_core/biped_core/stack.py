"""One control cycle of the walking stack, written once (paper Fig. 2).

    cycle(state_k):  command_k = controller(state_k, plan_{k-1})   (plan_0 on the first cycle)
                     plan_k    = planner(state_k)                   (the controller's kinematics)

The controller answers with the plan of the previous state, so the planner is off the
sensor-to-command path: in the ROS graph the two run in parallel on the same state, and the
controller's stamp synchronizer (biped_core.sync, ``partner``) applies the same rule across
processes. A lock-step DDS run therefore equals a core run bit for bit (test_dds.py), and
the recorded inputs of a bag give its recorded outputs back through :meth:`cycle`
(test_golden.py). Every loop of the project calls this: the core runner, the benchmarks and
the tests.
"""
from __future__ import annotations

from dataclasses import dataclass

from .config import WalkingConfig
from .model import RobotModel
from .planner import PlannerOutput, SwingReference
from .planner_compiled import planner_for
from .guarded import GuardedController, GuardedOutput
from .state import RobotState


@dataclass(slots=True)
class Cycle:
    """What one cycle produced."""

    command: GuardedOutput           # the torque to send, and the controller's internals
    plan: PlannerOutput              # the plan of this state (the next cycle's reference)
    reference: SwingReference        # the plan the command answered (the previous state's)


class WalkingStack:
    """The guarded WBOS controller and the foot placement planner, stepped together."""

    def __init__(self, model: RobotModel, config: WalkingConfig) -> None:
        self.model = model
        self.controller = GuardedController(model, config.controller)
        self.planner = planner_for(model, config.planner)
        self._previous: SwingReference | None = None

    def cycle(self, state: RobotState) -> Cycle:
        """One control tick for ``state`` (time comes from its stamp only)."""
        reference = self._previous
        if reference is None:              # first cycle: the plan of this very state
            plan = self.planner.update(state)
            reference = plan.reference()
            command = self.controller.compute(state, reference)
        else:
            command = self.controller.compute(state, reference)
            plan = self.planner.update(state, command.kinematics)
        self._previous = plan.reference()
        return Cycle(command, plan, reference)
