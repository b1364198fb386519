"""The rows of an evaluation: a frontier method, optionally with its own prior backend.

A row is written ``METHOD`` or ``METHOD@PRIOR``: ``esc`` uses the run's prior (``--prior``,
the language model by default); ``esc@uniform`` is the same PSL machinery with no commonsense
(0.5 everywhere) and ``esc@oracle`` with the simulator's own placement weights
(:mod:`esc.reasoning.oracle`), the bounds of what a prior can do.
"""

from __future__ import annotations

from dataclasses import dataclass

from esc.planner.methods import METHODS, reads_prior

TRUTH_ROOMS = "+truth-rooms"  # a diagnostic: the planner's room layer from the house itself


@dataclass(frozen=True)
class Row:
    """One row: the planner's method, the prior backend it uses (None: the run's), and
    whether its room layer is the ground truth (``METHOD+truth-rooms``: every cell the robot
    has mapped, labelled with the true type of the room it lies in, confidence 1; a
    diagnostic of what the paper's room boxes cost, inproc only)."""

    method: str
    prior: str | None = None
    truth_rooms: bool = False

    @property
    def name(self) -> str:
        """``method[+truth-rooms][@prior]``: the row's name in records and tables."""
        base = self.method + (TRUTH_ROOMS if self.truth_rooms else "")
        return base if self.prior is None else f"{base}@{self.prior}"


def parse_row(spec: str) -> Row:
    """A row from ``METHOD[@PRIOR]``.

    >>> parse_row("esc@oracle")
    Row(method='esc', prior='oracle', truth_rooms=False)

    :raises ValueError: for an unknown method or prior backend, or a prior on a method that
        reads none (one line, naming the valid choices).
    """
    from esc.reasoning.backend import PRIORS

    method, at, prior = spec.strip().partition("@")
    truth = method.endswith(TRUTH_ROOMS)
    if truth:
        method = method[:-len(TRUTH_ROOMS)]
        if method not in METHODS or not getattr(METHODS.get(method), "use_rooms", False):
            raise ValueError(f"{spec!r}: {TRUTH_ROOMS} applies to a method that reads rooms "
                             "(esc, esc-room)")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (one of {', '.join(METHODS)})")
    if not at:
        return Row(method, truth_rooms=truth)
    if not reads_prior(method):
        prior_methods = [m for m in METHODS if reads_prior(m)]
        raise ValueError(f"{spec!r}: {method} reads no prior (a prior applies to "
                         f"{', '.join(prior_methods)})")
    if prior not in PRIORS:
        raise ValueError(f"{spec!r}: unknown prior backend {prior!r} (one of "
                         f"{', '.join(PRIORS)})")
    return Row(method, prior, truth)
