"""On-disk cache of prior tables, keyed by (backend, model, prompt version, goal, kind,
candidates): a cached table is served without loading any model.

One JSON file per table under ``<folder>/<2 hex>/<sha256>.json`` holding the key fields and the
scores; a file whose fields do not match its key (corrupt, edited) is ignored and rewritten.
Writes go to a temporary file first and are renamed into place (atomic on POSIX), so two
processes filling the same cache never read half a file.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path


def default_cache_dir() -> Path:
    """``$ESC_CACHE_DIR``, else ``$XDG_CACHE_HOME/esc/priors``, else ``~/.cache/esc/priors``."""
    if os.environ.get("ESC_CACHE_DIR"):
        return Path(os.environ["ESC_CACHE_DIR"]).expanduser()
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "esc" / "priors"


class PriorCache:
    """Prior tables on disk.

    :param folder: cache folder (created on first write).
    """

    def __init__(self, folder: str | Path | None = None) -> None:
        self.folder = Path(folder).expanduser() if folder else default_cache_dir()

    @staticmethod
    def _fields(backend: str, model: str, version: str, goal: str, kind: str,
                candidates: Sequence[str]) -> dict[str, object]:
        return {"backend": backend, "model": model, "prompt_version": version, "goal": goal,
                "kind": kind, "candidates": list(candidates)}

    def path(self, backend: str, model: str, version: str, goal: str, kind: str,
             candidates: Sequence[str]) -> Path:
        """Where a table lives."""
        key = json.dumps(self._fields(backend, model, version, goal, kind, candidates),
                         sort_keys=True)
        digest = hashlib.sha256(key.encode()).hexdigest()
        return self.folder / digest[:2] / f"{digest}.json"

    def get(self, backend: str, model: str, version: str, goal: str, kind: str,
            candidates: Sequence[str]) -> list[float] | None:
        """The cached scores, or None (missing, unreadable or not this key's)."""
        p = self.path(backend, model, version, goal, kind, candidates)
        try:
            record = json.loads(p.read_text())
        except (OSError, ValueError):
            return None
        want = self._fields(backend, model, version, goal, kind, candidates)
        if not isinstance(record, dict) or any(record.get(k) != v for k, v in want.items()):
            return None
        scores = record.get("scores")
        if (not isinstance(scores, list) or len(scores) != len(candidates)
                or not all(isinstance(s, (int, float)) and math.isfinite(s) and 0 <= s <= 1
                           for s in scores)):
            return None
        return [float(s) for s in scores]

    def put(self, backend: str, model: str, version: str, goal: str, kind: str,
            candidates: Sequence[str], scores: Sequence[float]) -> Path:
        """Store a table; returns its file."""
        p = self.path(backend, model, version, goal, kind, candidates)
        p.parent.mkdir(parents=True, exist_ok=True)
        record = {**self._fields(backend, model, version, goal, kind, candidates),
                  "scores": [float(s) for s in scores], "created": time.time()}
        fd, tmp = tempfile.mkstemp(dir=p.parent, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            json.dump(record, f, indent=1)
        os.replace(tmp, p)
        return p
