"""Typed component configuration with the metadata ROS parameters need.

Each component has one frozen dataclass whose fields are declared with :func:`param`, which
records a description, a unit and an allowed range. :mod:`esc.ros.params` declares one ROS
parameter per field (with a ``ParameterDescriptor`` whose ranges rclpy enforces) and builds the
dataclass back from the parameter values; :func:`from_mapping` does the same from a plain dict
(e.g. one node's ``ros__parameters`` section of a ROS parameter file), so the core can be
configured identically without ROS.

Example
-------
>>> from dataclasses import dataclass
>>> @dataclass(frozen=True)
... class Cam:
...     width: int = param(640, "Image width.", unit="px", min=16, max=4096)
>>> from_mapping(Cam, {"width": 320}).width
320
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from esc.registry import Registry

T = TypeVar("T")

_META_KEY = "esc_param"
ParamValue = bool | int | float | str | list[str] | list[float] | list[int]


@dataclass(frozen=True)
class ParamMeta:
    """What a ROS parameter descriptor needs to know about a field.

    :param description: one sentence, shown by ``ros2 param describe``.
    :param unit: unit of the value (``m``, ``deg``, ``px``, ``Hz``, ...), empty when none.
    :param min: smallest allowed value (numbers only), ``None`` for no bound.
    :param max: largest allowed value (numbers only), ``None`` for no bound.
    :param choices: allowed values (strings only), empty for any: a tuple, or the
        :class:`esc.registry.Registry` of an extension point (read live, so an implementation
        registered later is allowed and listed too).
    :param read_only: true when the value cannot change after start-up.
    """

    description: str
    unit: str = ""
    min: float | None = None
    max: float | None = None
    choices: Collection[str] = ()
    read_only: bool = True

    def choices_text(self) -> str:
        """The allowed values as shown to users; each with its help when they come from a
        registry (``embedding (offline all-MiniLM-L6-v2), ...``)."""
        if isinstance(self.choices, Registry):
            return self.choices.describe()
        return ", ".join(self.choices)

    def full_description(self) -> str:
        """Description with unit and choices appended, as shown to users."""
        text = self.description
        if self.unit:
            text += f" [{self.unit}]"
        if self.choices:
            text += f" One of: {self.choices_text()}."
        return text


def param(
    default: Any,
    description: str,
    *,
    unit: str = "",
    min: float | None = None,  # noqa: A002 - mirrors the descriptor's wording
    max: float | None = None,  # noqa: A002
    choices: Collection[str] = (),
    read_only: bool = True,
) -> Any:
    """Declare a configuration field with its parameter metadata.

    Lists are given as tuples (frozen dataclasses need immutable defaults).
    """
    meta = ParamMeta(description, unit, min, max, choices, read_only)
    if isinstance(default, list):
        raise TypeError("use a tuple, not a list, as a parameter default")
    return dataclasses.field(default=default, metadata={_META_KEY: meta})


def fields_of(cls: type) -> list[tuple[str, Any, ParamMeta, Any]]:
    """``(name, default, meta, annotated type)`` of every :func:`param` field of ``cls``."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        meta = f.metadata.get(_META_KEY)
        if meta is None:
            continue
        out.append((f.name, f.default, meta, hints[f.name]))
    return out


def check_value(name: str, value: Any, default: Any, meta: ParamMeta) -> Any:
    """Validate one value against its field's default type and metadata.

    :return: the value, converted to the default's type (int to float, list to tuple).
    :raises ValueError: with a message naming the field, when the value is not allowed.
    """
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{name}: expected true or false, got {value!r}")
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{name}: expected an integer, got {value!r}")
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{name}: expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"{name}: expected a finite number, got {value!r}")
    elif isinstance(default, str):
        if not isinstance(value, str):
            raise ValueError(f"{name}: expected a string, got {value!r}")
        if meta.choices and value not in meta.choices:
            raise ValueError(f"{name}: {value!r} is not one of {', '.join(meta.choices)}")
    elif isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{name}: expected a list, got {value!r}")
        value = tuple(value)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if meta.min is not None and value < meta.min:
            raise ValueError(f"{name}: {value} is below the minimum {meta.min}")
        if meta.max is not None and value > meta.max:
            raise ValueError(f"{name}: {value} is above the maximum {meta.max}")
    return value


def from_mapping(cls: type[T], values: Mapping[str, Any], *, strict: bool = True) -> T:
    """Build a config dataclass from a mapping of field names to values.

    :param cls: a dataclass whose fields were declared with :func:`param`.
    :param values: overrides; missing fields keep their defaults.
    :param strict: refuse keys that are not fields of ``cls``.
    :raises ValueError: for an unknown key (when strict) or a value out of type or range.
    """
    known = {name: (default, meta) for name, default, meta, _ in fields_of(cls)}
    if strict:
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) for {cls.__name__}: {', '.join(unknown)}; "
                f"known: {', '.join(sorted(known))}"
            )
    kwargs = {
        name: check_value(name, values[name], default, meta)
        for name, (default, meta) in known.items()
        if name in values
    }
    return cls(**kwargs)


def to_mapping(config: Any) -> dict[str, ParamValue]:
    """The parameter values of a config instance, lists as lists (for YAML)."""
    out: dict[str, ParamValue] = {}
    for name, _default, _meta, _type in fields_of(type(config)):
        value = getattr(config, name)
        out[name] = list(value) if isinstance(value, tuple) else value
    return out
