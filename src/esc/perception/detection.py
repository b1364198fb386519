"""What every detector backend returns, and the interface they share.

Image frame: pixels, x to the right, y down, origin at the top-left corner of the top-left
pixel (as sensor_msgs/Image and vision_msgs/BoundingBox2D).

Backends are registered by name in :data:`DETECTORS`, each with its own settings class when it
has settings (``sim``: :class:`~esc.perception.sim_detector.SimSettings`, the parameters
``sim.*``); perception_node's ``backend`` parameter chooses one and :func:`make_detector` builds
it (docs/extending.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import numpy.typing as npt

from esc.registry import Registry

if TYPE_CHECKING:
    from esc.perception.config import PerceptionConfig


@dataclass(frozen=True)
class Detection:
    """One grounded region: a prompt phrase, a confidence and an axis-aligned box.

    :param label: the prompt phrase the region was grounded to (e.g. ``"toilet"``).
    :param score: confidence in [0, 1].
    :param box: ``(cx, cy, width, height)`` in pixels.
    :param instance_id: the simulator's instance id behind the region (sim backend only, for
        evaluation; 0 when unknown or a false positive). Never published.
    """

    label: str
    score: float
    box: tuple[float, float, float, float]
    instance_id: int = 0


@dataclass(frozen=True)
class SemanticFrame:
    """The simulator's semantic sensor for one frame (only the sim backend reads it).

    :param instance_ids: (H, W) int instance id per pixel, 0 for none (sky, out of the house).
    :param depth_m: (H, W) float32 z-depth in metres, NaN or >= max range where unknown.
    :param categories: instance id -> category (``"toilet"``, ``"floor"``, ``"wall"``, ...).
    :param room_types: instance id -> room type it belongs to (``"bathroom"``).
    :param rooms: instance id -> room name (``"bathroom_1"``).
    :param house_seed: the house, so that per-instance noise is fixed per house.
    :param stamp_ns: the frame's stamp, so that per-frame noise is reproducible.
    """

    instance_ids: npt.NDArray[np.integer]
    depth_m: npt.NDArray[np.floating]
    categories: dict[int, str]
    room_types: dict[int, str]
    rooms: dict[int, str]
    house_seed: int = 0
    stamp_ns: int = 0


class Detector(Protocol):
    """One interface for every backend: an RGB image and phrases in, labelled boxes out."""

    backend: str
    model: str

    def detect(self, rgb: npt.NDArray[np.uint8], phrases: Sequence[str],
               semantics: SemanticFrame | None = None, kind: str = "object"
               ) -> list[Detection]:
        """Ground ``phrases`` in ``rgb`` (H, W, 3 uint8, RGB order).

        ``kind`` is ``"object"`` or ``"room"``: which prompt the phrases are (the paper runs
        GLIP once per prompt; the sim backend grounds rooms from floor and wall pixels).

        Returns every detection with its score (no threshold applied: the caller filters), or
        raises ``DetectorError`` with a message fit for a user.
        """
        ...


class DetectorError(RuntimeError):
    """A detector could not load or run; the message says why and what to do."""


class DetectorFactory(Protocol):
    """What :data:`DETECTORS` holds: a detector class, used through its class-level members.

    Required: ``from_config(config)``, the detector built from perception_node's
    :class:`~esc.perception.config.PerceptionConfig` (loads its model; raises
    :class:`DetectorError`); ``from_config(config, settings)`` for a backend registered with
    ``config=`` its settings class, ``settings`` the filled instance. Optional:
    ``needs_semantics: bool`` (default false): it reads the simulator's semantic sensor, so the
    node also subscribes the depth and instance images and the instance table and hands
    :meth:`Detector.detect` a :class:`SemanticFrame`.
    """

    def from_config(self, config: PerceptionConfig, /, *settings: Any) -> Detector:
        """The detector for ``config`` (and its settings); raises :class:`DetectorError`."""
        ...


DETECTORS: Registry[DetectorFactory] = Registry(
    "detector backend", modules=("esc.perception.sim_detector", "esc.perception.hf"),
    requires=("from_config",))
"""Detector backends by name (the ``backend`` parameter); one ``@DETECTORS.register`` line
each."""


def _factory(backend: str) -> DetectorFactory:
    try:
        return DETECTORS.get(backend)
    except KeyError as exc:
        raise DetectorError(str(exc)) from None


def make_detector(config: PerceptionConfig) -> Detector:
    """The backend named by ``config.backend`` with its settings from ``config.backends``
    (their defaults when absent); loads its model, raises DetectorError."""
    factory = _factory(config.backend)
    if DETECTORS.config(config.backend) is None:
        return factory.from_config(config)
    return factory.from_config(config, DETECTORS.settings(config.backend, config.backends))


def needs_semantics(backend: str) -> bool:
    """Whether the backend reads the simulator's semantic sensor (``sim``); raises
    DetectorError for an unknown name."""
    return bool(getattr(_factory(backend), "needs_semantics", False))


def detect_frame(detector: Detector, rgb: npt.NDArray[np.uint8], object_phrases: Sequence[str],
                 room_phrases: Sequence[str], semantics: SemanticFrame | None,
                 threshold: float) -> tuple[list[Detection], list[Detection]]:
    """One frame's published detections: objects and rooms at or above ``threshold``, best
    first (the order the semantic map fuses them in). perception_node and the in-process
    evaluator both call this, so they cannot drift apart.

    :raises DetectorError: when the backend fails on the frame.
    """
    objects = detector.detect(rgb, object_phrases, semantics, kind="object")
    rooms = detector.detect(rgb, room_phrases, semantics, kind="room")
    return kept_detections(objects, threshold), kept_detections(rooms, threshold)


def kept_detections(detections: Sequence[Detection], threshold: float) -> list[Detection]:
    """The detections a frame publishes: score at or above ``threshold``, best first (the
    order the semantic map fuses them in; a stable sort, so ties keep the backend's order)."""
    return sorted((d for d in detections if d.score >= threshold), key=lambda d: -d.score)
