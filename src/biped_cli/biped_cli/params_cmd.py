"""``biped params``: every parameter and scenario key, its default, range and meaning."""
from __future__ import annotations

import argparse

from biped_core.config import NODE_SECTIONS, BridgeConfig, NodeConfig
from biped_core.params import schema
from biped_core.scenario import ScenarioConfig


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--markdown', action='store_true', help='print a Markdown table')


def table() -> str:
    """The Markdown table of the README's parameter section."""
    lines = ['| key | section | default | allowed | meaning |', '|---|---|---|---|---|']
    sections = [('all nodes (/**)', NodeConfig), *NODE_SECTIONS.items(),
                ('sim_bridge (node)', BridgeConfig), ('scenario', ScenarioConfig)]
    for section, cls in sections:
        for info in schema(cls):
            default = list(info.default) if isinstance(info.default, tuple) else info.default
            lines.append(f'| `{info.name}` | {section} | `{default}` | {info.spec.allowed()} '
                         f'| {info.spec.description} |')
    return '\n'.join(lines)


def run(args: argparse.Namespace) -> int:
    if args.markdown:
        print(table())
        return 0
    for section, cls in [('all nodes (/**)', NodeConfig), *NODE_SECTIONS.items(),
                         ('sim_bridge (node)', BridgeConfig), ('scenario', ScenarioConfig)]:
        print(f'[{section}]')
        for info in schema(cls):
            print(f'  {info.name} = {info.default!r}  ({info.spec.allowed()}): '
                  f'{info.spec.description}')
    return 0
