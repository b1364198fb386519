"""The interface every prior backend implements, and the paper's questions (appendix A.2).

A backend answers: for goal G, how likely is G near each candidate object (``kind="object"``)
or inside each candidate room (``kind="room"``)? Scores are in [0, 1]; they become the values
of ``IsCooccur(G, O)`` / ``IsCooccur(G, R)`` in the PSL rules.

Backends are registered by name in :data:`PRIORS`, each with its own settings class when it
has settings (``chat``: :class:`~esc.reasoning.chat.ChatSettings`, the parameters ``chat.*``);
the ``backend`` parameter of ``reasoning_node`` and ``esc prior --backend`` choose among them
(docs/extending.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import numpy.typing as npt

from esc.registry import Registry

if TYPE_CHECKING:
    from esc.reasoning.config import ReasoningConfig

KINDS = ("object", "room")

# The two questions of the paper's appendix (DeBERTa): object-level and room-level reasoning.
QUESTIONS = {
    "object": "What is a {goal} likely to be near?",
    "room": "If you want to find a {goal}, where should you go?",
}

# The paper's ChatGPT prompt: "Among P_r / P_o, can you give the scores of likelihood to find
# a Goal Object inside / nearby?"
CHAT_PROMPTS = {
    "object": "Among {candidates}, can you give the scores of likelihood to find a {goal} "
              "nearby?",
    "room": "Among {candidates}, can you give the scores of likelihood to find a {goal} "
            "inside?",
}


class PriorError(RuntimeError):
    """A backend could not score (model missing, endpoint down, unparsable answer...).

    The message is one line, fit for ``/esc/status``; it never contains a secret.
    """


class PriorBackend(Protocol):
    """Scores a goal against candidates of one kind."""

    name: str  # its name in PRIORS: "embedding", "deberta", "chat", "table", "uniform"
    model: str  # model folder, hub id, endpoint model name or table file
    prompt_version: str  # changes whenever the wording or scoring changes (cache key)

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """Scores in [0, 1], one per candidate, in order; raises :class:`PriorError`."""
        ...


class PriorFactory(Protocol):
    """What :data:`PRIORS` holds: a backend class, used through its class-level members.

    Required: ``from_config(config)``, the backend built from the node's
    :class:`~esc.reasoning.config.ReasoningConfig` (may load a model; raises
    :class:`PriorError`, e.g. for a missing ``model``); a backend registered with ``config=``
    its settings class is called ``from_config(config, settings)`` with the filled instance
    (and ``identity`` below likewise). Optional, read with defaults by
    :class:`esc.reasoning.service.PriorService`:

    - ``identity(config[, settings]) -> (name, model, prompt_version)``: the cache key known
      without building the backend, so a cached goal loads no model (default: build it and
      read its attributes);
    - ``cacheable: bool``: serve and store its tables in the on-disk cache (default true; false
      for backends that are cheaper than a cache look-up, such as ``table`` and ``uniform``);
    - ``loads_model: bool``: it loads a language model that reads English; reasoning_node starts
      loading it at start-up and warns about non-English candidates (default false);
    - ``wraps: str``: the name of the parameter that chooses a backend it wraps (the controls:
      ``"control_of"``), so the node declares that backend's settings too (default none).
    """

    def from_config(self, config: ReasoningConfig, /, *settings: Any) -> PriorBackend:
        """The backend for ``config`` (and its settings); raises :class:`PriorError`."""
        ...


PRIORS: Registry[PriorFactory] = Registry(
    "prior backend",
    modules=("esc.reasoning.embedding", "esc.reasoning.deberta", "esc.reasoning.chat",
             "esc.reasoning.table", "esc.reasoning.uniform", "esc.reasoning.oracle",
             "esc.reasoning.controls"),
    requires=("from_config",))
"""Prior backends by name (the ``backend`` parameter); one ``@PRIORS.register`` line each."""


def settings_args(config: ReasoningConfig) -> tuple[Any, ...]:
    """What ``config.backend``'s factory takes after ``config``: ``(settings,)`` when it was
    registered with settings (``config.backends``' entry, else the defaults), else nothing.

    :raises PriorError: an unknown backend.
    """
    try:
        if PRIORS.config(config.backend) is None:
            return ()
        return (PRIORS.settings(config.backend, config.backends),)
    except KeyError as exc:
        raise PriorError(str(exc)) from None


def check_kind(kind: str) -> None:
    """Raise :class:`PriorError` unless ``kind`` is ``object`` or ``room``."""
    if kind not in KINDS:
        raise PriorError(f"unknown kind {kind!r} (object or room)")


def linear_normalise(raw: Sequence[float] | npt.NDArray[np.floating]
                     ) -> npt.NDArray[np.float64]:
    """Map raw scores linearly onto [0, 1] (min -> 0, max -> 1), as the paper does.

    All-equal scores carry no preference and map to 0.5; non-finite scores raise.

    >>> linear_normalise([2.0, 4.0, 3.0]).tolist()
    [0.0, 1.0, 0.5]
    >>> linear_normalise([7.0, 7.0]).tolist()
    [0.5, 0.5]
    """
    a = np.asarray(raw, np.float64)
    if a.size == 0:
        return a
    if not np.all(np.isfinite(a)):
        raise PriorError("the model returned non-finite scores")
    lo, hi = float(a.min()), float(a.max())
    if hi - lo < 1e-12:
        return np.full(a.shape, 0.5)
    return (a - lo) / (hi - lo)


def readable(label: str) -> str:
    """A candidate as a language model should read it: ``chest_of_drawers`` -> ``chest of
    drawers``."""
    return " ".join(label.replace("_", " ").split())
