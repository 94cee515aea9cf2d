"""Bisection on the push impulse: one case's largest recovered impulse."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class BisectionConfig:
    max_impulse_Ns: float = 40.0    # upper bound of the search [N s]
    tolerance_Ns: float = 0.1       # bracket width at which the bisection stops [N s]
    checks: int = 2                 # spot checks below the result (monotonicity) [trials]
    target_Ns: float | None = None  # tried right after the upper bound: a bar is decided by
    #                                 a trial at it, not by the bracket's resolution [N s]


@dataclass(frozen=True)
class BisectionStep:
    impulse_Ns: float
    recovered: bool
    stage: str                      # 'upper', 'bisect' or 'check'


class ImpulseBisection:
    """Largest recovered impulse in [0, max] for one case, to ``tolerance_Ns``.

    Assumption: recovery is monotone in the impulse (recovered below a threshold, not above),
    and an impulse of 0 is recovered (the unperturbed gait). The upper bound is tried first
    (recovered there: the threshold is censored at the bound), then ``target_Ns`` if it lies
    inside the bracket (so whether a case reaches a bar is a trial at the bar, whatever the
    tolerance: with a bracket of [8.25, 8.625] N s and a bar of 8.4 N s the bisection alone
    could not say). The bisection then keeps
    ``low`` = largest recovered and ``high`` = smallest failed impulse, which alone can never
    reveal a non-monotone case, so ``checks`` more trials are spread evenly below the result.
    The threshold is the largest recovered impulse below every failed one: a failure found
    by a check lowers it (conservative), and :attr:`monotone` says whether that happened.
    """

    def __init__(self, config: BisectionConfig) -> None:
        self._config = config
        self._low = 0.0
        self._high = config.max_impulse_Ns
        self._checks: list[float] | None = None     # set when the bracketing is over
        self.steps: list[BisectionStep] = []

    @property
    def stage(self) -> str:
        if self._checks is not None:
            return 'check'
        if not self.steps:
            return 'upper'
        return 'target' if self._target_pending() else 'bisect'

    def _target_pending(self) -> bool:
        target = self._config.target_Ns
        return (target is not None and self._low < target < self._high
                and all(s.stage != 'target' for s in self.steps))

    def next_impulse(self) -> float | None:
        """The impulse to try next [N s], or None when the search is over."""
        if self._checks is None:
            if not self.steps:
                return self._high
            if self._target_pending():
                return self._config.target_Ns
            if self._high - self._low > self._config.tolerance_Ns:
                return 0.5 * (self._low + self._high)
            n = self._config.checks if self._low > 0.0 else 0
            self._checks = [self._low * (i + 1) / (n + 1) for i in range(n)]
        return self._checks[0] if self._checks else None

    def record(self, impulse_Ns: float, recovered: bool) -> None:
        """The outcome of the trial at :meth:`next_impulse`."""
        self.steps.append(BisectionStep(impulse_Ns, recovered, self.stage))
        if self._checks is not None:
            self._checks.pop(0)
        elif recovered:
            self._low = impulse_Ns
        else:
            self._high = impulse_Ns

    def trials_left(self) -> int:
        """At most this many more trials (for a progress bar)."""
        if self._checks is not None:
            return len(self._checks)
        width = self._high - self._low
        halvings = math.ceil(math.log2(width / self._config.tolerance_Ns)) \
            if width > self._config.tolerance_Ns else 0
        target = self._config.target_Ns is not None and (not self.steps
                                                         or self._target_pending())
        return (0 if self.steps else 1) + int(target) + halvings + self._config.checks

    @property
    def threshold_Ns(self) -> float:
        lowest_failure = min((s.impulse_Ns for s in self.steps if not s.recovered),
                             default=math.inf)
        return max((s.impulse_Ns for s in self.steps
                    if s.recovered and s.impulse_Ns < lowest_failure), default=0.0)

    @property
    def monotone(self) -> bool:
        """No failure seen below a recovered impulse."""
        highest_recovered = max((s.impulse_Ns for s in self.steps if s.recovered),
                                default=0.0)
        return all(s.impulse_Ns > highest_recovered for s in self.steps if not s.recovered)

    @property
    def at_upper_bound(self) -> bool:
        return self.threshold_Ns >= self._config.max_impulse_Ns


def bisect(recovers: Callable[[float], bool], config: BisectionConfig) -> ImpulseBisection:
    """Run the whole search serially against ``recovers(impulse [N s]) -> bool``."""
    search = ImpulseBisection(config)
    while (impulse := search.next_impulse()) is not None:
        search.record(impulse, recovers(impulse))
    return search
