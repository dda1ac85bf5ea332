"""Parameter glue: declare a table of specs with descriptors, merge candidate changes."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)

if TYPE_CHECKING:
    from collections.abc import Iterable, Mapping

    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from vib_smoother_ros.params import ParamSpec, Value


def _type_of(value: Value) -> int:
    if isinstance(value, bool):
        return ParameterType.PARAMETER_BOOL
    if isinstance(value, int):
        return ParameterType.PARAMETER_INTEGER
    if isinstance(value, float):
        return ParameterType.PARAMETER_DOUBLE
    if isinstance(value, str):
        return ParameterType.PARAMETER_STRING
    return (ParameterType.PARAMETER_DOUBLE_ARRAY if isinstance(value[0], float)
            else ParameterType.PARAMETER_STRING_ARRAY)


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """A descriptor with description, unit, type, range (scalars) and read-only flag."""
    text = spec.description + (f' (one of: {", ".join(spec.choices)})' if spec.choices else '')
    d = ParameterDescriptor(description=text, read_only=spec.read_only,
                            type=_type_of(spec.default))
    if spec.lo is not None and isinstance(spec.default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi), step=0.0)]
    elif spec.lo is not None and isinstance(spec.default, int) and not isinstance(
            spec.default, bool):
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    return d


def declare_all(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Value]:
    """Declare every spec (file and ``-p`` overrides apply) and return the values."""
    values: dict[str, Value] = {}
    for spec in specs:
        default = list(spec.default) if isinstance(spec.default, tuple) else spec.default
        param = node.declare_parameter(spec.name, default, descriptor(spec))
        values[spec.name] = _plain(param.value)
    return values


def _plain(value: object) -> Value:
    if isinstance(value, list | tuple) or hasattr(value, 'tolist'):
        return tuple(value)  # type: ignore[arg-type]
    return value  # type: ignore[return-value]


def merged(current: Mapping[str, Value], changes: Iterable[Parameter], own: Iterable[str]
           ) -> dict[str, Value]:
    """The candidate configuration: current values with the changes to our own names applied."""
    names = set(own)
    out = dict(current)
    for p in changes:
        if p.name in names:
            out[p.name] = _plain(p.value)
    return out
