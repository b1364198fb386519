"""The ``sim`` detector backend: GLIP's stand-in in simulation, from the semantic sensor.

It sees what the camera sees: the bridge's per-pixel instance ids (with each instance's
category and room) and depth of the same frame. Each prompt phrase is grounded to the visible
instances by text similarity between the phrase and the instance's category name (cosine of
all-MiniLM-L6-v2 embeddings), so a user's synonym ("couch" for ``sofa``) or an unseen name
works as with a language-grounded detector, and unrelated names ("laptop") find nothing.

Score model (all constants below are documented assumptions, not fitted to any split)::

    score = 0.9 · q_area · q_dist · q_occ · f_text  (+ N(0, score_sigma) unless perfect)

- ``q_area`` = clip(0.55 + 0.15·log10(n / 100), 0.55, 1): n, the instance's visible pixels
  scaled to a 640x480 image (100 px -> 0.55, 10^4 px -> 0.85, 10^5 px -> 1); under
  ``min_pixels`` nothing is reported. Small objects are what open-vocabulary detectors miss.
- ``q_dist`` = 1 up to 2 m, then -0.05 per metre (5 m -> 0.85); distance: mean depth of the
  instance's pixels within range, 1.5 x the range when none is.
- ``q_occ`` = 1 − 0.5·o, o: the fraction of the instance's box covered by nearer objects,
  + 0.2 when the box touches the image border (truncated).
- ``f_text`` = 0.85 + 0.15·(s − m)/(1 − m) for phrase–category similarity s ≥ m
  (``match_similarity``); a phrase is grounded to every instance whose category it matches.

Noise model (off with ``perfect``; its rates are one of the named levels of
:data:`NOISE_LEVELS`, ``perfect``, ``paper`` (fitted, see :data:`PAPER_SCALE`) and ``harsh``,
docs/perception.md#noise-levels), seeded by (seed, house, instance) for what an instance *is*
to the detector — fixed for the whole episode, as a real detector's errors on one object are —
and by (seed, house, instance, frame stamp) for flicker:

- ``blind_rate``: the instance is never detected;
- ``confusion_rate``: it is reported under the prompt phrase most similar to its category
  that does not match it (a stool as "toilet", a lounge as "living room");
- ``hallucination_rate``: it is also reported as a random other phrase (a false positive);
- ``miss_rate``: per frame, a detection is dropped.

Rooms: GLIP sees a room from its appearance, not from a map. One box per visible room, over
the pixels of its floor, walls, ceiling and the furniture in it (what the camera sees of the
room), grounded to the room phrases the same way, scored 0.9 · clip(0.65 + 1.4·a, 0.65, 1) ·
f_text with a the room's fraction of the image: a room glimpsed through a doorway gives a small
box with a low score (under the paper's 0.61 threshold below about 2% of the image). Errors:

- rooms under 1% of the image are not reported; a **glimpse** (a < ``room_glimpse_fraction``,
  10%) is missed with a probability that falls linearly from 1 at 1% to ``miss_rate`` at 10%;
  larger rooms are missed per frame at ``miss_rate``;
- ``confusion_rate`` per room for the whole episode, as for objects;
- **look-alikes**: per frame, with probability ``lookalike_rate`` (twice that for a glimpse),
  a room is reported as the type it is most often mistaken for (:data:`LOOKALIKE`: bedroom /
  living room, living room / lounge, bathroom / laundry room, kitchen / dining room, office /
  bedroom, gym / lounge), with the score it would have had.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from esc.config import param
from esc.perception.detection import DETECTORS, Detection, DetectorError, SemanticFrame
from esc.text import PhraseEmbedder, TextModelError

if TYPE_CHECKING:
    from esc.perception.config import PerceptionConfig

STRUCTURE = frozenset({"floor", "wall", "ceiling"})
# The room type each is most often mistaken for, by appearance (a documented assumption: rooms
# of similar furniture and size; GLIP's room errors near doorways and in open-plan spaces).
LOOKALIKE = {"bedroom": "living room", "living room": "lounge", "lounge": "living room",
             "bathroom": "laundry room", "laundry room": "bathroom", "kitchen": "dining room",
             "dining room": "kitchen", "office room": "bedroom", "gym": "lounge"}
ROOM_MIN_FRACTION = 0.01  # rooms under this fraction of the image are never reported
BASE_SCORE = 0.9
REFERENCE_PIXELS = 640 * 480


@dataclass(frozen=True)
class SimNoise:
    """Error rates of the simulated detector (probabilities in [0, 1])."""

    perfect: bool = False
    seed: int = 0
    match_similarity: float = 0.7
    blind_rate: float = 0.08
    confusion_rate: float = 0.06
    hallucination_rate: float = 0.04
    miss_rate: float = 0.15
    score_sigma: float = 0.05
    min_pixels: int = 60
    lookalike_rate: float = 0.10
    room_glimpse_fraction: float = 0.10
    level: str = "custom"

    def scaled(self, misses: float, false_positives: float, name: str) -> SimNoise:
        """These rates with the miss side (``blind_rate``, ``miss_rate``) multiplied by
        ``misses`` and the false-positive side (``confusion_rate``, ``hallucination_rate``,
        ``lookalike_rate``) by ``false_positives``, each capped at 1 (0.5 for look-alikes)."""
        return replace(self, level=name,
                       blind_rate=min(1.0, self.blind_rate * misses),
                       miss_rate=min(1.0, self.miss_rate * misses),
                       confusion_rate=min(1.0, self.confusion_rate * false_positives),
                       hallucination_rate=min(1.0, self.hallucination_rate * false_positives),
                       lookalike_rate=min(0.5, self.lookalike_rate * false_positives))


# The named noise levels (docs/perception.md#noise-levels: sources and fit). One shape of
# errors, SimNoise's defaults (a documented assumption: misses outnumber false positives), is
# scaled as a whole by one number per level. PAPER_SCALE is fitted by ``esc calibrate`` on the
# ``calib`` houses (neither val nor test) so that the share of ESC's failed episodes that are
# detection failures matches the paper's table 4 (HM3D: 40.8 of 60.9 points, 67%): measured
# 2026-12-18, 30 episodes per scale, share 0% at 1, 57% (4 of 7) at 2, 85% (11 of 13) at 3,
# interpolated to 2.359. The re-fit on the home profile's calib houses (2026-12-18) reached
# no bracket up to scale 4 (shares 12-47%: exploration and planning failures dominate there),
# so the detector keeps this scale (docs/perception.md). ``harsh`` is 1.5 times ``paper``
# (twice would leave 11% per-frame recall: a detector that sees almost nothing). The score
# jitter is not scaled.
BASE_NOISE = SimNoise(level="base")
PAPER_SCALE = 2.36
HARSH_FACTOR = 1.5
NOISE_LEVELS: dict[str, SimNoise] = {
    "perfect": SimNoise(perfect=True, blind_rate=0.0, confusion_rate=0.0, hallucination_rate=0.0,
                        miss_rate=0.0, score_sigma=0.0, lookalike_rate=0.0, level="perfect"),
    "paper": BASE_NOISE.scaled(PAPER_SCALE, PAPER_SCALE, "paper"),
    "harsh": BASE_NOISE.scaled(HARSH_FACTOR * PAPER_SCALE, HARSH_FACTOR * PAPER_SCALE, "harsh"),
}


def noise_level(name: str, seed: int = 0) -> SimNoise:
    """The noise level ``name`` (one of :data:`NOISE_LEVELS`) with ``seed``.

    :raises ValueError: an unknown level, naming the known ones.
    """
    if name not in NOISE_LEVELS:
        raise ValueError(f"unknown noise level {name!r}; one of {', '.join(NOISE_LEVELS)}")
    return replace(NOISE_LEVELS[name], seed=seed)


_N = SimNoise()
_FROM = "-1: the noise level's value"
_RATES = ("blind_rate", "confusion_rate", "hallucination_rate", "miss_rate", "score_sigma",
          "lookalike_rate")


@dataclass(frozen=True)
class SimSettings:
    """The ``sim`` backend's settings: perception_node's parameters ``sim.*``."""

    noise: str = param("paper", "Noise level (docs/perception.md#noise-levels): perfect "
                       "(none), paper (fitted to the paper's table-4 share of detection "
                       "failures), harsh (every rate 1.5x paper). The sim.*_rate parameters "
                       "below override single rates of it.", choices=tuple(NOISE_LEVELS))
    seed: int = param(0, "Seed of the noise model.", min=0, max=2**31 - 1)
    match_similarity: float = param(
        _N.match_similarity, "Phrase-category cosine similarity (MiniLM) from which a phrase "
        "grounds to an instance.", min=0.0, max=1.0)
    blind_rate: float = param(-1.0, f"Fraction of instances never detected ({_FROM}).",
                              min=-1.0, max=1.0)
    confusion_rate: float = param(-1.0, "Fraction of instances and rooms reported under the "
                                  f"wrong phrase ({_FROM}).", min=-1.0, max=1.0)
    hallucination_rate: float = param(
        -1.0, f"Fraction of instances also reported as a random other phrase ({_FROM}).",
        min=-1.0, max=1.0)
    miss_rate: float = param(-1.0, f"Per-frame miss probability ({_FROM}).",
                             min=-1.0, max=1.0)
    score_sigma: float = param(-1.0, f"Score noise, std ({_FROM}).", min=-1.0, max=1.0)
    min_pixels: int = param(_N.min_pixels, "Smallest detectable region (pixels of a 640x480 "
                            "image).", min=1, max=100000)
    lookalike_rate: float = param(-1.0, "Per-frame probability that a room is reported as the "
                                  f"type it looks like (doubled for a glimpse; {_FROM}).",
                                  min=-1.0, max=0.5)
    depth_max_m: float = param(5.0, "The camera's depth range.", unit="m", min=0.5, max=100.0)

    def noise_model(self) -> SimNoise:
        """The noise model: the level ``noise`` with every rate setting that is not -1 in
        place of the level's (then named ``custom``)."""
        base = replace(noise_level(self.noise, self.seed),
                       match_similarity=self.match_similarity, min_pixels=self.min_pixels)
        if all(getattr(self, name) < 0.0 for name in _RATES):
            return base

        def rate(name: str) -> float:
            v = float(getattr(self, name))
            return v if v >= 0.0 else float(getattr(base, name))

        # a rate given by hand: no longer the named level (nor perfect)
        return replace(base, level="custom", perfect=False, blind_rate=rate("blind_rate"),
                       confusion_rate=rate("confusion_rate"),
                       hallucination_rate=rate("hallucination_rate"),
                       miss_rate=rate("miss_rate"), score_sigma=rate("score_sigma"),
                       lookalike_rate=rate("lookalike_rate"))

    @staticmethod
    def of(noise: SimNoise) -> SimSettings:
        """The settings that give ``noise``: its level, and every rate when it is ``custom``
        (rates set by hand).

        :raises ValueError: a perfect model with rates of its own (no settings give it).
        """
        base = SimSettings(seed=noise.seed, match_similarity=noise.match_similarity,
                           min_pixels=noise.min_pixels)
        if noise.level in NOISE_LEVELS and noise == noise_level(noise.level, noise.seed):
            return replace(base, noise=noise.level)
        if noise.perfect:
            raise ValueError("a perfect noise model with custom rates has no parameters")
        return replace(base, noise="paper", blind_rate=noise.blind_rate,
                       confusion_rate=noise.confusion_rate,
                       hallucination_rate=noise.hallucination_rate, miss_rate=noise.miss_rate,
                       score_sigma=noise.score_sigma, lookalike_rate=noise.lookalike_rate)


def noise_parameters(noise: SimNoise) -> dict[str, object]:
    """perception_node parameters that give ``noise`` (:meth:`SimSettings.of`): ``sim.noise``,
    ``sim.seed``, ``sim.match_similarity``, ``sim.min_pixels`` and, when it is ``custom``, every
    rate."""
    settings = SimSettings.of(noise)
    names = ["noise", "seed", "match_similarity", "min_pixels",
             *(r for r in _RATES if getattr(settings, r) >= 0.0)]
    return {f"sim.{name}": getattr(settings, name) for name in names}


def area_quality(pixels: float) -> float:
    """``q_area`` of a region of ``pixels`` (640x480-equivalent)."""
    return float(np.clip(0.55 + 0.15 * math.log10(max(pixels, 1.0) / 100.0), 0.55, 1.0))


def distance_quality(distance_m: float) -> float:
    """``q_dist`` at ``distance_m`` metres."""
    return float(max(0.0, 1.0 - 0.05 * max(distance_m - 2.0, 0.0)))


def text_factor(similarity: float, match: float) -> float:
    """``f_text`` of a phrase–category cosine similarity (0 below ``match``)."""
    if similarity < match:
        return 0.0
    return 0.85 + 0.15 * min((similarity - match) / max(1.0 - match, 1e-6), 1.0)


@dataclass
class _Region:
    """One visible instance (or room) in a frame."""

    key: int
    pixels: int
    box: tuple[float, float, float, float]  # cx, cy, w, h
    slices: tuple[slice, slice]
    distance_m: float


def _unique_inverse(ids: npt.NDArray[np.int64]) -> tuple[npt.NDArray[np.int64],
                                                         npt.NDArray[np.int64]]:
    """``np.unique(ids, return_inverse=True)`` for instance ids (small non-negative
    integers) by a look-up table instead of a sort: the same keys and inverse."""
    flat = ids.ravel()
    if flat.size == 0 or int(flat.min()) < 0 or int(flat.max()) > 1 << 22:
        keys, inv = np.unique(ids, return_inverse=True)
        return keys.astype(np.int64), inv.ravel().astype(np.int64)
    present = np.zeros(int(flat.max()) + 1, bool)
    present[flat] = True
    keys = np.flatnonzero(present).astype(np.int64)
    lut = np.cumsum(present, dtype=np.int64) - 1
    return keys, lut[flat]


@DETECTORS.register("sim", help="reads the simulator's semantic sensor", config=SimSettings)
class SimDetector:
    """Grounding from the semantic sensor with a seeded GLIP-like noise model.

    :param embedder: phrase embeddings (all-MiniLM-L6-v2).
    :param noise: error rates; ``SimNoise(perfect=True)`` for ablations.
    :param max_depth_m: depth range of the camera, metres.
    """

    backend = "sim"
    needs_semantics = True

    @classmethod
    def from_config(cls, config: PerceptionConfig, settings: SimSettings) -> SimDetector:
        """The detector of perception_node's parameters ``sim.*`` (its noise model and depth
        range)."""
        try:
            return cls(PhraseEmbedder(), settings.noise_model(), settings.depth_max_m)
        except TextModelError as exc:
            raise DetectorError(str(exc)) from exc

    def __init__(self, embedder: PhraseEmbedder, noise: SimNoise | None = None,
                 max_depth_m: float = 5.0) -> None:
        self.embedder = embedder
        self.noise = noise or SimNoise()
        self.max_depth_m = max_depth_m
        self.model = "semantic sensor + all-MiniLM-L6-v2"

    # -- public ------------------------------------------------------------------------------
    def detect(self, rgb: npt.NDArray[np.uint8], phrases: Sequence[str],
               semantics: SemanticFrame | None = None, kind: str = "object"
               ) -> list[Detection]:
        """Detections of ``phrases`` (objects or rooms) in one frame; see the module doc."""
        if semantics is None:
            raise DetectorError("the sim backend needs the semantic sensor "
                                "(/sim/semantic/instances); run it with the sim bridge")
        ids = np.asarray(semantics.instance_ids)
        if ids.ndim != 2 or ids.shape != np.asarray(semantics.depth_m).shape:
            raise DetectorError(f"semantic frame {ids.shape} and depth "
                                f"{np.asarray(semantics.depth_m).shape} differ in size")
        if rgb.shape[:2] != ids.shape:
            raise DetectorError(f"colour frame {rgb.shape[:2]} and semantic frame {ids.shape} "
                                "differ in size")
        phrases = [p for p in phrases if p.strip()]
        if not phrases:
            return []
        if kind == "room":
            return self._rooms(phrases, semantics)
        if kind != "object":
            raise DetectorError(f"unknown prompt kind {kind!r} (object or room)")
        return self._objects(phrases, semantics)

    # -- regions -------------------------------------------------------------------------------
    def _regions(self, labels: npt.NDArray[np.int64], keys: npt.NDArray[np.int64],
                 depth: npt.NDArray[np.floating]) -> list[_Region]:
        """Pixels, box and distance of each label 1..len(keys) of a compact label image."""
        n = len(keys)
        flat = labels.ravel()
        counts = np.bincount(flat, minlength=n + 1)
        d = depth.ravel().astype(np.float64)
        valid = np.isfinite(d) & (d > 0) & (d < self.max_depth_m - 1e-3)
        sums = np.bincount(flat[valid], weights=d[valid], minlength=n + 1)
        nvalid = np.bincount(flat[valid], minlength=n + 1)
        out = []
        for k, sl in enumerate(ndimage.find_objects(labels), start=1):
            if sl is None or k > n:
                continue
            v, u = sl
            box = ((u.start + u.stop) / 2.0, (v.start + v.stop) / 2.0,
                   float(u.stop - u.start), float(v.stop - v.start))
            dist = sums[k] / nvalid[k] if nvalid[k] else 1.5 * self.max_depth_m
            out.append(_Region(int(keys[k - 1]), int(counts[k]), box, (v, u), float(dist)))
        return out

    def _occlusion(self, region: _Region, labels: npt.NDArray[np.int64],
                   depth: npt.NDArray[np.floating], objects: npt.NDArray[np.bool_],
                   label: int) -> float:
        v, u = region.slices
        lab, dep, obj = labels[v, u], depth[v, u], objects[v, u]
        nearer = obj & (lab != label) & (dep < region.distance_m - 0.05)
        o = float(nearer.sum()) / max(lab.size, 1)
        h, w = labels.shape
        if v.start == 0 or u.start == 0 or v.stop == h or u.stop == w:
            o += 0.2
        return min(o, 1.0)

    # -- objects -------------------------------------------------------------------------------
    def _objects(self, phrases: list[str], sem: SemanticFrame) -> list[Detection]:
        ids = np.asarray(sem.instance_ids).astype(np.int64)
        depth = np.asarray(sem.depth_m, np.float32)
        keys, inv = _unique_inverse(ids)
        labels = (inv.reshape(ids.shape) + 1).astype(np.int64)
        object_key = np.array([k != 0 and sem.categories.get(int(k), "") not in STRUCTURE
                               and int(k) in sem.categories for k in keys])
        objects = object_key[labels - 1]
        regions = [r for r in self._regions(labels, keys, depth) if object_key[
            int(np.searchsorted(keys, r.key))]]
        if not regions:
            return []
        categories = sorted({sem.categories[r.key] for r in regions})
        sim = self.embedder.similarity(phrases, categories)  # (P, C)
        scale = REFERENCE_PIXELS / float(ids.size)
        nz, out = self.noise, []
        for r in regions:
            n_ref = r.pixels * scale
            if n_ref < nz.min_pixels:
                continue
            c = categories.index(sem.categories[r.key])
            s = sim[:, c]
            labels_for = [(phrases[p], text_factor(float(s[p]), nz.match_similarity))
                          for p in range(len(phrases)) if s[p] >= nz.match_similarity]
            if not nz.perfect:
                labels_for = self._instance_noise(sem.house_seed, r.key, phrases, s,
                                                  labels_for)
            if not labels_for:
                continue
            label_idx = int(np.searchsorted(keys, r.key)) + 1
            q = (BASE_SCORE * area_quality(n_ref) * distance_quality(r.distance_m)
                 * (1.0 - 0.5 * self._occlusion(r, labels, depth, objects, label_idx)))
            for i, (phrase, f) in enumerate(labels_for):
                score = q * f
                if not nz.perfect:
                    rng = np.random.default_rng([nz.seed, sem.house_seed, r.key, i,
                                                 sem.stamp_ns % (1 << 62)])
                    if rng.random() < nz.miss_rate:
                        continue
                    score += rng.normal(0.0, nz.score_sigma)
                out.append(Detection(phrase, float(np.clip(score, 0.0, 1.0)), r.box, r.key))
        return out

    def _instance_noise(self, house: int, key: int, phrases: list[str],
                        s: npt.NDArray[np.float32], labels: list[tuple[str, float]]
                        ) -> list[tuple[str, float]]:
        """What this instance is to the detector for the whole episode."""
        nz = self.noise
        rng = np.random.default_rng([nz.seed, house, key, 7])
        blind, confused, hallucinated, pick = rng.random(4)
        if blind < nz.blind_rate:
            return []
        others = [p for p in range(len(phrases)) if s[p] < nz.match_similarity]
        if confused < nz.confusion_rate and others:
            best = max(others, key=lambda p: float(s[p]))
            labels = [(phrases[best], 0.9)]
        if hallucinated < nz.hallucination_rate and others:
            labels = [*labels, (phrases[others[int(pick * len(others))]], 0.8)]
        return labels

    # -- rooms ---------------------------------------------------------------------------------
    def _rooms(self, phrases: list[str], sem: SemanticFrame) -> list[Detection]:
        ids = np.asarray(sem.instance_ids).astype(np.int64)
        depth = np.asarray(sem.depth_m, np.float32)
        names = sorted({sem.rooms[k] for k, c in sem.categories.items()
                        if c in STRUCTURE and k in sem.rooms})
        if not names:
            return []
        room_of = np.zeros(int(max(sem.categories, default=0)) + 1, np.int64)
        types: dict[int, str] = {}
        for k, c in sem.categories.items():
            if c in STRUCTURE and k in sem.rooms:
                types[names.index(sem.rooms[k]) + 1] = sem.room_types.get(k, "")
        for k in sem.categories:  # the room's floor, walls, ceiling and furniture
            if sem.rooms.get(k) in names:
                room_of[k] = names.index(sem.rooms[k]) + 1
        safe = np.where((ids >= 0) & (ids < room_of.size), ids, 0)
        labels = room_of[safe]
        regions = self._regions(labels, np.arange(1, len(names) + 1), depth)
        room_types = sorted(set(types.values()))
        sim = self.embedder.similarity(phrases, room_types)
        nz, out = self.noise, []
        for r in regions:
            frac = r.pixels / float(ids.size)
            if frac < ROOM_MIN_FRACTION:
                continue
            s = sim[:, room_types.index(types[r.key])]
            matched = [(phrases[p], text_factor(float(s[p]), nz.match_similarity))
                       for p in range(len(phrases)) if s[p] >= nz.match_similarity]
            name_key = zlib.crc32(names[r.key - 1].encode())
            if not nz.perfect:
                rng = np.random.default_rng([nz.seed, sem.house_seed, name_key, 11])
                others = [p for p in range(len(phrases)) if s[p] < nz.match_similarity]
                if rng.random() < nz.confusion_rate and others:
                    matched = [(phrases[max(others, key=lambda p: float(s[p]))], 0.9)]
            q = BASE_SCORE * float(np.clip(0.65 + 1.4 * frac, 0.65, 1.0))
            glimpse = frac < nz.room_glimpse_fraction
            for i, (phrase, f) in enumerate(matched):
                score = q * f
                if not nz.perfect:
                    rng = np.random.default_rng([nz.seed, sem.house_seed, name_key, i,
                                                 sem.stamp_ns % (1 << 62)])
                    miss, swap, noise = rng.random(), rng.random(), rng.normal(0.0, 1.0)
                    if miss < self._room_miss(frac):
                        continue
                    phrase = self._lookalike(phrase, swap, glimpse, phrases)
                    score += noise * nz.score_sigma
                out.append(Detection(phrase, float(np.clip(score, 0.0, 1.0)), r.box, 0))
        return out

    def _room_miss(self, frac: float) -> float:
        """Per-frame miss probability of a room that fills ``frac`` of the image."""
        nz = self.noise
        lo, hi = ROOM_MIN_FRACTION, max(nz.room_glimpse_fraction, ROOM_MIN_FRACTION + 1e-6)
        t = float(np.clip((hi - frac) / (hi - lo), 0.0, 1.0))
        return nz.miss_rate + (1.0 - nz.miss_rate) * t

    def _lookalike(self, phrase: str, u: float, glimpse: bool, phrases: list[str]) -> str:
        """``phrase``, or with probability ``lookalike_rate`` (doubled for a glimpse) the
        phrase of the room type it is mistaken for, when the prompt has that one."""
        rate = self.noise.lookalike_rate * (2.0 if glimpse else 1.0)
        other = LOOKALIKE.get(phrase)
        if other is not None and other in phrases and u < rate:
            return other
        return phrase
