"""Configuration of the perception node: the settings every detector backend shares.

A backend's own settings are its own config class, registered with it
(``@DETECTORS.register("sim", config=SimSettings)``) and declared as the parameters
``<backend>.<field>`` (``sim.noise``); they reach the node in :attr:`PerceptionConfig.backends`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from esc.config import backend_settings, param
from esc.perception.prompts import MP3D_OBJECTS, ROOMS, THRESHOLD
from esc.registry import LazyNames

# The registry lives with the detector interface, which refers to this config: read lazily.
DETECTOR_NAMES = LazyNames("esc.perception.detection:DETECTORS")


@dataclass(frozen=True)
class PerceptionConfig:
    """Prompts, threshold and detector backend."""

    object_prompt: tuple[str, ...] = param(
        MP3D_OBJECTS, "Common indoor objects to ground; the goal is added when missing.")
    room_prompt: tuple[str, ...] = param(ROOMS, "Room types to ground.")
    threshold: float = param(THRESHOLD, "Minimum grounding score of a published detection "
                             "(the paper's GLIP threshold).", min=0.0, max=1.0)
    backend: str = param("sim", "Detector backend (docs/extending.md adds one).",
                         choices=DETECTOR_NAMES)
    model: str = param("", "Model of a learned backend: local folder or hub id (transformers: "
                       "e.g. IDEA-Research/grounding-dino-tiny).")
    device: str = param("auto", "Torch device of a learned backend (auto = cuda if present).")
    local_files_only: bool = param(True, "A learned backend never reaches the hub (a hub "
                                   "id then resolves from the local cache only).")
    backends: dict[str, Any] = field(default_factory=dict,
                                     metadata=backend_settings(DETECTOR_NAMES))
