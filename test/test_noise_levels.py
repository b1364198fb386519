"""The named noise levels: their rates as the detector realises them, their parameters, and
the fit of ``paper`` (esc calibrate's arithmetic) on literal numbers."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from esc.config import from_mapping
from esc.perception.calibration import PAPER_DETECTION_SHARE, detection_share, fit_scale
from esc.perception.config import PerceptionConfig
from esc.perception.detection import DETECTORS, SemanticFrame
from esc.perception.sim_detector import (
    BASE_NOISE,
    HARSH_FACTOR,
    NOISE_LEVELS,
    PAPER_SCALE,
    SimDetector,
    SimNoise,
    SimSettings,
    noise_level,
    noise_parameters,
)
from esc.text import PhraseEmbedder

H, W = 48, 64
TOILET, FLOOR, WALL = 5, 1000, 2000
CATS = {TOILET: "toilet", FLOOR: "floor", WALL: "wall"}
TYPES = {k: "bathroom" for k in CATS}
ROOMS = {k: "bathroom_1" for k in CATS}
RGB = np.zeros((H, W, 3), np.uint8)
N = 600


@pytest.fixture(scope="module")
def embedder() -> PhraseEmbedder:
    return PhraseEmbedder()


def _frame(house: int, stamp: int) -> SemanticFrame:
    ids = np.full((H, W), WALL, np.int32)
    ids[30:] = FLOOR
    ids[10:30, 20:40] = TOILET
    return SemanticFrame(ids, np.full((H, W), 2.0, np.float32), CATS, TYPES, ROOMS,
                         house_seed=house, stamp_ns=stamp)


def _within(observed: int, n: int, p: float) -> bool:
    """``observed`` of ``n`` is within 4 binomial standard deviations of ``p`` (exact 0 or n
    when p is 0 or 1)."""
    return abs(observed - n * p) <= 4.0 * math.sqrt(n * p * (1 - p)) + 1e-9


@pytest.mark.parametrize("level", sorted(NOISE_LEVELS))
def test_each_level_realises_its_rates(embedder: PhraseEmbedder, level: str) -> None:
    noise = noise_level(level, seed=2)
    det = SimDetector(embedder, noise)
    prompt = ["toilet", "sofa", "bed"]
    # Per instance (one toilet in each of N houses, one frame each): never seen (blind),
    # reported under another phrase (confusion) or also under a random one (hallucination).
    # The per-frame miss is switched off here to count the instance's fate alone.
    det.noise = replace(noise, miss_rate=0.0)
    per_house = [det.detect(RGB, prompt, _frame(h, 0)) for h in range(N)]
    blind = sum(not d for d in per_house)
    wrong = sum(any(x.label != "toilet" for x in d) and not any(x.label == "toilet" for x in d)
                for d in per_house)
    assert _within(blind, N, noise.blind_rate), (level, blind)
    seen = N - blind
    assert _within(wrong, seen, noise.confusion_rate), (level, wrong, seen)
    # Per frame: a toilet the detector does see, N frames: dropped at miss_rate.
    det.noise = noise
    house = next(h for h, d in enumerate(per_house) if [x.label for x in d] == ["toilet"])
    found = sum(any(x.label == "toilet" for x in det.detect(RGB, prompt, _frame(house, t)))
                for t in range(N))
    assert _within(N - found, N, noise.miss_rate), (level, N - found)


def test_levels_are_one_error_shape_scaled() -> None:
    perfect, paper, harsh = (NOISE_LEVELS[k] for k in ("perfect", "paper", "harsh"))
    assert perfect.perfect and perfect.blind_rate == perfect.miss_rate == 0.0
    assert paper.blind_rate == pytest.approx(BASE_NOISE.blind_rate * PAPER_SCALE)
    assert harsh.miss_rate == pytest.approx(min(1.0, HARSH_FACTOR * paper.miss_rate))
    assert harsh.confusion_rate == pytest.approx(min(1.0, HARSH_FACTOR * paper.confusion_rate))
    with pytest.raises(ValueError, match="one of perfect, paper, harsh"):
        noise_level("noisy")


def _noise(params: dict[str, object]) -> SimNoise:
    """The noise model perception_node builds from these parameters."""
    config = from_mapping(PerceptionConfig, params)
    return DETECTORS.settings("sim", config.backends).noise_model()


@pytest.mark.parametrize("level", ["perfect", "paper", "harsh"])
def test_node_parameters_give_the_level(level: str) -> None:
    noise = noise_level(level, seed=7)
    assert SimSettings(noise=level, seed=7).noise_model() == noise
    assert _noise({"sim.noise": level, "sim.seed": 7}) == noise
    assert noise_parameters(noise) == {"sim.noise": level, "sim.seed": 7,
                                       "sim.match_similarity": 0.7, "sim.min_pixels": 60}
    assert _noise(noise_parameters(noise)) == noise
    assert _noise({}) == noise_level("paper")  # no sim.* given: the defaults


def test_a_rate_by_hand_makes_a_custom_level() -> None:
    noise = SimSettings(noise="perfect", miss_rate=0.3).noise_model()
    assert (noise.level, noise.perfect, noise.miss_rate, noise.blind_rate) == \
        ("custom", False, 0.3, 0.0)
    params = noise_parameters(noise)
    assert params["sim.miss_rate"] == 0.3 and len(params) == 10
    assert _noise(params) == noise


def test_detection_share_and_the_fit_on_literal_numbers() -> None:
    recs = [{"success": True}, {"success": False, "failure": "detection"},
            {"success": False, "failure": "exploration"},
            {"success": False, "failure": "detection"}]
    assert detection_share(recs) == (pytest.approx(2 / 3), 2, 3)
    assert detection_share([{"success": True}]) == (None, 0, 0)
    assert PAPER_DETECTION_SHARE["esc"] == pytest.approx(0.67, abs=0.005)  # 40.8 / 60.9
    assert fit_scale([0.5, 1.0, 2.0], [0.4, 0.6, 0.8], 0.7) == (1.5, "interpolated between "
                                                                "1 and 2")
    assert fit_scale([1.0, 0.5], [None, 0.5], 0.7)[0] == 0.5  # None skipped, then nearest
    assert fit_scale([0.5, 1.0], [0.9, 1.0], 0.67)[0] == 0.5
    with pytest.raises(ValueError, match="no grid point"):
        fit_scale([1.0], [None], 0.67)


@pytest.mark.parametrize(("change", "message"), [
    ({"split": "val"}, "outside val and test"), ({"split": "test"}, "outside val and test"),
    ({"methods": ["gow"]}, "must include esc"), ({"scales": [0.0, 1.0]}, "positive")])
def test_calibrate_refuses_the_evaluation_splits_and_a_fit_without_esc(
        tmp_path: Path, change: dict[str, object], message: str) -> None:
    """Fitting on val or test would tune the benchmark to the numbers it reports."""
    import argparse

    from esc.commands import UserError
    from esc.commands.calibrate import cmd_calibrate

    args = argparse.Namespace(split="calib", scales=[1.0], methods=["esc"], episodes=1,
                              every=1, workers=1, size="64x48", sweep_houses=[300],
                              out=str(tmp_path), json=False)
    for k, v in change.items():
        setattr(args, k, v)
    with pytest.raises(UserError, match=message):
        cmd_calibrate(args)
    assert not any(tmp_path.iterdir())  # refused before anything ran


def test_the_command_line_offers_exactly_the_named_levels() -> None:
    from esc.cli import NOISE_LEVEL_NAMES

    assert tuple(NOISE_LEVELS) == NOISE_LEVEL_NAMES
