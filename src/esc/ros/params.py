"""Declare a node's ROS parameters from a config dataclass of :mod:`esc.config`.

Each field becomes one parameter with a ``ParameterDescriptor`` carrying its description, unit,
read-only flag and range; rclpy refuses values outside the range with a message. The values are
then validated once more by :func:`esc.config.from_mapping` (choices, finiteness) and returned as
the typed dataclass.

A config with a :func:`esc.config.backend_settings` field also gets the parameters of the
backends it names (its ``backend`` value; reasoning_node's ``control_of`` too), each under the
backend's name: ``sim.noise``, as Nav2 declares a plugin's parameters under the plugin's name.
Only the backends in use are declared: ``ros2 param list`` shows what takes effect, and a
plugin's settings cost nothing until it is chosen (docs/parameters.md lists them all).
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)
from rclpy.exceptions import ParameterException
from rclpy.node import Node

from esc.config import fields_of, from_mapping, named_backends, settings_field

T = TypeVar("T")


def _descriptor(default: Any, meta: Any) -> ParameterDescriptor:
    d = ParameterDescriptor(description=meta.full_description(), read_only=meta.read_only)
    if isinstance(default, bool):
        d.type = ParameterType.PARAMETER_BOOL
    elif isinstance(default, int):
        d.type = ParameterType.PARAMETER_INTEGER
        if meta.min is not None or meta.max is not None:
            d.integer_range = [
                IntegerRange(
                    from_value=int(meta.min if meta.min is not None else -(2**63)),
                    to_value=int(meta.max if meta.max is not None else 2**63 - 1),
                    step=0,
                )
            ]
    elif isinstance(default, float):
        d.type = ParameterType.PARAMETER_DOUBLE
        if meta.min is not None or meta.max is not None:
            d.floating_point_range = [
                FloatingPointRange(
                    from_value=float(meta.min if meta.min is not None else -1e308),
                    to_value=float(meta.max if meta.max is not None else 1e308),
                    step=0.0,
                )
            ]
    elif isinstance(default, str):
        d.type = ParameterType.PARAMETER_STRING
        if meta.choices:
            d.additional_constraints = "one of: " + ", ".join(meta.choices)
    elif isinstance(default, tuple):
        if all(isinstance(v, str) for v in default):
            d.type = ParameterType.PARAMETER_STRING_ARRAY
        elif all(isinstance(v, int) and not isinstance(v, bool) for v in default):
            d.type = ParameterType.PARAMETER_INTEGER_ARRAY
        else:
            d.type = ParameterType.PARAMETER_DOUBLE_ARRAY
    return d


def declare_config(node: Node, cls: type[T], prefix: str = "") -> T:
    """Declare one parameter per field of ``cls`` on ``node`` and return the filled config
    (a parameter already declared keeps its current value: a lifecycle node's re-configure).

    :param node: the node that owns the parameters.
    :param cls: a config dataclass declared with :func:`esc.config.param`.
    :param prefix: parameter name prefix, e.g. ``"camera."``.
    :raises ValueError: when a value given at launch violates the field's type or range.
    """
    config = _declare_fields(node, cls, prefix)
    found = settings_field(cls)
    if found is None:
        return config
    values = {name: getattr(config, name) for name, *_ in fields_of(cls)}
    settings = {entry.name: declare_config(node, entry.config, prefix + entry.prefix)
                for entry in named_backends(cls, values) if entry.config is not None}
    return dataclasses.replace(config, **{found[0]: settings})  # type: ignore[type-var]


def _declare_fields(node: Node, cls: type[T], prefix: str) -> T:
    values: dict[str, Any] = {}
    for name, default, meta, _type in fields_of(cls):
        value = list(default) if isinstance(default, tuple) else default
        if node.has_parameter(prefix + name):  # a lifecycle node configured again: the
            param = node.get_parameter(prefix + name)  # values set since
        else:
            try:
                param = node.declare_parameter(prefix + name, value, _descriptor(default, meta))
            except ParameterException as exc:
                raise ValueError(f"parameter {prefix + name}: {exc}") from None
        values[name] = param.value
    return from_mapping(cls, values)
