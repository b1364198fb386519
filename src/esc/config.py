"""Typed component configuration with the metadata ROS parameters need.

Each component has one frozen dataclass whose fields are declared with :func:`param`, which
records a description, a unit and an allowed range. :mod:`esc.ros.params` declares one ROS
parameter per field (with a ``ParameterDescriptor`` whose ranges rclpy enforces) and builds the
dataclass back from the parameter values; :func:`from_mapping` does the same from a plain dict
(e.g. one node's ``ros__parameters`` section of a ROS parameter file), so the core can be
configured identically without ROS.

A node whose implementation is chosen from a registry (a detector or prior backend) also holds
the chosen implementation's own settings: :func:`backend_settings` marks that field, and the
parameters ``<backend>.<field>`` fill it (:func:`from_mapping` here, :mod:`esc.ros.params` on
a node), each backend's from the config class it registered (:meth:`Registry.register`).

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

from esc.registry import Entry, LazyNames, Registry

T = TypeVar("T")

_META_KEY = "esc_param"
_SETTINGS_KEY = "esc_backend_settings"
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

    def registry(self) -> Registry[Any] | None:
        """The registry the choices come from (given directly or as :class:`LazyNames`), or
        None for a fixed tuple."""
        if isinstance(self.choices, Registry):
            return self.choices
        if isinstance(self.choices, LazyNames):
            return self.choices.registry()
        return None

    def choices_text(self) -> str:
        """The allowed values as shown to users; each with its help when they come from a
        registry (``embedding (offline all-MiniLM-L6-v2), ...``)."""
        registry = self.registry()
        if registry is not None:
            return registry.describe()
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


def backend_settings(registry: Registry[Any] | LazyNames, chosen_by: str = "backend"
                     ) -> dict[str, Any]:
    """The metadata of the field that holds the backends' own settings: backend name -> the
    instance of the config class it registered (``{"sim": SimSettings(...)}``)::

        backends: dict[str, Any] = field(default_factory=dict,
                                         metadata=backend_settings(DETECTOR_NAMES))

    It is no parameter itself; its entries come from the parameters ``<backend>.<field>``
    (:func:`from_mapping`, :func:`esc.ros.params.declare_config`). A backend missing from it
    runs with its config's defaults (:meth:`Registry.settings`).

    :param registry: the backends.
    :param chosen_by: the parameter that names the backend in use (:func:`named_backends`).
    """
    return {_SETTINGS_KEY: (registry, chosen_by)}


def settings_field(cls: type) -> tuple[str, Registry[Any]] | None:
    """``(field name, registry)`` of the :func:`backend_settings` field of ``cls``, if any."""
    for f in dataclasses.fields(cls):
        found = f.metadata.get(_SETTINGS_KEY)
        if found is not None:
            registry = found[0]
            return f.name, registry.registry() if isinstance(registry, LazyNames) else registry
    return None


def named_backends(cls: type, values: Mapping[str, Any]) -> list[Entry[Any]]:
    """The backends in use, those with settings: the one the ``chosen_by`` parameter names in
    ``values`` (parameter values of ``cls``; defaults for those missing) and, when that one
    wraps another (its factory's ``wraps`` attribute names the parameter that chooses the
    wrapped one, as the ``constant`` control's ``control_of``), the wrapped one, and so on.
    A node declares the parameters of these."""
    found = next((f.metadata[_SETTINGS_KEY] for f in dataclasses.fields(cls)
                  if _SETTINGS_KEY in f.metadata), None)
    if found is None:
        return []
    registry = found[0].registry() if isinstance(found[0], LazyNames) else found[0]
    defaults = {name: default for name, default, _, _ in fields_of(cls)}
    out: dict[str, Entry[Any]] = {}
    field: str | None = found[1]
    seen: set[str] = set()
    while field and field not in seen:
        seen.add(field)
        name = values.get(field, defaults.get(field))
        if not isinstance(name, str) or name not in registry:
            break
        entry = registry.entry(name)
        if entry.config is not None:
            out.setdefault(name, entry)
        wraps = getattr(entry.value, "wraps", None)
        field = wraps if isinstance(wraps, str) else None
    return list(out.values())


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

    A key ``<backend>.<field>`` (``sim.noise``) is a field of that backend's settings, when
    ``cls`` has a :func:`backend_settings` field and the backend registered a config; every
    such backend given a value gets its settings object, the others keep their defaults.

    :param cls: a dataclass whose fields were declared with :func:`param`.
    :param values: overrides; missing fields keep their defaults.
    :param strict: refuse keys that are not fields of ``cls`` (nor of a backend's settings).
    :raises ValueError: for an unknown key (when strict) or a value out of type or range.
    """
    known = {name: (default, meta) for name, default, meta, _ in fields_of(cls)}
    found = settings_field(cls)
    per_backend: dict[str, dict[str, Any]] = {}
    if found is not None:
        for key, value in values.items():
            head, dot, rest = key.partition(".")
            if dot and key not in known and head in found[1] and found[1].config(head):
                per_backend.setdefault(head, {})[rest] = value
    if strict:
        unknown = sorted(k for k in set(values) - set(known)
                         if k.partition(".")[0] not in per_backend)
        if unknown:
            raise ValueError(
                f"unknown parameter(s) for {cls.__name__}: {', '.join(unknown)}; "
                f"known: {', '.join(sorted(known))}"
                + (f" and <backend>.<setting> of {', '.join(e.name for e in found[1].configured())}"
                   if found is not None else "")
            )
    kwargs: dict[str, Any] = {
        name: check_value(name, values[name], default, meta)
        for name, (default, meta) in known.items()
        if name in values
    }
    if found is not None and per_backend:
        settings: dict[str, Any] = {}
        for backend, sub in per_backend.items():
            config_cls = found[1].config(backend)
            assert config_cls is not None
            try:
                settings[backend] = from_mapping(config_cls, sub, strict=strict)
            except ValueError as exc:
                raise ValueError(f"{backend}.{exc}" if not str(exc).startswith("unknown")
                                 else f"{backend}: {exc}") from None
        kwargs[found[0]] = settings
    return cls(**kwargs)


def to_mapping(config: Any) -> dict[str, ParamValue]:
    """The parameter values of a config instance, lists as lists (for YAML)."""
    out: dict[str, ParamValue] = {}
    for name, _default, _meta, _type in fields_of(type(config)):
        value = getattr(config, name)
        out[name] = list(value) if isinstance(value, tuple) else value
    return out
