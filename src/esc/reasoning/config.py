"""Configuration of the reasoning node and ``esc prior``: the settings every prior backend
shares.

A backend's own settings are its own config class, registered with it
(``@PRIORS.register("chat", config=ChatSettings)``) and declared as the parameters
``<backend>.<field>`` (``chat.base_url``); they reach the node in
:attr:`ReasoningConfig.backends`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from esc.config import backend_settings, param
from esc.perception.prompts import MP3D_OBJECTS, ROOMS
from esc.registry import LazyNames

# The registry lives with the backend interface, which refers to this config: read lazily.
BACKENDS = LazyNames("esc.reasoning.backend:PRIORS")  # the prior backends' names (live)


@dataclass(frozen=True)
class ReasoningConfig:
    """Backend and candidates of the prior tables."""

    backend: str = param("embedding", "Prior backend (docs/extending.md adds one).",
                         choices=BACKENDS)
    model: str = param("", "deberta: model folder or hub id; chat: model name; table: file; "
                       "embedding: model folder (empty: the bundled all-MiniLM-L6-v2).")
    control_of: str = param("embedding", "constant/shuffled: the prior backend whose scores "
                            "the control keeps (with model); esc eval sets its --prior.",
                            choices=BACKENDS)
    object_candidates: tuple[str, ...] = param(MP3D_OBJECTS, "Objects to score (the goal "
                                               "itself is left out).")
    room_candidates: tuple[str, ...] = param(ROOMS, "Rooms to score.")
    device: str = param("auto", "deberta/embedding: torch device (auto = cuda if present).")
    local_files_only: bool = param(True, "deberta: never reach the hub (a hub id then "
                                   "resolves from the local cache only).")
    use_cache: bool = param(True, "Serve and store tables in the on-disk cache.")
    cache_dir: str = param("", "Cache folder (empty: $ESC_CACHE_DIR or ~/.cache/esc/priors).")
    backends: dict[str, Any] = field(default_factory=dict, metadata=backend_settings(BACKENDS))
