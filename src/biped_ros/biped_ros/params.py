"""Declare a core config schema as ROS 2 parameters and build the validated config.

Every leaf of a config dataclass becomes a typed, described, ranged, read-only parameter;
the values the node receives (params file, -p overrides) are validated once by
biped_core.params.build, and any error names the parameter and its allowed range.
"""
from __future__ import annotations

from typing import Any, Callable, TypeVar

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.parameter import Parameter
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.node import Node

from biped_core.errors import ConfigError
from biped_core.params import ParamInfo, build, flatten, schema

T = TypeVar('T')


def descriptor(info: ParamInfo, read_only: bool = True) -> ParameterDescriptor:
    d = ParameterDescriptor(description=f'{info.spec.description} ({info.spec.allowed()})',
                            read_only=read_only)
    if info.type is float and info.spec.low is not None and info.spec.high is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(info.spec.low),
                                                     to_value=float(info.spec.high), step=0.0)]
    elif info.type is int and info.spec.low is not None and info.spec.high is not None:
        d.integer_range = [IntegerRange(from_value=int(info.spec.low),
                                        to_value=int(info.spec.high), step=1)]
    return d


def declare_config(node: Node, cls: type[T], prefix: str = '',
                   runtime: frozenset[str] = frozenset()) -> T:
    """Declare every parameter of ``cls`` (names prefixed by ``prefix``) and build it.
    Names in ``runtime`` may be changed while the node runs (:func:`allow_runtime_changes`);
    all others are read-only."""
    values: dict[str, Any] = {}
    for info in schema(cls):
        name = prefix + info.name
        default = list(info.default) if isinstance(info.default, tuple) else info.default
        if default == []:             # an empty list carries no type: the schema's does
            default = (Parameter.Type.STRING_ARRAY if info.type is list
                       else Parameter.Type.DOUBLE_ARRAY)
        try:
            value = node.declare_parameter(name, default,
                                           descriptor(info, info.name not in runtime)).value
            if value is None:         # a typed declaration without a value: the empty default
                value = []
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


def allow_runtime_changes(node: Node, cls: type[T], current: Callable[[], T],
                          apply: Callable[[T], None]) -> None:
    """Runtime ``set_parameters`` on a node's config ``cls``: each change is validated by the
    same schema as the start-up file (rejected with the reason, nothing applied), then the
    whole new config is built and handed to ``apply`` in one call. Parameter services run in
    the node's executor thread, so ``apply`` happens between two ticks, never inside one."""
    infos = {i.name: i for i in schema(cls)}

    def validate(params: list) -> SetParametersResult:
        try:
            build(cls, {**flatten(current()), **{p.name: _plain(p.value) for p in params
                                                 if p.name in infos}})
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def commit(params: list) -> None:
        changed = {p.name: _plain(p.value) for p in params if p.name in infos}
        if changed:
            apply(build(cls, {**flatten(current()), **changed}))

    node.add_on_set_parameters_callback(validate)
    node.add_post_set_parameters_callback(commit)


def _plain(value: Any) -> Any:
    return list(value) if hasattr(value, '__len__') and not isinstance(value, str) else value
