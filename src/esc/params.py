"""ROS 2 parameter files (``node: {ros__parameters: {...}}``) read and checked without ROS.

The launcher hands the same file to every node with ``--params-file``; this module lets it
(and the tests) check the file before any node starts, so a typo is one clear error instead of
five nodes dying at once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


class ParamFileError(ValueError):
    """A parameter file that cannot be used, with a one-line reason."""


def load_param_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read a ROS 2 parameter file.

    :param path: YAML file in the ROS format: top-level keys are node names (``/**`` applies to
        every node), each holding a ``ros__parameters`` mapping.
    :return: node name → parameter mapping (nested mappings flattened with ``.``).
    :raises ParamFileError: when the file is missing, not YAML, or not in the ROS format.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ParamFileError(f"cannot read parameter file {p}: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParamFileError(f"{p} is not valid YAML: {exc}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ParamFileError(f"{p}: top level must map node names to ros__parameters")
    out: dict[str, dict[str, Any]] = {}
    for node, body in data.items():
        if not isinstance(body, dict) or "ros__parameters" not in body:
            raise ParamFileError(f"{p}: node {node!r} has no 'ros__parameters' mapping")
        params = body["ros__parameters"] or {}
        if not isinstance(params, dict):
            raise ParamFileError(f"{p}: {node}.ros__parameters must be a mapping")
        out[str(node)] = _flatten(params)
    return out


def _flatten(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in d.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def params_for(node_name: str, files: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The parameters a node gets from a loaded file: ``/**`` first, then its own section.

    :param node_name: node name without namespace, e.g. ``mapping_node``.
    """
    merged: dict[str, Any] = {}
    for key in ("/**", node_name, f"/{node_name}"):
        merged.update(files.get(key, {}))
    return merged
