"""How good the simulated detector is, frame by frame, against the semantic sensor's truth.

On the frames of the mapping sweep (see :mod:`esc.eval.mapping_quality`), with the paper's object
prompt (every catalogue category) and threshold:

- precision: detections whose phrase is their instance's category / all detections kept;
- recall: visible objects (at least ``visible_pixels`` pixels of a 640x480-equivalent image,
  some of it within the depth range) that have a detection with their category / visible objects;
- the goal-relevant errors: confusions (an instance reported under another category) and
  hallucinations per frame.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from esc.eval.scenes import FrameMaker, sweep
from esc.perception.detection import SemanticFrame, kept_detections
from esc.perception.prompts import THRESHOLD
from esc.perception.sim_detector import REFERENCE_PIXELS, STRUCTURE, SimDetector, SimNoise
from esc.sim.config import SimConfig
from esc.sim.generate import generate_house
from esc.sim.navgrid import NavGrid
from esc.sim.world import World
from esc.text import PhraseEmbedder


@dataclass
class DetectorQuality:
    """Per-frame detection counts over a sweep."""

    frames: int = 0
    kept: int = 0
    correct: int = 0
    visible: int = 0
    found: int = 0
    detect_ms: list[float] = field(default_factory=list)
    visible_by_class: dict[str, int] = field(default_factory=dict)
    found_by_class: dict[str, int] = field(default_factory=dict)
    false_by_class: dict[str, int] = field(default_factory=dict)

    def add(self, other: DetectorQuality) -> None:
        """Add ``other``'s counts to these (several houses' sweeps)."""
        for name in ("frames", "kept", "correct", "visible", "found"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.detect_ms += other.detect_ms
        for mine, theirs in ((self.visible_by_class, other.visible_by_class),
                             (self.found_by_class, other.found_by_class),
                             (self.false_by_class, other.false_by_class)):
            for k, v in theirs.items():
                mine[k] = mine.get(k, 0) + v

    def class_recall(self, category: str) -> float | None:
        """Recall of ``category`` (None when it was never visible)."""
        n = self.visible_by_class.get(category, 0)
        return self.found_by_class.get(category, 0) / n if n else None

    def false_per_frame(self, category: str) -> float:
        """Detections labelled ``category`` on an instance of another category, per frame."""
        return self.false_by_class.get(category, 0) / max(self.frames, 1)

    @property
    def precision(self) -> float:
        """Correct detections / detections kept."""
        return self.correct / max(self.kept, 1)

    @property
    def recall(self) -> float:
        """Visible objects detected under their category / visible objects."""
        return self.found / max(self.visible, 1)


@dataclass
class SweepFrames:
    """The rendered frames of one house's sweep, kept to score several noise models on."""

    seed: int
    phrases: list[str]
    categories: dict[int, str]
    max_depth_m: float
    frames: list[tuple[npt.NDArray[np.uint8], SemanticFrame]]


def sweep_frames(seed: int, width: int = 320, height: int = 240, spacing_m: float = 2.5,
                 profile: str = "small") -> SweepFrames:
    """Render the sweep of house ``seed`` (of generator ``profile``): every ``spacing_m`` of
    every room, a full turn in 30° steps (the frames :func:`detector_quality` scores)."""
    house = generate_house(seed, profile=profile)
    sim = SimConfig(house_seed=seed, house_profile=profile, image_width=width,
                    image_height=height)
    truth = NavGrid.from_house(house, robot_radius=sim.robot_radius_m)
    world = World(sim, house)
    frame_of = FrameMaker(world)
    out = SweepFrames(seed, sorted({o.category for o in house.objects}), frame_of.categories,
                      sim.depth_max_m, [])
    try:
        for rgb, depth, ids in sweep(world, truth, spacing_m):
            out.frames.append((rgb, frame_of(ids, depth, len(out.frames))))
    finally:
        world.close()
    return out


def score_frames(sweep: SweepFrames, noise: SimNoise, visible_pixels: int = 1000,
                 embedder: PhraseEmbedder | None = None) -> DetectorQuality:
    """Run the sim detector with ``noise`` on ``sweep`` and count what it gets right."""
    detector = SimDetector(embedder or PhraseEmbedder(), noise, sweep.max_depth_m)
    cats = sweep.categories
    q = DetectorQuality()
    for rgb, frame in sweep.frames:
        ids, depth = np.asarray(frame.instance_ids), np.asarray(frame.depth_m)
        scale = REFERENCE_PIXELS / float(ids.size)
        t0 = time.perf_counter()
        dets = kept_detections(detector.detect(rgb, sweep.phrases, frame), THRESHOLD)
        q.detect_ms.append(1000 * (time.perf_counter() - t0))
        q.frames += 1
        q.kept += len(dets)
        q.correct += sum(cats.get(d.instance_id) == d.label for d in dets)
        found = {d.instance_id for d in dets if cats.get(d.instance_id) == d.label}
        for d in dets:
            if cats.get(d.instance_id) != d.label:
                q.false_by_class[d.label] = q.false_by_class.get(d.label, 0) + 1
        keys, counts = np.unique(ids, return_counts=True)
        for k, n in zip(keys.tolist(), counts.tolist(), strict=True):
            if k not in cats or cats[k] in STRUCTURE or n * scale < visible_pixels:
                continue
            if not np.any(depth[ids == k] < sweep.max_depth_m - 1e-3):
                continue  # beyond the depth range
            c = cats[k]
            q.visible += 1
            q.found += k in found
            q.visible_by_class[c] = q.visible_by_class.get(c, 0) + 1
            q.found_by_class[c] = q.found_by_class.get(c, 0) + (k in found)
    return q


def detector_quality(seed: int, noise: SimNoise, width: int = 320, height: int = 240,
                     spacing_m: float = 2.5, visible_pixels: int = 1000) -> DetectorQuality:
    """Run the sim detector on a sweep of house ``seed`` and count what it gets right."""
    return score_frames(sweep_frames(seed, width, height, spacing_m), noise, visible_pixels)
