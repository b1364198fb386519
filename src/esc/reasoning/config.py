"""Configuration of the reasoning node."""

from __future__ import annotations

from dataclasses import dataclass

from esc.config import param
from esc.perception.prompts import MP3D_OBJECTS, ROOMS


@dataclass(frozen=True)
class ReasoningConfig:
    """Backend and candidates of the prior tables."""

    backend: str = param(
        "uniform",
        "Prior backend. 'uniform' scores every candidate 0.5 (no commonsense).",
        choices=("uniform", "embedding", "deberta", "chat", "table"))
    model: str = param("", "Model path, hub id, endpoint model name or table file.")
    object_candidates: tuple[str, ...] = param(MP3D_OBJECTS, "Objects to score.")
    room_candidates: tuple[str, ...] = param(ROOMS, "Rooms to score.")
