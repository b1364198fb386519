"""The ``deberta`` prior backend: a multiple-choice commonsense model (section 3.2, appendix
"LLM Details").

The paper's main commonsense model is DeBERTa-v3 fine-tuned on CommonsenseQA: each
``question + candidate answer`` pair is encoded, the embedding of its ``[CLS]`` token is
projected to a score ``s_i`` with learned weights, and the scores of the candidates are
linearly normalised into [0, 1] to become the values of ``IsCooccur(G, O)`` /
``IsCooccur(G, R)``. The questions are the appendix's (:data:`esc.reasoning.backend.QUESTIONS`):

* object level: ``What is a {goal} likely to be near?``
* room level: ``If you want to find a {goal}, where should you go?``

This module runs such a model through transformers' multiple-choice head
(``AutoModelForMultipleChoice``, whose DeBERTa-v2/v3 head pools the ``[CLS]`` token and projects
it to one logit per choice) and ``AutoTokenizer``.

Getting a model
---------------
No such model ships with this repository. Provide a DeBERTa-v3 multiple-choice model fine-tuned
on CommonsenseQA, for example one you fine-tune with transformers' run_swag-style
multiple-choice script on the ``tau/commonsense_qa`` dataset, or one you fetch once on a machine
with internet (``hf download <id> --local-dir ~/models/deberta-v3-csqa``), and set ``model`` to
that folder (``config.json``, weights and tokenizer files). ``model`` may also be a hub id: with
``local_files_only=True`` (the default) it is read from the local Hugging Face cache and the hub
is never contacted.

DeBERTa-v3's own tokenizer is a SentencePiece model (``spm.model``); a folder that ships a
``tokenizer.json`` loads without the ``sentencepiece`` package, one with only ``spm.model`` may
need it.

Importing this module is cheap: torch and transformers are imported when a backend is built.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from esc.goals import MAX_GOAL_CHARS  # the graph's one goal rule
from esc.hfmodels import check_model_source, resolve_device
from esc.reasoning.backend import (
    PRIORS,
    QUESTIONS,
    PriorError,
    check_kind,
    linear_normalise,
    readable,
)

if TYPE_CHECKING:
    import torch

    from esc.reasoning.config import ReasoningConfig

__all__ = ["MAX_GOAL_CHARS", "DebertaBackend"]


_HOWTO = (
    "Point `model` at a DeBERTa-v3 multiple-choice model fine-tuned on CommonsenseQA (for "
    "example one you fine-tune with transformers' run_swag-style multiple-choice script on the "
    "`tau/commonsense_qa` dataset), saved as a folder with config.json, weights and tokenizer "
    "files (e.g. fetched once on a machine with internet with `hf download <id> --local-dir "
    "~/models/deberta-v3-csqa`); or give a hub id and set local_files_only false on a machine "
    "with internet."
)

# The inputs a multiple-choice head reads; anything else the tokenizer returns is dropped.
_MODEL_INPUTS = ("input_ids", "attention_mask", "token_type_ids")


def _one_line(exc: BaseException, limit: int = 300) -> str:
    """``exc`` as one line of at most ``limit`` characters (for ``/esc/status``)."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _resolve_device(device: str) -> torch.device:
    try:
        return resolve_device(device, "deberta prior")
    except ValueError as exc:
        raise PriorError(str(exc)) from exc


def _check_source(model: str) -> None:
    try:
        check_model_source(model, "deberta prior", _HOWTO)
    except ValueError as exc:
        raise PriorError(str(exc)) from exc


@PRIORS.register("deberta", help="a multiple-choice model fine-tuned on CommonsenseQA")
class DebertaBackend:
    """Commonsense prior from a multiple-choice model (DeBERTa-v3 fine-tuned on CommonsenseQA).

    :param model: local model folder (``config.json``, weights, tokenizer files) or hub id.
    :param device: torch device; ``"auto"`` is cuda when ``torch.cuda.is_available()``, else cpu.
    :param local_files_only: never contact the hub; a hub id then loads from the local cache.
    :param batch_size: most choices per forward pass (choices, >= 1); longer candidate lists
        are scored in chunks, with the same result.
    :param max_length: most tokens of one ``[CLS] question [SEP] choice [SEP]`` sequence
        (tokens, >= 8); a longer choice is truncated, a question that does not fit raises.
    :raises PriorError: torch or transformers missing, the model or its tokenizer missing or
        unreadable, not a multiple-choice model with trained weights, or a bad argument.
    """

    name = "deberta"
    prompt_version = "deberta-csqa-1"
    loads_model = True

    @classmethod
    def from_config(cls, config: ReasoningConfig) -> DebertaBackend:
        """The backend of ``reasoning_node``'s parameters; ``model`` must be set."""
        if not config.model:
            raise PriorError("backend deberta needs the model parameter: a folder or hub "
                             "id of a multiple-choice model (docs/reasoning.md)")
        return cls(config.model, config.device, config.local_files_only)

    @classmethod
    def identity(cls, config: ReasoningConfig) -> tuple[str, str, str]:
        """(name, model, prompt version) of :meth:`from_config`, without loading the model."""
        return cls.name, config.model, cls.prompt_version

    def __init__(self, model: str, device: str = "auto", local_files_only: bool = True,
                 batch_size: int = 32, max_length: int = 64) -> None:
        self.model = model
        self.local_files_only = bool(local_files_only)
        if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
            raise PriorError(f"deberta prior: batch_size {batch_size!r} must be an integer >= 1")
        if isinstance(max_length, bool) or not isinstance(max_length, int) or max_length < 8:
            raise PriorError(f"deberta prior: max_length {max_length!r} must be an integer >= 8 "
                             "(tokens)")
        self.batch_size = batch_size
        self.max_length = max_length
        _check_source(model)
        try:
            import torch  # noqa: F401 - fail here, with the message below, when missing
            from transformers import AutoConfig, AutoModelForMultipleChoice, AutoTokenizer
            from transformers.models.auto.modeling_auto import (
                MODEL_FOR_MULTIPLE_CHOICE_MAPPING_NAMES,
            )
        except ImportError as exc:
            raise PriorError(f"deberta prior: torch and transformers are needed "
                             f"({_one_line(exc)}); install them into the environment, or use "
                             "another prior backend") from exc
        self.device = _resolve_device(device)
        local = Path(model).expanduser()
        source, where = (str(local), "folder") if local.is_dir() else (model, "hub id")
        cached = (" (not in the local Hugging Face cache)"
                  if where == "hub id" and self.local_files_only else "")
        try:
            config = AutoConfig.from_pretrained(source, local_files_only=self.local_files_only)
        except Exception as exc:  # any loader failure reads the same
            raise PriorError(f"deberta prior: cannot read the model config of {where} "
                             f"{model!r}{cached}: {_one_line(exc)}. " + _HOWTO) from exc
        model_type = str(getattr(config, "model_type", "") or "")
        if model_type not in MODEL_FOR_MULTIPLE_CHOICE_MAPPING_NAMES:
            raise PriorError(f"deberta prior: {model!r} is a {model_type or 'unknown'!r} model, "
                             "which has no multiple-choice head in transformers. " + _HOWTO)
        # A checkpoint of another head (masked LM, sequence classification...) would load into
        # the multiple-choice class with a randomly initialised scoring head: refuse it.
        architectures = [str(a) for a in (getattr(config, "architectures", None) or [])]
        if not any(a.endswith("ForMultipleChoice") for a in architectures):
            named = ", ".join(architectures) if architectures else "no architecture"
            raise PriorError(f"deberta prior: {model!r} holds {named}, not a trained "
                             "multiple-choice model (its scoring head would be random). "
                             + _HOWTO)
        self.model_type = model_type
        try:
            self._tokenizer: Any = AutoTokenizer.from_pretrained(
                source, local_files_only=self.local_files_only)
        except Exception as exc:  # any loader failure reads the same
            hint = (" DeBERTa-v3's spm.model needs the sentencepiece package, or ship a "
                    "tokenizer.json." if "sentencepiece" in str(exc).lower() else "")
            raise PriorError(f"deberta prior: cannot load the tokenizer of {where} {model!r}: "
                             f"{_one_line(exc)}.{hint} " + _HOWTO) from exc
        if not callable(self._tokenizer) or getattr(self._tokenizer, "pad_token", None) is None:
            raise PriorError(f"deberta prior: the tokenizer of {where} {model!r} has no padding "
                             "token, so choices cannot be batched. " + _HOWTO)
        self._check_vocabulary(where)
        try:
            net, info = AutoModelForMultipleChoice.from_pretrained(
                source, config=config, local_files_only=self.local_files_only,
                output_loading_info=True)
        except Exception as exc:  # any loader failure reads the same
            raise PriorError(f"deberta prior: cannot load the {model_type} multiple-choice model "
                             f"from {where} {model!r}: {_one_line(exc)}. " + _HOWTO) from exc
        incomplete = sorted(set(info.get("missing_keys", ())) | {
            str(k[0]) if isinstance(k, tuple) else str(k) for k in info.get("mismatched_keys", ())})
        if incomplete:
            shown = ", ".join(incomplete[:3]) + (" ..." if len(incomplete) > 3 else "")
            raise PriorError(f"deberta prior: the weights in {where} {model!r} lack {shown}, so "
                             "the model would be partly random. " + _HOWTO)
        try:
            self._net: Any = net.to(self.device).eval()
        except Exception as exc:  # e.g. out of GPU memory
            raise PriorError(f"deberta prior: cannot move the model to {self.device}: "
                             f"{_one_line(exc)}") from exc
        self._lock: threading.Lock = threading.Lock()

    def _check_vocabulary(self, where: str) -> None:
        """Refuse a tokenizer that reads plain English as unknown tokens.

        transformers builds an empty-vocabulary tokenizer for a DeBERTa folder without any
        tokenizer file instead of failing; every word would then be ``[UNK]``.
        """
        probe = QUESTIONS["object"].format(goal="chair")
        try:
            ids = list(self._tokenizer(probe, add_special_tokens=False)["input_ids"])
        except Exception as exc:  # any tokenizer failure reads the same
            raise PriorError(f"deberta prior: the tokenizer of {where} {self.model!r} cannot "
                             f"tokenise {probe!r}: {_one_line(exc)}. " + _HOWTO) from exc
        unk = getattr(self._tokenizer, "unk_token_id", None)
        if not ids or (unk is not None and 2 * sum(i == unk for i in ids) > len(ids)):
            raise PriorError(f"deberta prior: the tokenizer of {where} {self.model!r} reads "
                             f"{probe!r} as mostly unknown tokens (tokenizer files missing? it "
                             "needs tokenizer.json or spm.model). " + _HOWTO)

    @staticmethod
    def question(goal: str, kind: str) -> str:
        """The appendix's question for ``goal`` (read through ``readable``) and ``kind``.

        :raises PriorError: an unknown kind, an empty goal or one over
            :data:`MAX_GOAL_CHARS` characters.

        >>> DebertaBackend.question("tv_monitor", "room")
        'If you want to find a tv monitor, where should you go?'
        """
        check_kind(kind)
        text = readable(goal)
        if not text:
            raise PriorError("deberta prior: the goal is empty; give an object category such as "
                             "'chair'")
        if len(text) > MAX_GOAL_CHARS:
            raise PriorError(f"deberta prior: the goal is {len(text)} characters long (at most "
                             f"{MAX_GOAL_CHARS}); give an object category such as 'chair'")
        return QUESTIONS[kind].format(goal=text)

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """Score every candidate as an answer to the ``kind`` question about ``goal``.

        :param goal: goal object category, e.g. ``"chair"`` or ``"tv_monitor"``.
        :param candidates: object or room names (``_`` read as a space), any number.
        :param kind: ``"object"`` (what is the goal near) or ``"room"`` (where is it).
        :returns: float64 scores in [0, 1], one per candidate, in order: the model's logits
            linearly normalised (lowest -> 0, highest -> 1; all equal -> 0.5). Empty for no
            candidates.
        :raises PriorError: a bad goal or kind, an empty candidate, or a failure in the model.
        """
        question = self.question(goal, kind)
        choices = [readable(c) for c in candidates]
        if not choices:
            return np.zeros(0, np.float64)
        for raw, text in zip(candidates, choices, strict=True):
            if not text:
                raise PriorError(f"deberta prior: empty candidate {raw!r}")
        return linear_normalise(self.logits(question, choices))

    def logits(self, question: str, choices: Sequence[str]) -> npt.NDArray[np.float64]:
        """Raw multiple-choice logits (unitless, float64), one per choice, in order.

        All ``(question, choice)`` pairs are tokenised together (padded to the longest, at most
        ``max_length`` tokens), then fed in chunks of ``batch_size`` choices, each chunk one
        multiple-choice example of shape ``(1, n_choices, seq)``. Chunking is exact: the
        multiple-choice head flattens the choices into a batch of independent sequences and
        scores each alone (the choices only meet in the training loss's softmax), and every
        chunk carries the same padded tokens, so a choice's logit does not depend on which
        other choices share its chunk.

        :raises PriorError: a question that does not fit ``max_length``, or a model failure.
        """
        if not choices:
            return np.zeros(0, np.float64)
        import torch

        n = len(choices)
        with self._lock:
            try:
                enc = self._tokenizer([question] * n, list(choices), padding="longest",
                                      truncation="only_second", max_length=self.max_length,
                                      return_tensors="pt")
            except Exception as exc:  # e.g. the question alone is longer than max_length
                raise PriorError(f"deberta prior: cannot tokenise the question {question!r} "
                                 f"with {n} choices in {self.max_length} tokens: "
                                 f"{_one_line(exc)}; raise max_length or shorten the goal"
                                 ) from exc
            inputs = {k: enc[k] for k in _MODEL_INPUTS if k in enc}
            if "input_ids" not in inputs:
                raise PriorError(f"deberta prior: the tokenizer of {self.model!r} gave no "
                                 "input_ids")
            out: list[npt.NDArray[np.float64]] = []
            try:
                with torch.inference_mode():
                    for start in range(0, n, self.batch_size):
                        chunk = {k: v[start:start + self.batch_size].unsqueeze(0).to(self.device)
                                 for k, v in inputs.items()}
                        logits = self._net(**chunk).logits  # (1, n_choices)
                        out.append(logits.reshape(-1).float().cpu().numpy().astype(np.float64))
            except Exception as exc:  # any model failure reads the same
                raise PriorError(f"deberta prior: the {self.model_type} model {self.model!r} "
                                 f"failed on {n} choices: {_one_line(exc)}") from exc
        raw = np.concatenate(out)
        if raw.shape != (n,):
            raise PriorError(f"deberta prior: the model {self.model!r} gave {raw.size} scores for "
                             f"{n} choices; it is not a multiple-choice model")
        return raw

    def __repr__(self) -> str:
        """``DebertaBackend(model='...', type=deberta-v2, device=cpu)``."""
        return (f"DebertaBackend(model={self.model!r}, type={self.model_type}, "
                f"device={self.device})")
