"""``biped conformance``: check a running robot driver against the driver contract
(docs/driver.md): one line per clause, exit 1 when one fails."""
from __future__ import annotations

import argparse

from biped_core.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--timing', choices=('realtime', 'lockstep'), default='realtime',
                        help='the driver\'s timing (lock-step: start the kit first; it is '
                        'the commander)')
    parser.add_argument('--duration', type=float, default=5.0,
                        help='probe length [s], plus the stopped phase')
    parser.add_argument('--wait', type=float, default=30.0,
                        help='wait this long for the driver\'s first /joint_states [s]')
    parser.add_argument('--watchdog-ms', type=float, default=30.0,
                        help='the contract\'s command watchdog [ms]')
    parser.add_argument('--command-timeout', type=float, default=2.0,
                        help='lock-step: the driver\'s wait for a command before safe mode [s]')
    parser.add_argument('--command-source', default='wbos_controller',
                        help='the frame_id the driver obeys')
    parser.add_argument('--damping', type=float, default=None,
                        help='the safe command\'s joint damping [N m s/rad]; default the '
                        'robot\'s (config/biped.yaml\'s safe_damping_nm_per_radps, scaled to '
                        'its size: docs/robots.md)')
    parser.add_argument('--min-rate', type=float, default=0.95,
                        help='S3: the share of the control rate required (the contract: 0.95)')
    parser.add_argument('--slack-ms', type=float, default=None,
                        help='W1: damping at most this long after the watchdog (the contract: '
                        'two control periods)')
    parser.add_argument('--robot', default=None, metavar='NAME|PATH',
                        help='the driver\'s robot (config/robots/NAME.yaml or a robot file; '
                        'docs/robots.md): its joints, feet and effort limits; default the '
                        'paper\'s, passive_foot_biped')
    parser.add_argument('--priority', type=int, default=80,
                        help='SCHED_FIFO priority of the kit, which plays the controller (the '
                        'controller\'s: 80; 0: normal scheduling; a warning where the process '
                        'may not set it)')


def run(args: argparse.Namespace) -> int:
    for name, value, low in (('--duration', args.duration, 1.0), ('--wait', args.wait, 0.1),
                             ('--watchdog-ms', args.watchdog_ms, 1.0),
                             ('--command-timeout', args.command_timeout, 0.01),
                             ('--min-rate', args.min_rate, 0.01)):
        if not value >= low:
            raise ConfigError(f'{name} must be >= {low:g}, got {value:g}')
    if not 0 <= args.priority <= 99:
        raise ConfigError(f'--priority must be in 0..99 (0: normal scheduling), got '
                          f'{args.priority}')
    from biped_cli.robots import DEFAULT_ROBOT, load_robot
    robot = load_robot(args.robot or DEFAULT_ROBOT)
    damping = args.damping
    if damping is None:
        from biped_cli.robots import robot_stack_config
        from biped_core.resources import default_config
        damping = robot_stack_config(robot, default_config(), {}, {}) \
            .driver_safety.safe_damping_nm_per_radps
    from biped_ros.conformance import KitConfig, run_kit
    from biped_wire.contract import CONTRACT_VERSION, FAIL
    config = KitConfig(timing=args.timing, duration_s=args.duration, wait_s=args.wait,
                       command_source=args.command_source, watchdog_s=args.watchdog_ms / 1e3,
                       command_timeout_s=args.command_timeout,
                       damping_nm_per_radps=damping, rate_fraction=args.min_rate,
                       slack_s=None if args.slack_ms is None else args.slack_ms / 1e3,
                       priority=args.priority)
    # the driver under test is expected in the domain; another biped run is not
    import os
    import sys
    from biped_cli.run.domain import DomainLock, lock_domain
    domain = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    lock = lock_domain(domain, 'biped conformance ' + ' '.join(sys.argv[2:]))
    if not isinstance(lock, DomainLock):
        raise ConfigError(f'ROS_DOMAIN_ID={domain} is claimed by another biped run on this '
                          f'computer ({lock}): its nodes would answer the kit. Wait for it, '
                          'stop it, or set another ROS_DOMAIN_ID')
    print(f'driver contract version {CONTRACT_VERSION} (docs/driver.md), {args.timing}; '
          f'probing for about {args.duration:.0f} s ...', flush=True)
    try:
        verdicts = run_kit(config, str(robot.urdf), robot.config)
    finally:
        lock.release()
    for verdict in verdicts:
        print(verdict.line())
    failed = [v.clause for v in verdicts if v.result == FAIL]
    print(f'{len(verdicts) - len(failed)} of {len(verdicts)} clauses pass or do not apply'
          + (f'; FAILED: {", ".join(failed)}' if failed else ''))
    return 1 if failed else 0
