"""The ``deberta`` prior backend on a tiny random DeBERTa-v2 multiple-choice model.

The model is built here from a config (seeded, random weights) and saved with an offline
word-level tokenizer; the backend loads it through transformers like a real checkpoint, so the
whole code path runs. The scores are checked against an independent forward pass of the saved
model.
"""

from __future__ import annotations

import json
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("transformers")
pytest.importorskip("tokenizers")

import torch
from tokenizers import Tokenizer, normalizers, pre_tokenizers, processors
from tokenizers.models import WordLevel
from transformers import (
    AutoModelForMultipleChoice,
    AutoTokenizer,
    DebertaV2Config,
    DebertaV2ForMultipleChoice,
    DebertaV2ForSequenceClassification,
    DebertaV2Model,
    GPT2Config,
    GPT2Model,
    PreTrainedTokenizerFast,
)

from esc.reasoning.backend import QUESTIONS, PriorError, readable
from esc.reasoning.deberta import DebertaBackend

SPECIAL = ["[PAD]", "[CLS]", "[SEP]", "[UNK]", "[MASK]"]
QUESTION_WORDS = ["what", "is", "a", "likely", "to", "be", "near", "?", "if", "you", "want", "find",
                  ",", "where", "should", "go"]
NAMES = ["chair", "bed", "sofa", "toilet", "tv", "monitor", "plant", "table", "kitchen", "bedroom",
         "bathroom", "living", "room", "chest", "of", "drawers", "sink", "dining"]
GOAL = "chair"
OBJECTS = ["bed", "sofa", "toilet", "tv_monitor", "plant", "table", "chest_of_drawers", "sink"]
ROOMS = ["kitchen", "bedroom", "bathroom", "living_room", "dining_room"]


def _tokenizer() -> PreTrainedTokenizerFast:
    """A word-level fast tokenizer over the test's words, pairs as ``[CLS] A [SEP] B [SEP]``."""
    words = list(dict.fromkeys(SPECIAL + QUESTION_WORDS + NAMES))
    vocab = {w: i for i, w in enumerate(words)}
    tok = Tokenizer(WordLevel(vocab, unk_token="[UNK]"))
    tok.normalizer = normalizers.Lowercase()
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    cls, sep = vocab["[CLS]"], vocab["[SEP]"]
    tok.post_processor = processors.TemplateProcessing(
        single="[CLS] $A [SEP]", pair="[CLS] $A [SEP] $B:1 [SEP]:1",
        special_tokens=[("[CLS]", cls), ("[SEP]", sep)])
    return PreTrainedTokenizerFast(tokenizer_object=tok, pad_token="[PAD]", cls_token="[CLS]",
                                   sep_token="[SEP]", unk_token="[UNK]", mask_token="[MASK]")


def _config(vocab_size: int) -> DebertaV2Config:
    """A tiny DeBERTa-v3-shaped config (relative attention, no absolute positions).

    The wide initialisation spreads the random logits apart (units of a logit), so normalised
    scores are not dominated by float32 rounding.
    """
    return DebertaV2Config(
        vocab_size=vocab_size, hidden_size=32, num_hidden_layers=2, num_attention_heads=2,
        intermediate_size=64, max_position_embeddings=128, type_vocab_size=0, pad_token_id=0,
        relative_attention=True, pos_att_type=["p2c", "c2p"], position_buckets=32,
        max_relative_positions=-1, norm_rel_ebd="layer_norm", share_att_key=True,
        position_biased_input=False, initializer_range=0.5)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A saved tiny multiple-choice model with its tokenizer."""
    folder = tmp_path_factory.mktemp("deberta_tiny")
    tokenizer = _tokenizer()
    torch.manual_seed(0)
    DebertaV2ForMultipleChoice(_config(len(tokenizer))).save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    return folder


@pytest.fixture(scope="module")
def backend(tiny: Path) -> DebertaBackend:
    """The backend on the tiny model, on the CPU."""
    return DebertaBackend(str(tiny), device="cpu")


@pytest.fixture(scope="module")
def reference(tiny: Path) -> Any:
    """``(question, choices) -> normalised scores``, computed without the backend.

    Each pair is tokenised alone (no padding) and scored by the saved model's forward as a
    one-choice example; the logits are min-max normalised here.
    """
    tokenizer = AutoTokenizer.from_pretrained(str(tiny), local_files_only=True)
    net = AutoModelForMultipleChoice.from_pretrained(str(tiny), local_files_only=True).eval()

    def scores(question: str, choices: Sequence[str]) -> np.ndarray:
        logits = []
        with torch.no_grad():
            for choice in choices:
                enc = tokenizer(question, choice, return_tensors="pt")
                assert tokenizer.unk_token_id not in enc["input_ids"][0].tolist()
                out = net(input_ids=enc["input_ids"][None],
                          attention_mask=enc["attention_mask"][None])
                logits.append(float(out.logits[0, 0]))
        raw = np.asarray(logits, np.float64)
        return (raw - raw.min()) / (raw.max() - raw.min())

    return scores


def test_import_is_lazy() -> None:
    """Importing the module does not import torch or transformers (checked in a fresh process)."""
    import subprocess

    code = ("import sys, esc.reasoning.deberta; "
            "sys.exit(int('torch' in sys.modules or 'transformers' in sys.modules))")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_attributes(backend: DebertaBackend, tiny: Path) -> None:
    """The protocol's attributes."""
    assert backend.name == "deberta"
    assert backend.model == str(tiny)
    assert backend.prompt_version == "deberta-csqa-1"
    assert backend.model_type == "deberta-v2"
    assert str(backend.device) == "cpu"


def test_scores_shape_range_and_normalisation(backend: DebertaBackend) -> None:
    """One float64 score per candidate, in [0, 1], lowest 0 and highest 1."""
    s = backend.score(GOAL, OBJECTS, "object")
    assert s.dtype == np.float64 and s.shape == (len(OBJECTS),)
    assert np.all((s >= 0.0) & (s <= 1.0))
    assert s.min() == 0.0 and s.max() == 1.0
    assert len(set(np.round(s, 6).tolist())) == len(OBJECTS)  # the candidates differ


def test_deterministic(backend: DebertaBackend, tiny: Path) -> None:
    """The same call gives the same scores, also from a second load of the folder."""
    a = backend.score(GOAL, OBJECTS, "object")
    b = backend.score(GOAL, OBJECTS, "object")
    c = DebertaBackend(str(tiny), device="auto").score(GOAL, OBJECTS, "object")
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(a, c, atol=1e-6)


def test_order_follows_candidates(backend: DebertaBackend) -> None:
    """Scoring a permuted candidate list permutes the scores."""
    s = backend.score(GOAL, OBJECTS, "object")
    perm = np.random.default_rng(1).permutation(len(OBJECTS))
    p = backend.score(GOAL, [OBJECTS[i] for i in perm], "object")
    np.testing.assert_allclose(p, s[perm], atol=1e-6)


def test_chunking_is_exact(tiny: Path, backend: DebertaBackend) -> None:
    """Chunks of 2 or 3 choices give the scores of one pass over all of them."""
    full = backend.score(GOAL, OBJECTS, "object")
    assert backend.batch_size == 32
    for size in (2, 3):
        chunked = DebertaBackend(str(tiny), device="cpu", batch_size=size)
        np.testing.assert_allclose(chunked.score(GOAL, OBJECTS, "object"), full, atol=1e-6)
        np.testing.assert_allclose(chunked.logits(QUESTIONS["object"].format(goal=GOAL),
                                                  [readable(o) for o in OBJECTS]),
                                   backend.logits(QUESTIONS["object"].format(goal=GOAL),
                                                  [readable(o) for o in OBJECTS]), atol=1e-5)


@pytest.mark.parametrize(("kind", "candidates"), [("object", OBJECTS), ("room", ROOMS)])
def test_matches_independent_forward(backend: DebertaBackend, reference: Any, kind: str,
                                     candidates: list[str]) -> None:
    """The scores are the model's logits for the kind's question, normalised."""
    question = QUESTIONS[kind].format(goal=GOAL)
    choices = [readable(c) for c in candidates]
    got = backend.score(GOAL, candidates, kind)
    np.testing.assert_allclose(got, reference(question, choices), atol=1e-5)
    other = QUESTIONS["room" if kind == "object" else "object"].format(goal=GOAL)
    assert np.max(np.abs(got - reference(other, choices))) > 1e-3  # the question matters


def test_kinds_use_their_question(backend: DebertaBackend) -> None:
    """The two questions of the appendix, with the goal read through ``readable``."""
    assert backend.question("tv_monitor", "object") == "What is a tv monitor likely to be near?"
    assert (backend.question(" chair ", "room")
            == "If you want to find a chair, where should you go?")
    assert not np.allclose(backend.score(GOAL, ROOMS, "object"), backend.score(GOAL, ROOMS, "room"))


def test_underscores_are_spaces(backend: DebertaBackend) -> None:
    """``chest_of_drawers`` reads as ``chest of drawers``, goal and candidates alike."""
    spaced = [c.replace("_", " ") for c in OBJECTS]
    np.testing.assert_array_equal(backend.score(GOAL, OBJECTS, "object"),
                                  backend.score(GOAL, spaced, "object"))
    np.testing.assert_array_equal(backend.score("tv_monitor", ROOMS, "room"),
                                  backend.score("tv monitor", ROOMS, "room"))


def test_few_candidates(backend: DebertaBackend) -> None:
    """No candidate: an empty array; one candidate (or all alike): 0.5."""
    empty = backend.score(GOAL, [], "object")
    assert empty.shape == (0,) and empty.dtype == np.float64
    assert backend.score(GOAL, ["bed"], "object").tolist() == [0.5]
    assert backend.score(GOAL, ["bed", "bed"], "room").tolist() == [0.5, 0.5]


@pytest.mark.parametrize(("goal", "candidates", "kind", "match"), [
    ("", ["bed"], "object", "goal is empty"),
    ("  _ ", ["bed"], "object", "goal is empty"),
    ("x" * 101, ["bed"], "object", "at most 100"),
    (GOAL, ["bed"], "hallway", "unknown kind"),
    (GOAL, ["bed", "__"], "object", "empty candidate"),
])
def test_bad_arguments(backend: DebertaBackend, goal: str, candidates: list[str], kind: str,
                       match: str) -> None:
    """A bad goal, kind or candidate raises PriorError."""
    with pytest.raises(PriorError, match=match):
        backend.score(goal, candidates, kind)


def test_question_too_long_for_max_length(tiny: Path) -> None:
    """A question that does not fit max_length raises PriorError saying what to change."""
    short = DebertaBackend(str(tiny), device="cpu", max_length=8)
    with pytest.raises(PriorError, match="raise max_length"):
        short.score("chair " * 10, ["bed"], "object")


def _assert_one_line(exc: pytest.ExceptionInfo[PriorError], *words: str) -> None:
    """The message is one line and names each of ``words``."""
    message = str(exc.value)
    assert "\n" not in message
    for word in words:
        assert word in message, message


def test_missing_folder(tmp_path: Path) -> None:
    """A folder that is not there."""
    with pytest.raises(PriorError) as exc:
        DebertaBackend(str(tmp_path / "nope"))
    _assert_one_line(exc, "does not exist", "CommonsenseQA", "multiple-choice")


def test_folder_without_config(tmp_path: Path) -> None:
    """An empty folder."""
    with pytest.raises(PriorError) as exc:
        DebertaBackend(str(tmp_path))
    _assert_one_line(exc, "no config.json", "CommonsenseQA")


def test_corrupt_config(tmp_path: Path, tiny: Path) -> None:
    """A config.json that is not JSON."""
    folder = tmp_path / "corrupt"
    shutil.copytree(tiny, folder)
    (folder / "config.json").write_text("{not json", encoding="utf-8")
    with pytest.raises(PriorError) as exc:
        DebertaBackend(str(folder))
    _assert_one_line(exc, "cannot read the model config", "CommonsenseQA")


def test_hub_id_not_cached() -> None:
    """A hub id absent from the local cache, with local_files_only."""
    with pytest.raises(PriorError) as exc:
        DebertaBackend("esc-test-nobody/no-such-model")
    _assert_one_line(exc, "not in the local Hugging Face cache", "hf download")


def test_model_type_without_multiple_choice_head(tmp_path: Path) -> None:
    """A GPT-2 model: transformers has no multiple-choice head for it."""
    folder = tmp_path / "gpt2"
    GPT2Model(GPT2Config(vocab_size=32, n_positions=16, n_embd=8, n_layer=1, n_head=2)
              ).save_pretrained(folder)
    _tokenizer().save_pretrained(folder)
    with pytest.raises(PriorError) as exc:
        DebertaBackend(str(folder))
    _assert_one_line(exc, "'gpt2'", "no multiple-choice head", "CommonsenseQA")


def test_other_head_is_refused(tmp_path: Path) -> None:
    """A DeBERTa sequence classifier would load with a random multiple-choice head: refused."""
    folder = tmp_path / "seqcls"
    tokenizer = _tokenizer()
    DebertaV2ForSequenceClassification(_config(len(tokenizer))).save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    with pytest.raises(PriorError) as exc:
        DebertaBackend(str(folder))
    _assert_one_line(exc, "DebertaV2ForSequenceClassification", "not a trained multiple-choice")


def test_weights_without_head_are_refused(tmp_path: Path) -> None:
    """A config that claims a multiple-choice head over weights that lack it."""
    folder = tmp_path / "nohead"
    tokenizer = _tokenizer()
    DebertaV2Model(_config(len(tokenizer))).save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    config = json.loads((folder / "config.json").read_text(encoding="utf-8"))
    config["architectures"] = ["DebertaV2ForMultipleChoice"]
    (folder / "config.json").write_text(json.dumps(config), encoding="utf-8")
    with pytest.raises(PriorError) as exc:
        DebertaBackend(str(folder))
    _assert_one_line(exc, "classifier", "partly random")


def test_missing_tokenizer(tmp_path: Path, tiny: Path) -> None:
    """A model folder without tokenizer files."""
    folder = tmp_path / "notok"
    folder.mkdir()
    for name in ("config.json", "model.safetensors"):
        shutil.copy(tiny / name, folder / name)
    with pytest.raises(PriorError) as exc:
        DebertaBackend(str(folder))
    _assert_one_line(exc, "tokenizer", "CommonsenseQA")


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"batch_size": 0}, "batch_size"),
    ({"max_length": 2}, "max_length"),
    ({"device": "warp-drive"}, "bad device"),
])
def test_bad_settings(tiny: Path, kwargs: dict[str, Any], match: str) -> None:
    """Bad batch size, length or device."""
    with pytest.raises(PriorError, match=match):
        DebertaBackend(str(tiny), **kwargs)
