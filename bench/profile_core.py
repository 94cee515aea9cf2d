"""Where the core runner's tick goes: cProfile of a core-runner walk on the estimate
(sensing, estimator, the stack's cycle, physics, trace), the functions by their own time.
A profile, not a benchmark: cProfile's overhead inflates small Python functions; compare
the shares, not the microseconds, with bench/core_rtf.py. Asserts nothing.

    .venv/bin/python bench/profile_core.py [--duration 5] [--top 30]
"""
from __future__ import annotations

import argparse
import cProfile
import io
import pstats

from benchlib import machine


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=5.0, help='simulated seconds')
    parser.add_argument('--top', type=int, default=30, help='functions to list')
    args = parser.parse_args()
    if args.duration <= 0 or args.top < 1:
        raise SystemExit(f'--duration {args.duration:g} must be > 0 and --top {args.top} >= 1')
    from biped_cli.stack import load_stack_config
    from biped_core.params import build
    from biped_core.resources import default_config, default_urdf
    from biped_sim.runner import CoreLoop
    from biped_sim.scenario import ScenarioConfig
    stack = load_stack_config(default_config())
    loop = CoreLoop(default_urdf(), stack.sim, stack.walking,
                    build(ScenarioConfig, {'duration_s': args.duration}),
                    estimator=stack.estimator)
    profile = cProfile.Profile()
    profile.enable()
    loop.run()
    profile.disable()
    ticks = round(args.duration / stack.sim.control_period_s)
    out = io.StringIO()
    stats = pstats.Stats(profile, stream=out)
    stats.sort_stats('tottime').print_stats(args.top)
    print(f"{machine().get('cpu', '?')}; {ticks} ticks; "
          f'{stats.total_tt / ticks * 1e6:.0f} us a tick under the profiler')
    print(out.getvalue())


if __name__ == '__main__':
    main()
