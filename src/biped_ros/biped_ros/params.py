"""Declare a core config schema as ROS 2 parameters and build the validated config.

Every leaf of a config dataclass becomes a typed, described, ranged, read-only parameter;
the values the node receives (params file, -p overrides) are validated once by
biped_core.params.build, and any error names the parameter and its allowed range.
"""
from __future__ import annotations

from typing import Any, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.node import Node

from biped_core.errors import ConfigError
from biped_core.params import ParamInfo, build, schema

T = TypeVar('T')


def descriptor(info: ParamInfo) -> ParameterDescriptor:
    d = ParameterDescriptor(description=f'{info.spec.description} ({info.spec.allowed()})',
                            read_only=True)
    if info.type is float and info.spec.low is not None and info.spec.high is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(info.spec.low),
                                                     to_value=float(info.spec.high), step=0.0)]
    elif info.type is int and info.spec.low is not None and info.spec.high is not None:
        d.integer_range = [IntegerRange(from_value=int(info.spec.low),
                                        to_value=int(info.spec.high), step=1)]
    return d


def declare_config(node: Node, cls: type[T], prefix: str = '') -> T:
    """Declare every parameter of ``cls`` (names prefixed by ``prefix``) and build it."""
    values: dict[str, Any] = {}
    for info in schema(cls):
        name = prefix + info.name
        default = list(info.default) if isinstance(info.default, tuple) else info.default
        try:
            value = node.declare_parameter(name, default, descriptor(info)).value
        except (InvalidParameterValueException, InvalidParameterTypeException,
                ParameterException) as exc:
            hint = ' (write floats with a decimal point, e.g. 1.0)' if info.type is float else ''
            raise ConfigError(f'parameter {name!r} of node {node.get_name()!r}: '
                              f'must be {info.spec.allowed()}{hint}; {exc}') from exc
        values[info.name] = list(value) if info.type in (tuple, list) else value
    try:
        return build(cls, values)
    except ConfigError as exc:
        raise ConfigError(f'node {node.get_name()!r}: {exc}') from exc
