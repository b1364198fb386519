"""Import ROS message classes by their type names (``pkg/msg/Name``)."""

from __future__ import annotations

import importlib
from typing import Any


class UnknownTypeError(LookupError):
    """A message type whose Python module is not installed."""


def message_class(type_name: str) -> Any:
    """The generated Python class of a ROS interface type.

    :param type_name: ``pkg/msg/Name`` (also ``pkg/srv/Name``, ``pkg/action/Name``).
    :raises UnknownTypeError: when the name is malformed or the package is not installed.
    """
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] not in ("msg", "srv", "action") or not all(parts):
        raise UnknownTypeError(f"{type_name!r} is not a ROS type name like 'std_msgs/msg/String'")
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError:
        raise UnknownTypeError(f"type {type_name!r}: package {pkg!r} is not installed") from None
    try:
        return getattr(module, name)
    except AttributeError:
        raise UnknownTypeError(f"type {type_name!r}: {pkg} has no {kind} {name!r}") from None


def type_name_of(msg_class: Any) -> str:
    """``pkg/msg/Name`` of a generated message class."""
    module = msg_class.__module__.split(".")
    return f"{module[0]}/{module[1]}/{msg_class.__name__}"


def detection_classes() -> tuple[Any, Any, Any]:
    """``Detection2DArray``, ``Detection2D`` and ``ObjectHypothesisWithPose`` of the type the
    graph uses for detections (:data:`esc.topics.DETECTIONS_TYPE`: vision_msgs when installed)."""
    from esc.topics import DETECTIONS_TYPE

    pkg = DETECTIONS_TYPE.split("/")[0]
    return (message_class(DETECTIONS_TYPE), message_class(f"{pkg}/msg/Detection2D"),
            message_class(f"{pkg}/msg/ObjectHypothesisWithPose"))
