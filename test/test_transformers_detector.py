"""The transformers detector backend on tiny, randomly initialised zero-shot detectors.

The models are built from configs (no download), saved with ``save_pretrained`` and loaded back
through :class:`TransformersDetector`, so loading, pre-processing, inference and
post-processing all run the real transformers code.
"""

from __future__ import annotations

import json
import shutil
import string
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from esc.perception.detection import Detection, Detector, DetectorError
from esc.perception.hf import TransformersDetector, _phrase_tokens, _Prompt

WORDS = ("chair", "table", "toilet", "living", "room", "chest", "of", "drawers", "bed", "sofa")
PHRASES = ("chair", "living room", "chest_of_drawers")
HEIGHT, WIDTH = 48, 64


def _image(seed: int = 0) -> npt.NDArray[np.uint8]:
    return np.random.default_rng(seed).integers(0, 256, (HEIGHT, WIDTH, 3), dtype=np.uint8)


def _check(found: list[Detection], phrases: tuple[str, ...]) -> None:
    """The protocol's promises: labels from ``phrases``, scores in [0, 1], boxes inside."""
    assert isinstance(found, list)
    for d in found:
        assert isinstance(d, Detection)
        assert d.label in phrases
        assert 0.0 <= d.score <= 1.0
        cx, cy, w, h = d.box
        assert w > 0.0 and h > 0.0
        assert cx - w / 2 >= -1e-4 and cx + w / 2 <= WIDTH + 1e-4
        assert cy - h / 2 >= -1e-4 and cy + h / 2 <= HEIGHT + 1e-4
        assert d.instance_id == 0


@pytest.fixture(scope="module")
def gdino_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny Grounding DINO (Swin + BERT, random weights) and its processor, saved."""
    import torch
    from transformers import (
        BertConfig,
        BertTokenizer,
        GroundingDinoConfig,
        GroundingDinoForObjectDetection,
        GroundingDinoProcessor,
        SwinConfig,
    )
    from transformers.models.grounding_dino.image_processing_pil_grounding_dino import (
        GroundingDinoImageProcessorPil,
    )

    root = tmp_path_factory.mktemp("gdino")
    vocab = ["[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]", ".", *WORDS]
    (root / "tok").mkdir()
    (root / "tok" / "vocab.txt").write_text("\n".join(vocab) + "\n")
    tokenizer = BertTokenizer.from_pretrained(str(root / "tok"))
    images = GroundingDinoImageProcessorPil(size={"shortest_edge": 64, "longest_edge": 96})
    processor = GroundingDinoProcessor(image_processor=images, tokenizer=tokenizer)
    config = GroundingDinoConfig(
        backbone_config=SwinConfig(embed_dim=16, depths=[1, 1, 1, 1], num_heads=[1, 1, 2, 2],
                                   window_size=4, image_size=64,
                                   out_features=["stage2", "stage3", "stage4"]),
        text_config=BertConfig(vocab_size=len(vocab), hidden_size=32, num_hidden_layers=1,
                               num_attention_heads=2, intermediate_size=64,
                               max_position_embeddings=64),
        d_model=32, encoder_layers=1, decoder_layers=2,  # 5.x ties bbox heads: >= 2 layers
        encoder_ffn_dim=64, decoder_ffn_dim=64, encoder_attention_heads=2,
        decoder_attention_heads=2, encoder_n_points=2, decoder_n_points=2, num_queries=10,
        max_text_len=32)
    torch.manual_seed(0)
    folder = root / "model"
    GroundingDinoForObjectDetection(config).eval().save_pretrained(str(folder))
    processor.save_pretrained(str(folder))
    return folder


@pytest.fixture(scope="module")
def gdino(gdino_dir: Path) -> TransformersDetector:
    return TransformersDetector(str(gdino_dir), box_threshold=0.0)


def test_grounding_dino_end_to_end(gdino: TransformersDetector, gdino_dir: Path) -> None:
    as_protocol: Detector = gdino
    assert as_protocol.backend == "transformers"
    assert as_protocol.model == str(gdino_dir)
    assert gdino.model_type == "grounding-dino" and str(gdino.device) == "cpu"
    phrases = ("chair", "table", "toilet", "bed", "sofa")
    found = gdino.detect(_image(), phrases)
    assert found  # 10 queries, a threshold of 0: some boxes stay inside the image
    _check(found, phrases)
    assert found == gdino.detect(_image(), phrases)  # deterministic
    assert gdino.detect(_image(), list(phrases), semantics=None) == found


def test_labels_follow_token_scores(gdino: TransformersDetector, gdino_dir: Path) -> None:
    """Each box takes the phrase owning its best token, multi-word phrases included."""
    import torch
    from PIL import Image
    from transformers import AutoModelForZeroShotObjectDetection, AutoProcessor

    processor: Any = AutoProcessor.from_pretrained(str(gdino_dir))
    net: Any = AutoModelForZeroShotObjectDetection.from_pretrained(str(gdino_dir)).eval()
    inputs = processor(images=Image.fromarray(_image(1)),
                       text="chair. living room. chest of drawers.", return_tensors="pt")
    vocab = processor.tokenizer.get_vocab()
    words = ["chair", ".", "living", "room", ".", "chest", "of", "drawers", "."]
    assert inputs["input_ids"][0].tolist() == [vocab[w] for w in ["[CLS]", *words, "[SEP]"]]
    with torch.inference_mode():
        out = net(**inputs)
    probs = torch.sigmoid(out.logits[0])
    owners = {"chair": [1], "living room": [3, 4], "chest_of_drawers": [6, 7, 8]}
    expected = []
    for q in range(probs.shape[0]):
        label, score = max(((p, float(probs[q, pos].max())) for p, pos in owners.items()),
                           key=lambda item: item[1])
        cx, cy, w, h = out.pred_boxes[0, q].tolist()
        x0, x1 = np.clip([(cx - w / 2) * WIDTH, (cx + w / 2) * WIDTH], 0, WIDTH)
        y0, y1 = np.clip([(cy - h / 2) * HEIGHT, (cy + h / 2) * HEIGHT], 0, HEIGHT)
        if score > 0.05 and x1 > x0 and y1 > y0:
            expected.append((label, score, ((x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0)))
    found = gdino.detect(_image(1), PHRASES)
    _check(found, PHRASES)
    assert len(found) == len(expected) > 0
    for d, (label, score, box) in zip(found, expected, strict=True):
        assert d.label == label
        assert d.score == pytest.approx(score, abs=1e-5)
        assert d.box == pytest.approx(box, abs=1e-3)


def test_thresholds(gdino: TransformersDetector, gdino_dir: Path) -> None:
    everything = gdino.detect(_image(), PHRASES)
    strict = TransformersDetector(str(gdino_dir), device="cpu", box_threshold=0.5)
    assert strict.detect(_image(), PHRASES) == [d for d in everything if d.score > 0.5]
    assert TransformersDetector(str(gdino_dir), box_threshold=1.0).detect(_image(), PHRASES) == []
    with pytest.raises(DetectorError, match="box_threshold"):
        TransformersDetector(str(gdino_dir), box_threshold=1.5)


def test_phrase_forms(gdino: TransformersDetector) -> None:
    # Case, spaces, underscores and duplicates read the same: the first spelling is the label.
    phrases = ("Chest_of_Drawers", "chest of drawers", " chair ", "CHAIR", "", "  ")
    found = gdino.detect(_image(), phrases)
    assert found and {d.label for d in found} <= {"Chest_of_Drawers", " chair "}
    assert gdino.detect(_image(), []) == []
    assert gdino.detect(_image(), ["", " . "]) == []
    unknown = gdino.detect(_image(), ["banana", "chair"])  # "banana" is all [UNK]: still fine
    _check(unknown, ("banana", "chair"))


def test_token_positions_without_offsets(gdino: TransformersDetector) -> None:
    tokenizer: Any = gdino._processor.tokenizer
    text, spans = _Prompt.of(PHRASES).glip()
    assert text == "chair. living room. chest of drawers."
    ids = tokenizer(text)["input_ids"]

    def no_offsets(t: str, **kwargs: Any) -> Any:
        if kwargs.get("return_offsets_mapping"):
            raise NotImplementedError("slow tokenizer")
        return tokenizer(t, **kwargs)

    expected = [[1], [3, 4], [6, 7, 8]]
    assert _phrase_tokens(tokenizer, text, spans, ids) == expected
    assert _phrase_tokens(no_offsets, text, spans, ids) == expected
    # A prompt cut short by the model's text length: a phrase cut, whole or in part, is out.
    for cut, last in ((7, []), (8, []), (9, [6, 7, 8])):
        assert _phrase_tokens(no_offsets, text, spans, ids[:cut]) == [[1], [3, 4], last]
        assert _phrase_tokens(tokenizer, text, spans, ids[:cut]) == [[1], [3, 4], last]
    assert _phrase_tokens(tokenizer, text, spans, ids[:3]) == [[1], [], []]


def test_bad_images(gdino: TransformersDetector) -> None:
    bads: list[Any] = [np.zeros((HEIGHT, WIDTH), np.uint8),
                       np.zeros((HEIGHT, WIDTH, 3), np.float32),
                       np.zeros((HEIGHT, WIDTH, 4), np.uint8), np.zeros((0, WIDTH, 3), np.uint8)]
    for bad in bads:
        with pytest.raises(DetectorError, match="image"):
            gdino.detect(bad, PHRASES)


def test_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(DetectorError, match="does not exist") as err:
        TransformersDetector(str(tmp_path / "no-such-model"))
    assert "grounding-dino-tiny" in str(err.value) and "`model`" in str(err.value)
    with pytest.raises(DetectorError, match="empty"):
        TransformersDetector("")
    (tmp_path / "weights.bin").write_bytes(b"")
    with pytest.raises(DetectorError, match="not a model folder"):
        TransformersDetector(str(tmp_path / "weights.bin"))
    with pytest.raises(DetectorError, match=r"no config\.json"):
        TransformersDetector(str(tmp_path))


def test_hub_id_not_cached() -> None:
    with pytest.raises(DetectorError, match="not in the local Hugging Face cache") as err:
        TransformersDetector("esc-test-nobody/no-such-detector", local_files_only=True)
    assert "local_files_only:=false" in str(err.value)


def test_corrupt_config(tmp_path: Path) -> None:
    (tmp_path / "config.json").write_text('{"model_type": "grounding-dino", ')
    with pytest.raises(DetectorError, match="cannot read the model config") as err:
        TransformersDetector(str(tmp_path))
    assert "hf download" in str(err.value)


def test_config_without_weights(tmp_path: Path, gdino_dir: Path) -> None:
    shutil.copy(gdino_dir / "config.json", tmp_path / "config.json")
    with pytest.raises(DetectorError, match="cannot load the grounding-dino model"):
        TransformersDetector(str(tmp_path))


def test_not_a_detector(tmp_path: Path) -> None:
    from transformers import BertConfig, BertModel

    BertModel(BertConfig(vocab_size=16, hidden_size=8, num_hidden_layers=1,
                         num_attention_heads=1, intermediate_size=8)).save_pretrained(
        str(tmp_path))
    with pytest.raises(DetectorError, match="'bert' model, not a supported zero-shot"):
        TransformersDetector(str(tmp_path))


def test_bad_device(gdino_dir: Path) -> None:
    import torch

    with pytest.raises(DetectorError, match="bad device"):
        TransformersDetector(str(gdino_dir), device="banana")
    if not torch.cuda.is_available():
        with pytest.raises(DetectorError, match="no CUDA"):
            TransformersDetector(str(gdino_dir), device="cuda")


def test_import_is_light() -> None:
    code = ("import sys, esc.perception.hf; "
            "sys.exit(int('transformers' in sys.modules or 'torch' in sys.modules))")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


@pytest.fixture(scope="module")
def owl_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny OWLv2 (random weights) with a character-level CLIP tokenizer, saved."""
    import torch
    from transformers import CLIPTokenizer, Owlv2Config, Owlv2ForObjectDetection, Owlv2Processor
    from transformers.models.owlv2.image_processing_pil_owlv2 import Owlv2ImageProcessorPil

    root = tmp_path_factory.mktemp("owlv2")
    # Id 0 must not start a query: OWL reads a first token of 0 as a padded query.
    vocab = {"!": 0, "<|startoftext|>": 1, "<|endoftext|>": 2}
    for c in string.ascii_lowercase:
        vocab[c] = len(vocab)
        vocab[f"{c}</w>"] = len(vocab)
    (root / "tok").mkdir()
    (root / "tok" / "vocab.json").write_text(json.dumps(vocab))
    (root / "tok" / "merges.txt").write_text("#version: 0.2\n")
    tokenizer = CLIPTokenizer.from_pretrained(str(root / "tok"), model_max_length=16)
    processor = Owlv2Processor(image_processor=Owlv2ImageProcessorPil(
        size={"height": 32, "width": 32}), tokenizer=tokenizer)
    config = Owlv2Config(
        text_config={"vocab_size": len(vocab), "hidden_size": 32, "intermediate_size": 64,
                     "num_hidden_layers": 1, "num_attention_heads": 2,
                     "max_position_embeddings": 16, "bos_token_id": 1, "eos_token_id": 2,
                     "pad_token_id": 2},
        vision_config={"hidden_size": 32, "intermediate_size": 64, "num_hidden_layers": 1,
                       "num_attention_heads": 2, "image_size": 32, "patch_size": 8},
        projection_dim=32)
    torch.manual_seed(0)
    net = Owlv2ForObjectDetection(config).eval()
    with torch.no_grad():  # random box heads saturate; zeroed, each box is its patch's prior
        net.box_head.dense2.weight.zero_()
        net.box_head.dense2.bias.zero_()
    folder = root / "model"
    net.save_pretrained(str(folder))
    processor.save_pretrained(str(folder))
    return folder


def test_owlv2_end_to_end(owl_dir: Path) -> None:
    import torch
    from PIL import Image
    from transformers import AutoModelForZeroShotObjectDetection, AutoProcessor

    owl = TransformersDetector(str(owl_dir), box_threshold=0.0)
    assert owl.model_type == "owlv2" and owl.backend == "transformers"
    found = owl.detect(_image(), PHRASES)
    _check(found, PHRASES)
    assert found == owl.detect(_image(), PHRASES)
    # OWLv2 pads the 48 x 64 image to 64 x 64 and predicts one box per patch of a 4 x 4 grid;
    # each box here is its patch prior: centre at the patch's bottom-right corner, 16 px wide.
    # The bottom row lies in the padding and goes; the rest are clipped into the image.
    expected = []
    for cy in (16.0, 32.0, 48.0):
        for cx in (16.0, 32.0, 48.0, 64.0):
            x0, x1, y0, y1 = cx - 8, min(cx + 8, WIDTH), cy - 8, min(cy + 8, HEIGHT)
            expected.append(((x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0))
    assert len(found) == len(expected)
    for d, box in zip(found, expected, strict=True):
        assert d.box == pytest.approx(box, abs=0.05)
    # Labels are query indices mapped back to the phrases (the patches in the same order).
    processor: Any = AutoProcessor.from_pretrained(str(owl_dir))
    net: Any = AutoModelForZeroShotObjectDetection.from_pretrained(str(owl_dir)).eval()
    inputs = processor(text=[["chair", "living room", "chest of drawers"]],
                       images=Image.fromarray(_image()), return_tensors="pt")
    with torch.inference_mode():
        logits = net(**inputs).logits[0]
    for q, d in enumerate(found):
        assert d.label == PHRASES[int(logits[q].argmax())]
        assert d.score == pytest.approx(float(torch.sigmoid(logits[q].max())), abs=1e-5)
    assert {d.label for d in owl.detect(_image(), ["sofa"])} == {"sofa"}


def test_perception_node_publishes_the_tiny_models_boxes(gdino_dir: Path,
                                                         ros_context: Any) -> None:
    """Through a real perception_node: image in, the detector's boxes and labels out."""
    from esc_perception.perception_node import PerceptionNode
    from helpers import spin_until, spinning
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import Image

    from esc.ros import convert
    from esc.ros.msgtypes import detection_classes
    from esc.ros.qos import pub_qos, sub_qos
    from esc_interfaces.msg import DetectionInfo

    Detection2DArray = detection_classes()[0]  # noqa: N806 - a message class
    node = PerceptionNode(context=ros_context, parameter_overrides=[
        Parameter("backend", value="transformers"), Parameter("model", value=str(gdino_dir)),
        Parameter("threshold", value=0.0), Parameter("object_prompt", value=list(PHRASES))])
    assert node.detector is not None
    probe = Node("probe", context=ros_context)
    got: list[Any] = []
    info: list[Any] = []
    probe.create_subscription(Detection2DArray, "/esc/detections/objects", got.append,
                              sub_qos("/esc/detections/objects"))
    probe.create_subscription(DetectionInfo, "/esc/detections/info", info.append,
                              sub_qos("/esc/detections/info"))
    pub = probe.create_publisher(Image, "/camera/color/image_raw",
                                 pub_qos("/camera/color/image_raw"))
    img = _image(3)
    msg = convert.array_to_image(img, "rgb8", convert.ns_to_time(42), "camera")
    with spinning(ros_context, node, probe) as ex:
        assert spin_until(ex, lambda: bool(pub.publish(msg)) or bool(got and info), 20.0)
    out = got[0]
    expected = sorted(node.detector.detect(img, PHRASES), key=lambda d: -d.score)
    assert info[-1].backend == "transformers" and info[-1].model == str(gdino_dir)
    assert out.header.stamp.nanosec == 42 and list(info[-1].object_phrases) == list(PHRASES)
    assert len(out.detections) == len(expected) > 0
    for m, d in zip(out.detections, expected, strict=True):
        assert m.results[0].hypothesis.class_id == d.label in PHRASES
        assert m.results[0].hypothesis.score == pytest.approx(d.score)
        assert (m.bbox.center.position.x, m.bbox.center.position.y, m.bbox.size_x,
                m.bbox.size_y) == pytest.approx(d.box)
