"""Prior tables for a goal: validation, the on-disk cache, and the backend loaded on demand.

Shared by ``reasoning_node`` and ``esc prior``. The backend is the one registered in
:data:`esc.reasoning.backend.PRIORS` under the ``backend`` parameter; it is built only when a
table is not in the cache, so a cached goal never loads a model.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from esc.goals import MAX_GOAL_CHARS, GoalError, parse_goal
from esc.perception.prompts import normalise_phrase
from esc.reasoning.backend import (
    PRIORS,
    PriorBackend,
    PriorError,
    PriorFactory,
    check_kind,
    settings_args,
)
from esc.reasoning.cache import PriorCache
from esc.reasoning.config import ReasoningConfig

__all__ = ["MAX_GOAL_CHARS", "PriorResult", "PriorService", "check_goal", "non_english"]


@dataclass(frozen=True)
class PriorResult:
    """One scored table."""

    goal: str
    kind: str
    candidates: list[str]
    scores: list[float]
    backend: str
    model: str
    prompt_version: str
    cached: bool
    seconds: float  # wall time to produce it (model load included on a first call)


def check_goal(goal: str) -> str:
    """The normalised goal (the graph's one rule, :func:`esc.goals.parse_goal`), or
    :class:`PriorError` for an empty or absurd one."""
    try:
        return parse_goal(goal)
    except GoalError as exc:
        raise PriorError(str(exc)) from None


def non_english(candidates: Sequence[str]) -> list[str]:
    """Candidates with letters outside ASCII (the offline models read English)."""
    return [c for c in candidates if any(ch.isalpha() and not ch.isascii() for ch in c)]


class PriorService:
    """Scores tables with the configured backend, through the cache.

    :param config: backend choice, the shared settings and (in ``config.backends``) the
        backends' own.
    """

    def __init__(self, config: ReasoningConfig) -> None:
        self.config = config
        self.cache = PriorCache(config.cache_dir or None) if config.use_cache else None
        self._backend: PriorBackend | None = None
        self._lock = threading.Lock()
        self.load_seconds = 0.0
        self.load_error: PriorError | None = None

    def warm_up(self) -> threading.Thread:
        """Start loading the backend in a background thread (a cache hit never waits for
        it); a load failure is kept in ``load_error`` and raised again on first use."""

        def load() -> None:
            try:
                self.backend()
            except PriorError as exc:
                self.load_error = exc

        thread = threading.Thread(target=load, name="prior-warm-up", daemon=True)
        thread.start()
        return thread

    def factory(self) -> PriorFactory:
        """The registered backend class named by ``config.backend``; raises PriorError."""
        try:
            return PRIORS.get(self.config.backend)
        except KeyError as exc:
            raise PriorError(str(exc)) from None

    @property
    def loads_model(self) -> bool:
        """Whether the backend loads a language model (that reads English): worth loading
        while the graph starts."""
        return bool(getattr(self.factory(), "loads_model", False))

    def identity(self) -> tuple[str, str, str]:
        """(backend, model, prompt version) — known without loading anything when the
        backend class has ``identity(config)``; otherwise the backend is built."""
        known = getattr(self.factory(), "identity", None)
        if known is not None:
            name, model, version = known(self.config, *settings_args(self.config))
            return str(name), str(model), str(version)
        backend = self.backend()
        return backend.name, backend.model, backend.prompt_version

    def backend(self) -> PriorBackend:
        """The backend, built on first use (may load a model); raises PriorError."""
        with self._lock:
            if self._backend is None:
                self._backend = self._build()
            return self._backend

    def _build(self) -> PriorBackend:
        factory = self.factory()
        t0 = time.perf_counter()
        backend = factory.from_config(self.config, *settings_args(self.config))
        self.load_seconds = time.perf_counter() - t0
        return backend

    def table(self, goal: str, candidates: Sequence[str], kind: str) -> PriorResult:
        """Scores of ``candidates`` for ``goal``; raises PriorError with a one-line reason."""
        check_kind(kind)
        g = check_goal(goal)
        cands = list(dict.fromkeys(normalise_phrase(x) for x in candidates if x.strip()))
        if kind == "object":
            cands = [x for x in cands if x != g]
        t0 = time.perf_counter()
        name, model, version = self.identity()
        cacheable = self.cache is not None and bool(getattr(self.factory(), "cacheable", True))
        if cacheable and self.cache is not None:
            hit = self.cache.get(name, model, version, g, kind, cands)
            if hit is not None:
                return PriorResult(g, kind, cands, hit, name, model, version, True,
                                   time.perf_counter() - t0)
        scores = np.asarray(self.backend().score(g, cands, kind), np.float64)
        if scores.shape != (len(cands),) or not np.all(np.isfinite(scores)) or (
                scores.size and (scores.min() < 0 or scores.max() > 1)):
            raise PriorError(f"backend {name} returned scores outside [0, 1] or of the wrong "
                             "length")
        out = [float(s) for s in scores]
        if cacheable and self.cache is not None:
            self.cache.put(name, model, version, g, kind, cands, out)
        return PriorResult(g, kind, cands, out, name, model, version, False,
                           time.perf_counter() - t0)
