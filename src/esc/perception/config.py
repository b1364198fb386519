"""Configuration of the perception node."""

from __future__ import annotations

from dataclasses import dataclass

from esc.config import param
from esc.perception.detection import DETECTORS
from esc.perception.prompts import MP3D_OBJECTS, ROOMS, THRESHOLD
from esc.perception.sim_detector import SimNoise

_N = SimNoise()


@dataclass(frozen=True)
class PerceptionConfig:
    """Prompts, threshold and detector backend."""

    object_prompt: tuple[str, ...] = param(
        MP3D_OBJECTS, "Common indoor objects to ground; the goal is added when missing.")
    room_prompt: tuple[str, ...] = param(ROOMS, "Room types to ground.")
    threshold: float = param(THRESHOLD, "Minimum grounding score of a published detection "
                             "(the paper's GLIP threshold).", min=0.0, max=1.0)
    backend: str = param("sim", "Detector backend (docs/extending.md adds one).",
                         choices=DETECTORS)
    model: str = param("", "transformers backend: local folder or hub id of the detector "
                       "(e.g. IDEA-Research/grounding-dino-tiny).")
    device: str = param("auto", "transformers backend: torch device (auto = cuda if present).")
    local_files_only: bool = param(True, "transformers backend: never reach the hub (a hub "
                                   "id then resolves from the local cache only).")
    depth_max_m: float = param(5.0, "sim backend: the camera's depth range.", unit="m",
                               min=0.5, max=100.0)
    sim_perfect: bool = param(False, "sim backend: no noise (ablations).")
    sim_seed: int = param(_N.seed, "sim backend: seed of the noise model.", min=0,
                          max=2**31 - 1)
    sim_match_similarity: float = param(
        _N.match_similarity, "sim backend: phrase-category cosine similarity (MiniLM) from "
        "which a phrase grounds to an instance.", min=0.0, max=1.0)
    sim_blind_rate: float = param(_N.blind_rate, "sim backend: fraction of instances never "
                                  "detected.", min=0.0, max=1.0)
    sim_confusion_rate: float = param(_N.confusion_rate, "sim backend: fraction of instances "
                                      "and rooms reported under the wrong phrase.",
                                      min=0.0, max=1.0)
    sim_hallucination_rate: float = param(
        _N.hallucination_rate, "sim backend: fraction of instances also reported as a random "
        "other phrase.", min=0.0, max=1.0)
    sim_miss_rate: float = param(_N.miss_rate, "sim backend: per-frame miss probability.",
                                 min=0.0, max=1.0)
    sim_score_sigma: float = param(_N.score_sigma, "sim backend: score noise (std).",
                                   min=0.0, max=1.0)
    sim_min_pixels: int = param(_N.min_pixels, "sim backend: smallest detectable region "
                                "(pixels of a 640x480 image).", min=1, max=100000)
    sim_lookalike_rate: float = param(_N.lookalike_rate, "sim backend: per-frame probability "
                                      "that a room is reported as the type it looks like "
                                      "(doubled for a glimpse).", min=0.0, max=0.5)

    def noise(self) -> SimNoise:
        """The sim backend's noise model (every ``sim_*`` parameter, by name)."""
        return SimNoise(perfect=self.sim_perfect, seed=self.sim_seed,
                        match_similarity=self.sim_match_similarity,
                        blind_rate=self.sim_blind_rate, confusion_rate=self.sim_confusion_rate,
                        hallucination_rate=self.sim_hallucination_rate,
                        miss_rate=self.sim_miss_rate, score_sigma=self.sim_score_sigma,
                        min_pixels=self.sim_min_pixels,
                        lookalike_rate=self.sim_lookalike_rate)
