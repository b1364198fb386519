"""How good the simulated detector is, frame by frame, against the semantic sensor's truth.

On the frames of the mapping sweep (see :mod:`esc.mapping.evaluate`), with the paper's object
prompt (every catalogue category) and threshold:

- precision: detections whose phrase is their instance's category / all detections kept;
- recall: visible objects (at least ``visible_pixels`` pixels of a 640x480-equivalent image,
  some of it within the depth range) that have a detection with their category / visible objects;
- the goal-relevant errors: confusions (an instance reported under another category) and
  hallucinations per frame.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from esc.mapping.evaluate import sweep_points
from esc.perception.detection import SemanticFrame
from esc.perception.prompts import THRESHOLD
from esc.perception.sim_detector import REFERENCE_PIXELS, STRUCTURE, SimDetector, SimNoise
from esc.sim.config import SimConfig
from esc.sim.house import generate_house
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

    @property
    def precision(self) -> float:
        """Correct detections / detections kept."""
        return self.correct / max(self.kept, 1)

    @property
    def recall(self) -> float:
        """Visible objects detected under their category / visible objects."""
        return self.found / max(self.visible, 1)


def detector_quality(seed: int, noise: SimNoise, width: int = 320, height: int = 240,
                     spacing_m: float = 2.5, visible_pixels: int = 1000) -> DetectorQuality:
    """Run the sim detector on a sweep of house ``seed`` and count what it gets right."""
    house = generate_house(seed)
    sim = SimConfig(house_seed=seed, image_width=width, image_height=height)
    truth = NavGrid.from_house(house, robot_radius=sim.robot_radius_m)
    world = World(sim, house)
    detector = SimDetector(PhraseEmbedder(), noise, sim.depth_max_m)
    cats = {i.id: i.category for i in world.instances.values()}
    types = {i.id: i.room_type for i in world.instances.values()}
    rooms = {i.id: i.room for i in world.instances.values()}
    phrases = sorted({o.category for o in house.objects})
    q = DetectorQuality()
    scale = REFERENCE_PIXELS / float(width * height)
    try:
        for x, y in sweep_points(house, truth, spacing_m):
            world.pose = (x, y, 0.0)
            for _ in range(12):
                world.step(0.0, math.radians(30))
                rgb, depth, ids = world.render()
                frame = SemanticFrame(ids, depth, cats, types, rooms, seed, q.frames)
                t0 = time.perf_counter()
                dets = [d for d in detector.detect(rgb, phrases, frame)
                        if d.score >= THRESHOLD]
                q.detect_ms.append(1000 * (time.perf_counter() - t0))
                q.frames += 1
                q.kept += len(dets)
                q.correct += sum(cats.get(d.instance_id) == d.label for d in dets)
                found = {d.instance_id for d in dets if cats.get(d.instance_id) == d.label}
                keys, counts = np.unique(ids, return_counts=True)
                for k, n in zip(keys.tolist(), counts.tolist(), strict=True):
                    if k not in cats or cats[k] in STRUCTURE or n * scale < visible_pixels:
                        continue
                    if not np.any(depth[ids == k] < sim.depth_max_m - 1e-3):
                        continue  # beyond the depth range
                    q.visible += 1
                    q.found += k in found
    finally:
        world.close()
    return q
