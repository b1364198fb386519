"""The sim detector on literal semantic frames, with the real all-MiniLM-L6-v2."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from esc.perception.detection import DetectorError, SemanticFrame
from esc.perception.sim_detector import (
    SimDetector,
    SimNoise,
    area_quality,
    distance_quality,
    text_factor,
)
from esc.sim.config import SimConfig
from esc.sim.house import Door, House, Room, build_walls
from esc.sim.world import World
from esc.text import PhraseEmbedder

H, W = 48, 64
TOILET, SOFA, STOOL, FLOOR, WALL, FLOOR2 = 5, 6, 7, 1000, 2000, 1001
CATS = {TOILET: "toilet", SOFA: "sofa", STOOL: "stool", FLOOR: "floor", WALL: "wall",
        FLOOR2: "floor"}
ROOM_TYPES = {TOILET: "bathroom", SOFA: "living room", STOOL: "bathroom", FLOOR: "bathroom",
              WALL: "bathroom", FLOOR2: "living room"}
ROOMS = {k: ("bathroom_1" if v == "bathroom" else "living_room_1")
         for k, v in ROOM_TYPES.items()}
PERFECT = SimNoise(perfect=True, min_pixels=10)


@pytest.fixture(scope="module")
def embedder() -> PhraseEmbedder:
    return PhraseEmbedder()


def frame(regions: dict[int, tuple[slice, slice]], depth_m: float = 2.0,
          stamp_ns: int = 0, depth: np.ndarray | None = None) -> SemanticFrame:
    """Walls above row 30, floor below, and the given instances on top."""
    ids = np.full((H, W), WALL, np.int32)
    ids[30:] = FLOOR
    for k, (rows, cols) in regions.items():
        ids[rows, cols] = k
    d = np.full((H, W), depth_m, np.float32) if depth is None else depth
    return SemanticFrame(ids, d, CATS, ROOM_TYPES, ROOMS, house_seed=3, stamp_ns=stamp_ns)


RGB = np.zeros((H, W, 3), np.uint8)
TOILET_BOX = {TOILET: (slice(10, 30), slice(20, 40))}


def test_exact_category_gives_its_pixel_box(embedder: PhraseEmbedder) -> None:
    det = SimDetector(embedder, PERFECT)
    out = det.detect(RGB, ["chair", "toilet", "sink"], frame(TOILET_BOX))
    assert [(d.label, d.instance_id) for d in out] == [("toilet", TOILET)]
    assert out[0].box == (30.0, 20.0, 20.0, 20.0)  # cx, cy, w, h of rows 10:30, cols 20:40
    assert 0.61 < out[0].score <= 1.0


def test_synonyms_ground_and_unrelated_names_do_not(embedder: PhraseEmbedder) -> None:
    det = SimDetector(embedder, PERFECT)
    sem = frame({SOFA: (slice(5, 25), slice(5, 30))})
    assert [d.label for d in det.detect(RGB, ["couch"], sem)] == ["couch"]
    assert det.detect(RGB, ["laptop", "refrigerator"], sem) == []
    both = {d.label: d.score for d in det.detect(RGB, ["sofa", "couch"], sem)}
    assert set(both) == {"sofa", "couch"} and both["sofa"] > both["couch"]


def test_floor_and_walls_are_not_objects(embedder: PhraseEmbedder) -> None:
    assert SimDetector(embedder, PERFECT).detect(RGB, ["floor", "wall"], frame({})) == []


def test_rooms_one_box_per_visible_room(embedder: PhraseEmbedder) -> None:
    det = SimDetector(embedder, PERFECT)
    sem = frame({FLOOR2: (slice(30, 48), slice(40, 64))})  # living room floor at the right
    out = {d.label: d for d in det.detect(RGB, ["bathroom", "living room", "kitchen"], sem,
                                          kind="room")}
    assert set(out) == {"bathroom", "living room"}
    assert out["living room"].box == (52.0, 39.0, 24.0, 18.0)
    assert out["bathroom"].box == (32.0, 24.0, 64.0, 48.0)
    assert out["bathroom"].score > out["living room"].score  # larger share of the image
    tiny = frame({FLOOR2: (slice(47, 48), slice(63, 64))})  # one pixel: under 1%
    labels = [d.label for d in det.detect(RGB, ["bathroom", "living room"], tiny, kind="room")]
    assert labels == ["bathroom"]


def test_score_falls_with_distance_area_and_occlusion(embedder: PhraseEmbedder) -> None:
    det = SimDetector(embedder, PERFECT)

    def score(sem: SemanticFrame) -> float:
        return det.detect(RGB, ["toilet"], sem)[0].score

    near, far = score(frame(TOILET_BOX, 1.5)), score(frame(TOILET_BOX, 4.5))
    small = score(frame({TOILET: (slice(15, 20), slice(25, 30))}))
    assert far < near and small < near
    depth = np.full((H, W), 2.0, np.float32)
    depth[20:30, 25:35] = 1.0  # a sofa in front of the toilet's lower middle
    occluded = score(frame({**TOILET_BOX, SOFA: (slice(20, 30), slice(25, 35))}, depth=depth))
    unoccluded = score(frame(TOILET_BOX))
    assert occluded < unoccluded
    assert area_quality(100) == pytest.approx(0.55) and area_quality(1e4) == pytest.approx(0.85)
    assert distance_quality(2.0) == 1.0 and distance_quality(5.0) == pytest.approx(0.85)
    assert text_factor(0.69, 0.7) == 0.0 and text_factor(1.0, 0.7) == pytest.approx(1.0)


def test_regions_under_min_pixels_are_not_detected(embedder: PhraseEmbedder) -> None:
    det = SimDetector(embedder, replace(PERFECT, min_pixels=10_000))  # 640x480-equivalent
    assert det.detect(RGB, ["toilet"], frame({TOILET: (slice(10, 15), slice(20, 25))})) == []


def test_noise_is_reproducible_and_flickers_per_frame(embedder: PhraseEmbedder) -> None:
    det = SimDetector(embedder, SimNoise(blind_rate=0, confusion_rate=0, hallucination_rate=0,
                                         miss_rate=0.5, min_pixels=10))
    runs = [[bool(det.detect(RGB, ["toilet"], frame(TOILET_BOX, stamp_ns=t))) for t in
             range(40)] for _ in range(2)]
    assert runs[0] == runs[1]
    assert 8 <= sum(runs[0]) <= 32  # about half the frames see it
    scores = {det.detect(RGB, ["toilet"], frame(TOILET_BOX, stamp_ns=t))[0].score
              for t in range(40) if runs[0][t]}
    assert len(scores) > 1  # score jitter


def test_each_error_kind(embedder: PhraseEmbedder) -> None:
    base = SimNoise(blind_rate=0, confusion_rate=0, hallucination_rate=0, miss_rate=0,
                    score_sigma=0, min_pixels=10)
    sem = frame(TOILET_BOX)
    phrases = ["toilet", "stool", "bed"]
    assert SimDetector(embedder, replace(base, blind_rate=1)).detect(RGB, phrases, sem) == []
    assert SimDetector(embedder, replace(base, miss_rate=1)).detect(RGB, phrases, sem) == []
    confused = SimDetector(embedder, replace(base, confusion_rate=1)).detect(RGB, phrases, sem)
    assert [d.label for d in confused] == ["stool"]  # the most similar other phrase
    extra = SimDetector(embedder, replace(base, hallucination_rate=1)).detect(RGB, phrases, sem)
    assert extra[0].label == "toilet" and len(extra) == 2
    rooms = SimDetector(embedder, replace(base, confusion_rate=1)).detect(
        RGB, ["bathroom", "kitchen"], sem, kind="room")
    assert [d.label for d in rooms] == ["kitchen"]


def test_instance_error_rates_match_their_parameters(embedder: PhraseEmbedder) -> None:
    det = SimDetector(embedder, SimNoise(blind_rate=0.3, miss_rate=0, min_pixels=10))
    seen = sum(bool(det._instance_noise(3, key, ["toilet"], np.array([1.0], np.float32),
                                        [("toilet", 1.0)])) for key in range(1, 401))
    assert 0.6 < seen / 400 < 0.8


def test_bad_frames_raise_clear_errors(embedder: PhraseEmbedder) -> None:
    det = SimDetector(embedder, PERFECT)
    with pytest.raises(DetectorError, match="semantic sensor"):
        det.detect(RGB, ["toilet"], None)
    with pytest.raises(DetectorError, match="differ in size"):
        det.detect(np.zeros((10, 10, 3), np.uint8), ["toilet"], frame(TOILET_BOX))
    with pytest.raises(DetectorError, match="kind"):
        det.detect(RGB, ["toilet"], frame(TOILET_BOX), kind="animal")
    assert det.detect(RGB, [], frame(TOILET_BOX)) == []


def two_room_house() -> House:
    """A bathroom (x 0..4) and a living room (x 4..8), a 0.9 m door between them at y 2."""
    bath = Room("bathroom_1", "bathroom", (0.0, 0.0, 4.0, 4.0), (0.8, 0.8, 0.85),
                (0.9, 0.9, 0.95))
    living = Room("living_room_1", "living room", (4.0, 0.0, 8.0, 4.0), (0.5, 0.4, 0.3),
                  (0.8, 0.7, 0.6))
    door = Door(("bathroom_1", "living_room_1"), "y", 4.0, 1.55, 2.45)
    return House(0, [bath, living], [door], build_walls([bath, living], [door]), [], (8.0, 4.0))


def _room_frame(world: World) -> tuple[np.ndarray, SemanticFrame]:
    rgb, depth, ids = world.render()
    inst = world.instances
    return rgb, SemanticFrame(ids, depth, {i: v.category for i, v in inst.items()},
                         {i: v.room_type for i, v in inst.items()},
                         {i: v.room for i, v in inst.items()}, house_seed=0, stamp_ns=0)


def test_a_room_seen_through_a_doorway_gives_a_small_low_box(embedder: PhraseEmbedder) -> None:
    world = World(SimConfig(image_width=160, image_height=120), two_room_house())
    try:
        det = SimDetector(embedder, SimNoise(perfect=True))
        phrases = ["bathroom", "living room", "kitchen"]
        world.place((1.5, 2.0, 0.0))  # in the bathroom, 2.5 m from the door, facing it
        rgb, sem = _room_frame(world)
        out = {d.label: d for d in det.detect(rgb, phrases, sem, kind="room")}
        assert set(out) == {"bathroom", "living room"}
        bath, living = out["bathroom"], out["living room"]
        assert living.box[2] < 0.25 * bath.box[2]  # the doorway's width of the image
        assert living.box[2] * living.box[3] < 0.2 * bath.box[2] * bath.box[3]
        assert living.score < bath.score and living.score < 0.8
        cx = living.box[0]
        assert abs(cx - 80) < 10  # the doorway is straight ahead
        world.place((6.0, 2.0, 0.0))  # in the living room, facing away from the door
        rgb, sem = _room_frame(world)
        assert {d.label for d in det.detect(rgb, phrases, sem, kind="room")} == {"living room"}
    finally:
        world.close()


def test_glimpses_are_missed_and_look_alikes_confused_at_their_rates(
        embedder: PhraseEmbedder) -> None:
    noise = SimNoise(seed=1, confusion_rate=0.0, miss_rate=0.1, lookalike_rate=0.1)
    det = SimDetector(embedder, noise)
    assert det._room_miss(0.01) == pytest.approx(1.0)
    assert det._room_miss(0.055) == pytest.approx(0.1 + 0.9 * 0.5)
    assert det._room_miss(0.5) == pytest.approx(0.1)
    # A living room filling the right quarter of the image, over 400 frames: reported as a
    # lounge (its look-alike) about 10% of the time it is reported at all.
    sem = [frame({FLOOR2: (slice(0, 48), slice(48, 64))}, stamp_ns=t) for t in range(400)]
    labels = [d.label for s in sem for d in det.detect(RGB, ["living room", "lounge"], s,
                                                       kind="room")
              if d.label in ("living room", "lounge")]
    lounge = labels.count("lounge") / len(labels)
    assert 0.9 * 400 * 0.8 < len(labels) < 400  # missed about 10% of the frames
    assert 0.06 < lounge < 0.14
