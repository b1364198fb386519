"""Configuration of the perception node."""

from __future__ import annotations

from dataclasses import dataclass

from esc.config import param
from esc.perception.prompts import MP3D_OBJECTS, ROOMS, THRESHOLD


@dataclass(frozen=True)
class PerceptionConfig:
    """Prompts, threshold and detector backend."""

    object_prompt: tuple[str, ...] = param(
        MP3D_OBJECTS, "Common indoor objects to ground; the goal is added when missing.")
    room_prompt: tuple[str, ...] = param(ROOMS, "Room types to ground.")
    threshold: float = param(THRESHOLD, "Minimum grounding score of a detection.",
                             min=0.0, max=1.0)
    backend: str = param("sim", "Detector backend.", choices=("sim", "transformers"))
    model: str = param("", "Local path or hub id of the transformers detector.")
