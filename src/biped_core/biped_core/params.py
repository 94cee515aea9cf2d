"""Declarative, typed parameters: one schema feeds YAML validation, ``--set`` overrides and
ROS parameter declarations.

A config is a frozen dataclass whose fields are declared with :func:`param` (a leaf value with
description and range) or are nested config dataclasses (a dotted group). Values flow one way:
flat ``{'group.name': value}`` mapping -> :func:`build` (validated) -> frozen config object.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence, TypeVar, get_type_hints

from .errors import ConfigError

T = TypeVar('T')

_SPEC_KEY = 'biped_param'


@dataclass(frozen=True)
class ParamSpec:
    """Description and allowed range of one leaf parameter."""

    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None

    def allowed(self) -> str:
        if self.choices is not None:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.low is not None and self.high is not None:
            return f'in [{self.low}, {self.high}]'
        if self.low is not None:
            return f'>= {self.low}'
        if self.high is not None:
            return f'<= {self.high}'
        return 'any value of the declared type'


@dataclass(frozen=True)
class ParamInfo:
    """A flattened leaf: dotted name, Python type, default and spec."""

    name: str
    type: type
    default: Any
    spec: ParamSpec


def param(default: Any, description: str, low: float | None = None,
          high: float | None = None, choices: Sequence[str] | None = None) -> Any:
    """Declare a leaf parameter of a config dataclass."""
    spec = ParamSpec(description, low, high, tuple(choices) if choices is not None else None)
    if isinstance(default, list):
        default = tuple(default)
    return field(default=default, metadata={_SPEC_KEY: spec})


def schema(cls: type, prefix: str = '') -> list[ParamInfo]:
    """All leaf parameters of config class ``cls`` with dotted names."""
    out: list[ParamInfo] = []
    hints = get_type_hints(cls)
    for f in dataclasses.fields(cls):
        name = prefix + f.name
        ftype = hints[f.name]
        if dataclasses.is_dataclass(ftype):
            out.extend(schema(ftype, name + '.'))
            continue
        spec = f.metadata.get(_SPEC_KEY)
        if spec is None:
            raise TypeError(f'{cls.__name__}.{f.name} is not declared with param()')
        out.append(ParamInfo(name, _leaf_type(ftype), f.default, spec))
    return out


def _leaf_type(ftype: Any) -> type:
    if ftype in (bool, int, float, str):
        return ftype
    if getattr(ftype, '__origin__', None) is tuple:
        return list if ftype.__args__ == (str, ...) else tuple
    raise TypeError(f'unsupported parameter type {ftype!r}')


def check_value(info: ParamInfo, value: Any) -> Any:
    """Coerce ``value`` to the declared type of ``info`` and check its range.

    Ints are accepted for float parameters (YAML ``1`` for ``1.0``); bools are never numbers.
    """
    name, spec = info.name, info.spec
    if info.type is list:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ConfigError(f'parameter {name!r}: expected a list of strings, got {value!r}')
        return tuple(value)
    if info.type is tuple:
        # an empty default declares a list of any length (e.g. a schedule); else the
        # default's length is the only one allowed
        sized = len(info.default) > 0
        if not isinstance(value, (list, tuple)) or (sized and len(value) != len(info.default)):
            expected = f'{len(info.default)} numbers' if sized else 'numbers'
            raise ConfigError(f'parameter {name!r}: expected a list of {expected}, '
                              f'got {value!r}')
        return tuple(_check_number(name, spec, v) for v in value)
    if info.type is bool:
        if not isinstance(value, bool):
            raise ConfigError(f'parameter {name!r}: expected true or false, got {value!r}')
        return value
    if info.type is str:
        if not isinstance(value, str):
            raise ConfigError(f'parameter {name!r}: expected a string, got {value!r}')
        if spec.choices is not None and value not in spec.choices:
            raise ConfigError(f'parameter {name!r}: {value!r} is not allowed; '
                              f'must be {spec.allowed()}')
        return value
    if info.type is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f'parameter {name!r}: expected an integer, got {value!r}')
        return int(_check_number(name, spec, value))
    return _check_number(name, spec, value)


def _check_number(name: str, spec: ParamSpec, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'parameter {name!r}: expected a number, got {value!r}')
    v = float(value)
    if v != v or v in (float('inf'), float('-inf')):
        raise ConfigError(f'parameter {name!r}: {value!r} is not finite')
    if (spec.low is not None and v < spec.low) or (spec.high is not None and v > spec.high):
        raise ConfigError(f'parameter {name!r}: {value!r} is out of range; '
                          f'must be {spec.allowed()}')
    return v


def build(cls: type[T], values: Mapping[str, Any]) -> T:
    """Build a validated config of class ``cls`` from a flat dotted mapping.

    Missing keys take their defaults; unknown keys raise :class:`ConfigError` listing the
    valid names.
    """
    infos = {i.name: i for i in schema(cls)}
    unknown = sorted(set(values) - set(infos))
    if unknown:
        raise ConfigError(f'unknown parameter(s) {", ".join(unknown)} for {cls.__name__}; '
                          f'valid names: {", ".join(sorted(infos))}')
    checked = {k: check_value(infos[k], v) for k, v in values.items()}
    return _construct(cls, checked, '')


def _construct(cls: type[T], flat: Mapping[str, Any], prefix: str) -> T:
    hints = get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        name = prefix + f.name
        ftype = hints[f.name]
        if dataclasses.is_dataclass(ftype):
            kwargs[f.name] = _construct(ftype, flat, name + '.')
        elif name in flat:
            kwargs[f.name] = flat[name]
    return cls(**kwargs)


def flatten(config: Any, prefix: str = '') -> dict[str, Any]:
    """The flat dotted mapping of a config object (inverse of :func:`build`)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            out.update(flatten(value, prefix + f.name + '.'))
        else:
            out[prefix + f.name] = list(value) if isinstance(value, tuple) else value
    return out


def flatten_yaml(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Nested YAML dicts to dotted names, as ROS 2 does for ``ros__parameters``."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = prefix + str(key)
        if isinstance(value, Mapping):
            out.update(flatten_yaml(value, name + '.'))
        else:
            out[name] = value
    return out
