"""Implementations of the ``esc`` subcommands, one module per group (imported on use)."""

from __future__ import annotations

import json
from typing import Any


class UserError(Exception):
    """An error the user can fix; printed as one line."""


def emit_json(obj: dict[str, Any]) -> None:
    """Print ``obj`` as one JSON line (the last line of a ``--json`` command)."""
    print(json.dumps(obj, sort_keys=True))


def human_size(n: float) -> str:
    """Bytes in B, KiB, MiB or GiB."""
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.1f} GiB"
