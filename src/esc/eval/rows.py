"""The rows of an evaluation: a frontier method, optionally with its own prior backend.

A row is written ``METHOD`` or ``METHOD@PRIOR``: ``esc`` uses the run's prior (``--prior``,
the language model by default); ``esc@uniform`` is the same PSL machinery with no commonsense
(0.5 everywhere) and ``esc@oracle`` with the simulator's own placement weights
(:mod:`esc.reasoning.oracle`), the bounds of what a prior can do.
"""

from __future__ import annotations

from dataclasses import dataclass

from esc.planner.config import METHODS

PRIOR_METHODS = ("esc", "esc-object", "esc-room")  # the methods that read a prior


@dataclass(frozen=True)
class Row:
    """One row: the planner's method and the prior backend it uses (None: the run's)."""

    method: str
    prior: str | None = None

    @property
    def name(self) -> str:
        """``method`` or ``method@prior``: the row's name in records and tables."""
        return self.method if self.prior is None else f"{self.method}@{self.prior}"


def parse_row(spec: str) -> Row:
    """A row from ``METHOD[@PRIOR]``.

    >>> parse_row("esc@oracle")
    Row(method='esc', prior='oracle')

    :raises ValueError: for an unknown method or prior backend, or a prior on a method that
        reads none (one line, naming the valid choices).
    """
    from esc.reasoning.backend import PRIORS

    method, at, prior = spec.strip().partition("@")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (one of {', '.join(METHODS)})")
    if not at:
        return Row(method)
    if method not in PRIOR_METHODS:
        raise ValueError(f"{spec!r}: {method} reads no prior (a prior applies to "
                         f"{', '.join(PRIOR_METHODS)})")
    if prior not in PRIORS:
        raise ValueError(f"{spec!r}: unknown prior backend {prior!r} (one of "
                         f"{', '.join(PRIORS)})")
    return Row(method, prior)
