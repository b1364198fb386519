"""The ``transformers`` detector backend: a real zero-shot detector from Hugging Face transformers.

It grounds the prompt phrases with an open-vocabulary detector loaded through
``AutoModelForZeroShotObjectDetection`` and ``AutoProcessor``: Grounding DINO (primary; also
MM Grounding DINO) or OWLv2 / OWL-ViT. Which one is read from the model's ``config.json``.

Turning it on
-------------
The perception node uses the simulator's semantic sensor by default (``backend:=sim``). To
run a real detector, get its weights once on a machine with internet, for example::

    hf download IDEA-Research/grounding-dino-tiny --local-dir ~/models/grounding-dino-tiny
    hf download google/owlv2-base-patch16-ensemble --local-dir ~/models/owlv2-base

(``huggingface-cli download ...`` with older huggingface_hub releases), and start the node
with ``backend:=transformers model:=~/models/grounding-dino-tiny``. ``model`` may also be a
hub id such as ``IDEA-Research/grounding-dino-tiny``: with ``local_files_only:=true`` (the
default) it is read from the local Hugging Face cache (``~/.cache/huggingface/hub``) and the
hub is never contacted; with ``local_files_only:=false`` and internet it is downloaded on
first use. ``device:=auto`` runs on CUDA when torch sees a GPU, else on the CPU.

Frames and units: the input is an (H, W, 3) uint8 RGB image; boxes come back as
``(cx, cy, width, height)`` in pixels of that image (x right, y down, origin at the top-left
corner of the top-left pixel), clipped to the image. Scores are probabilities in [0, 1].

Label mapping
-------------
Grounding DINO scores every box against every *token* of the prompt
``"chair. living room. chest of drawers."``. Rather than decoding the token span above the
text threshold back to a string (which, at low thresholds, runs over several phrases), each
prompt token is attributed to the phrase whose characters it covers (the tokenizer's offset
mapping, or a search for each phrase's tokens when offsets are unavailable). A phrase's score
for a box is the highest probability among its tokens; the box takes the best phrase, and its
score is that probability. OWL models score each phrase as a separate query, so the label is
the query index.

Importing this module is cheap: torch and transformers are imported when a detector is built.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from esc.hfmodels import check_model_source, resolve_device
from esc.perception.detection import DETECTORS, Detection, DetectorError, SemanticFrame

if TYPE_CHECKING:
    import torch

    from esc.perception.config import PerceptionConfig

__all__ = ["SUPPORTED_MODEL_TYPES", "TransformersDetector", "model_text"]

# config.model_type -> family; the families differ in prompting and post-processing.
SUPPORTED_MODEL_TYPES: dict[str, str] = {
    "grounding-dino": "grounding",
    "mm-grounding-dino": "grounding",
    "owlv2": "owl",
    "owlvit": "owl",
}

_HOWTO = (
    "Download a zero-shot detector once on a machine with internet, e.g. "
    "`hf download IDEA-Research/grounding-dino-tiny --local-dir ~/models/grounding-dino-tiny` "
    "(or google/owlv2-base-patch16-ensemble; `huggingface-cli download` with older "
    "huggingface_hub), and set the `model` parameter to that folder; or give a hub id and set "
    "`local_files_only:=false` on a machine with internet."
)


def model_text(phrase: str) -> str:
    """What the model reads for a phrase: lower case, ``_`` and ``.`` as spaces, one space.

    The ``.`` would end a Grounding DINO phrase early, the ``_`` of category names such as
    ``chest_of_drawers`` is not a word separator for most tokenizers.

    >>> model_text("Chest_of_Drawers ")
    'chest of drawers'
    >>> model_text("t.v.")
    't v'
    """
    return " ".join(phrase.replace("_", " ").replace(".", " ").lower().split())


@dataclass(frozen=True)
class _Prompt:
    """The phrases as the model reads them.

    :param texts: distinct model texts, in the order of first appearance.
    :param labels: for each text, the caller's phrase it came from (the first one).
    """

    texts: tuple[str, ...]
    labels: tuple[str, ...]

    @staticmethod
    def of(phrases: Sequence[str]) -> _Prompt:
        """Distinct non-empty model texts of ``phrases``, each mapped to its first phrase."""
        texts: list[str] = []
        labels: list[str] = []
        for phrase in phrases:
            text = model_text(phrase)
            if text and text not in texts:
                texts.append(text)
                labels.append(phrase)
        return _Prompt(tuple(texts), tuple(labels))

    def glip(self) -> tuple[str, list[tuple[int, int]]]:
        """``"chair. living room."`` and each text's character span ``[start, end)`` in it."""
        parts: list[str] = []
        spans: list[tuple[int, int]] = []
        pos = 0
        for text in self.texts:
            spans.append((pos, pos + len(text)))
            parts.append(f"{text}.")
            pos += len(text) + 2  # the "." and the joining space
        return " ".join(parts), spans


def _resolve_device(device: str) -> torch.device:
    try:
        return resolve_device(device, "transformers detector")
    except ValueError as exc:
        raise DetectorError(str(exc)) from exc


def _check_source(model: str) -> None:
    try:
        check_model_source(model, "transformers detector", _HOWTO)
    except ValueError as exc:
        raise DetectorError(str(exc)) from exc


def _box(x0: float, y0: float, x1: float, y1: float, width: int,
         height: int) -> tuple[float, float, float, float] | None:
    """``(cx, cy, w, h)`` of the corner box clipped to a ``width`` x ``height`` image (px).

    None when nothing of positive area is left inside the image (or a coordinate is NaN).
    """
    x0, x1 = min(max(x0, 0.0), float(width)), min(max(x1, 0.0), float(width))
    y0, y1 = min(max(y0, 0.0), float(height)), min(max(y1, 0.0), float(height))
    w, h = x1 - x0, y1 - y0
    if not (w > 0.0 and h > 0.0):
        return None
    return (x0 + 0.5 * w, y0 + 0.5 * h, w, h)


def _phrase_tokens(tokenizer: Any, text: str, spans: Sequence[tuple[int, int]],
                   input_ids: Sequence[int]) -> list[list[int]]:
    """For each phrase span of ``text``, the positions of its tokens in ``input_ids``.

    First from the tokenizer's character offsets (exact, when the tokenizer gives them and
    tokenizes ``text`` to ``input_ids``); else by finding each phrase's own tokens in order
    (right for word-level tokenizers such as BERT's). A phrase cut off by the model's text
    length (``input_ids`` shorter than the tokenized ``text``), whole or in part, has none.
    """
    ids = list(input_ids)
    try:
        enc = tokenizer(text, return_offsets_mapping=True)
        offsets = [tuple(o) for o in enc["offset_mapping"]]
        enc_ids = list(enc["input_ids"])
    except Exception:  # no offsets (a python tokenizer): the search below
        offsets, enc_ids = [], []
    if offsets and enc_ids[:len(ids)] == ids:
        positions: list[list[int]] = [[] for _ in spans]
        for pos, (start, end) in enumerate(offsets):
            if end <= start:
                continue  # special tokens
            for k, (s, e) in enumerate(spans):
                if start < e and end > s:
                    positions[k].append(pos)
                    break
        # A phrase cut by the text length is left out, as the search below does.
        return [pos if pos and pos[-1] < len(ids) else [] for pos in positions]
    positions = []
    cursor = 0
    for s, e in spans:
        sub = list(tokenizer(text[s:e], add_special_tokens=False)["input_ids"])
        found: list[int] = []
        for pos in range(cursor, len(ids) - len(sub) + 1):
            if sub and ids[pos:pos + len(sub)] == sub:
                found = list(range(pos, pos + len(sub)))
                cursor = pos + len(sub)
                break
        positions.append(found)
    return positions


@DETECTORS.register("transformers", help="a zero-shot detector: Grounding DINO, OWLv2")
class TransformersDetector:
    """A Hugging Face zero-shot object detector (Grounding DINO, OWLv2, OWL-ViT).

    :param model: local model folder (``config.json``, weights, processor files) or hub id,
        e.g. ``IDEA-Research/grounding-dino-tiny`` or ``google/owlv2-base-patch16-ensemble``.
    :param device: torch device; ``"auto"`` is cuda when ``torch.cuda.is_available()``, else cpu.
    :param box_threshold: boxes scoring at or below this are dropped (probability in [0, 1]);
        keep it low: the caller applies the real threshold.
    :param text_threshold: Grounding DINO only: the probability a phrase's token must exceed
        for the phrase to be a box's label (Grounding DINO's text threshold); a box with no
        such phrase is dropped. Unused by OWL models.
    :param local_files_only: never contact the hub; a hub id then loads from the local cache.
    :raises DetectorError: transformers missing, the model missing or unreadable, not a
        supported zero-shot detector, or a bad device.
    """

    backend = "transformers"

    @classmethod
    def from_config(cls, config: PerceptionConfig) -> TransformersDetector:
        """The detector of perception_node's parameters; ``model`` must be set."""
        if not config.model:
            raise DetectorError("backend transformers needs the model parameter: a local "
                                "folder or hub id (see docs/perception.md)")
        return cls(config.model, device=config.device,
                   local_files_only=config.local_files_only)

    def __init__(self, model: str, device: str = "auto", box_threshold: float = 0.05,
                 text_threshold: float = 0.05, local_files_only: bool = True) -> None:
        self.model = model
        self.box_threshold = float(box_threshold)
        self.text_threshold = float(text_threshold)
        self.local_files_only = bool(local_files_only)
        for name, value in (("box_threshold", self.box_threshold),
                            ("text_threshold", self.text_threshold)):
            if not 0.0 <= value <= 1.0:
                raise DetectorError(f"transformers detector: {name} {value} is not in [0, 1]")
        _check_source(model)
        try:
            import torch  # noqa: F401 - fail here, with the message below, when missing
            from transformers import (
                AutoConfig,
                AutoModelForZeroShotObjectDetection,
                AutoProcessor,
            )
        except ImportError as exc:
            raise DetectorError(
                f"transformers detector: torch and transformers are needed ({exc}); install "
                "them into the environment, or use backend:=sim") from exc
        self.device = _resolve_device(device)
        local = Path(model).expanduser()
        source, where = (str(local), "folder") if local.is_dir() else (model, "hub id")
        try:
            config = AutoConfig.from_pretrained(source, local_files_only=self.local_files_only)
        except Exception as exc:  # any loader failure reads the same
            cached = (" (not in the local Hugging Face cache)"
                      if where == "hub id" and self.local_files_only else "")
            raise DetectorError(f"transformers detector: cannot read the model config of "
                                f"{where} {model!r}{cached}: {exc}. " + _HOWTO) from exc
        model_type = str(getattr(config, "model_type", ""))
        family = SUPPORTED_MODEL_TYPES.get(model_type)
        if family is None:
            raise DetectorError(
                f"transformers detector: {model!r} is a {model_type or 'unknown'!r} model, not "
                f"a supported zero-shot object detector ({', '.join(SUPPORTED_MODEL_TYPES)}). "
                + _HOWTO)
        self.model_type = model_type
        self.family = family
        try:
            self._processor: Any = AutoProcessor.from_pretrained(  # type: ignore[no-untyped-call]
                source, local_files_only=self.local_files_only)
            net = AutoModelForZeroShotObjectDetection.from_pretrained(
                source, config=config, local_files_only=self.local_files_only)
            self._net: Any = net.to(self.device).eval()
        except Exception as exc:  # any loader failure reads the same
            raise DetectorError(f"transformers detector: cannot load the {model_type} model or "
                                f"its processor from {where} {model!r}: {exc}. " + _HOWTO
                                ) from exc
        self._lock = threading.Lock()

    def detect(self, rgb: npt.NDArray[np.uint8], phrases: Sequence[str],
               semantics: SemanticFrame | None = None, kind: str = "object"
               ) -> list[Detection]:
        """Ground ``phrases`` in ``rgb``, an (H, W, 3) uint8 RGB image.

        :param rgb: the camera image, RGB order.
        :param phrases: prompt phrases; every returned label is one of them (the first of
            phrases that read the same to the model, e.g. ``chest_of_drawers`` and
            ``chest of drawers``).
        :param semantics: ignored (the simulator's sensor is for the sim backend).
        :param kind: ``"object"`` or ``"room"``; both are grounded alike (as GLIP is run once
            per prompt in the paper).
        :returns: one detection per box scoring above ``box_threshold``: label, score in
            [0, 1] and ``(cx, cy, w, h)`` in pixels of ``rgb``, clipped to it.
        :raises DetectorError: a malformed image or a failure inside the model.
        """
        del semantics
        image = np.asarray(rgb)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise DetectorError(f"transformers detector: expected an (H, W, 3) uint8 RGB "
                                f"image, got shape {image.shape} dtype {image.dtype}")
        if image.shape[0] == 0 or image.shape[1] == 0:
            raise DetectorError(f"transformers detector: empty image {image.shape}")
        prompt = _Prompt.of(phrases)
        if not prompt.texts:
            return []
        import torch
        from PIL import Image

        pil = Image.fromarray(np.ascontiguousarray(image))
        try:
            with self._lock, torch.inference_mode():
                if self.family == "grounding":
                    return self._grounding(pil, prompt)
                return self._owl(pil, prompt)
        except DetectorError:
            raise
        except Exception as exc:  # any model failure reads the same
            raise DetectorError(f"transformers detector: {self.model_type} model {self.model!r} "
                                f"failed on a {image.shape[1]}x{image.shape[0]} image with "
                                f"{len(prompt.texts)} phrases: {exc}") from exc

    def _grounding(self, image: Any, prompt: _Prompt) -> list[Detection]:
        """Grounding DINO: one GLIP-style prompt, token scores attributed to phrases."""
        import torch

        text, spans = prompt.glip()
        inputs = self._processor(images=image, text=text, return_tensors="pt")
        out = self._net(**inputs.to(self.device))
        probs = torch.sigmoid(out.logits[0].float())  # (queries, max_text_len)
        # The model reads at most max_text_len tokens (it truncates longer prompts itself).
        input_ids = [int(i) for i in inputs["input_ids"][0].tolist()][:probs.shape[-1]]
        positions = _phrase_tokens(self._processor.tokenizer, text, spans, input_ids)
        phrase_index = [k for k, pos in enumerate(positions) if pos]
        if not phrase_index:
            return []
        per_phrase = torch.stack([probs[:, positions[k]].max(dim=-1).values
                                  for k in phrase_index], dim=-1)  # (queries, phrases)
        scores, best = per_phrase.max(dim=-1)
        boxes = out.pred_boxes[0].float().cpu().tolist()  # normalised (cx, cy, w, h)
        height, width = image.height, image.width
        found: list[Detection] = []
        for score, k, (cx, cy, w, h) in zip(scores.cpu().tolist(), best.cpu().tolist(), boxes,
                                            strict=True):
            if not (score > self.box_threshold and score > self.text_threshold):
                continue
            box = _box((cx - 0.5 * w) * width, (cy - 0.5 * h) * height,
                       (cx + 0.5 * w) * width, (cy + 0.5 * h) * height, width, height)
            if box is not None:
                found.append(Detection(prompt.labels[phrase_index[k]],
                                       min(max(float(score), 0.0), 1.0), box))
        return found

    def _owl(self, image: Any, prompt: _Prompt) -> list[Detection]:
        """OWLv2 / OWL-ViT: one text query per phrase, the label is the query index."""
        height, width = image.height, image.width
        inputs = self._processor(text=[list(prompt.texts)], images=image, return_tensors="pt")
        out = self._net(**inputs.to(self.device))
        result = self._processor.post_process_grounded_object_detection(
            outputs=out, threshold=self.box_threshold, target_sizes=[(height, width)])[0]
        found: list[Detection] = []
        for score, k, (x0, y0, x1, y1) in zip(result["scores"].float().cpu().tolist(),
                                              result["labels"].cpu().tolist(),
                                              result["boxes"].float().cpu().tolist(),
                                              strict=True):
            if not 0 <= k < len(prompt.labels):
                continue
            box = _box(x0, y0, x1, y1, width, height)
            if box is not None:
                found.append(Detection(prompt.labels[k], min(max(float(score), 0.0), 1.0), box))
        return found

    def __repr__(self) -> str:
        """``TransformersDetector(model='...', type=grounding-dino, device=cpu)``."""
        return (f"TransformersDetector(model={self.model!r}, type={self.model_type}, "
                f"device={self.device})")
