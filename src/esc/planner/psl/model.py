"""The PSL model of ESC frontier selection: rules, groundings, decisions, the one-hot loss,
the relaxed objective and the solver registry (see the package docstring)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
import numpy.typing as npt

from esc.registry import Registry

FloatArray = npt.NDArray[np.float64]

HINGES = ("linear", "squared")
LEVELS = ("object", "room", "distance", "constraint")

CONSTRAINT = "sum_constraint"
TIE_TOL = 1e-9
"""Two losses (or Choose values) closer than ``TIE_TOL * max(1, |best|)`` tie; ties go to the
lowest frontier index, also where floating-point rounding makes equal sums differ by an ulp."""


@dataclass(frozen=True)
class Rule:
    """One PSL rule of the ESC model.

    ``formula`` is the rule as PSL writes it without weight and hinge (``body -> head``, or the
    arithmetic constraint ``Choose(+F) = 1``); ``level`` is the reasoning level it belongs to
    (``object``, ``room``, ``distance`` or ``constraint``); ``weight`` is the rule weight
    (unitless, >= 0; ``None`` for the hard constraint); ``hinge`` is ``linear`` (p = 1) or
    ``squared`` (p = 2) and is ignored for the hard constraint.
    """

    name: str
    formula: str
    level: str
    weight: float | None = 1.0
    hinge: str = "linear"

    @property
    def hard(self) -> bool:
        """True for an unweighted rule (a hard constraint)."""
        return self.weight is None

    @property
    def squared(self) -> bool:
        """True when the potential is the squared hinge."""
        return not self.hard and self.hinge == "squared"

    @property
    def text(self) -> str:
        """The rule as PSL writes it: ``w: body -> head`` (``^2`` appended when squared), or
        ``constraint .`` for a hard rule."""
        if self.weight is None:
            return f"{self.formula} ."
        return f"{_format_weight(self.weight)}: {self.formula}" + (" ^2" if self.squared else "")


def _format_weight(weight: float) -> str:
    """A weight in the plain decimal form PSL's rule parser accepts (no exponent)."""
    text = f"{weight:.12f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


RULES: tuple[Rule, ...] = (
    Rule("object_pos", "IsCooccur(G, O) & IsNearObj(F, O) -> Choose(F)", "object"),
    Rule("object_neg", "!IsCooccur(G, O) & IsNearObj(F, O) -> !Choose(F)", "object"),
    Rule("room_pos", "IsCooccur(G, R) & IsNearRoom(F, R) -> Choose(F)", "room"),
    Rule("room_neg", "!IsCooccur(G, R) & IsNearRoom(F, R) -> !Choose(F)", "room"),
    Rule("short_dist", "ShortDist(F) -> Choose(F)", "distance"),
    Rule(CONSTRAINT, "Choose(+F) = 1", "constraint", weight=None),
)
"""The rule templates (weight 1.0, linear hinge); :func:`rules_for` picks and weighs them."""

_BY_NAME = {r.name: r for r in RULES}
_POSITIVE = ("object_pos", "room_pos", "short_dist")
_NEGATIVE = ("object_neg", "room_neg")


def rules_for(use_object: bool, use_room: bool, hinge: str = "linear") -> list[Rule]:
    """The active rules of a method, weighted as in the paper's appendix: 1.0 each, 2.0 on
    ``short_dist`` when both object and room reasoning are on. The hard sum constraint is
    always included (all solvers require it); ``use_object = use_room = False`` is the
    closest-frontier baseline expressed in PSL.

    >>> [r.text for r in rules_for(False, False)]
    ['1.0: ShortDist(F) -> Choose(F)', 'Choose(+F) = 1 .']
    """
    if hinge not in HINGES:
        raise ValueError(f"hinge must be one of {HINGES}, got {hinge!r}")
    levels = {"distance"} | ({"object"} if use_object else set()) | (
        {"room"} if use_room else set())
    out: list[Rule] = []
    for r in RULES:
        if r.hard:
            out.append(r)
        elif r.level in levels:
            w = 2.0 if (r.name == "short_dist" and use_object and use_room) else 1.0
            out.append(replace(r, weight=w, hinge=hinge))
    return out


def _check_rules(rules: Sequence[Rule]) -> dict[str, Rule]:
    """The weighted rules by name; ValueError for unknown, duplicated or malformed rules or a
    missing sum constraint."""
    out: dict[str, Rule] = {}
    seen_constraint = False
    for r in rules:
        if r.name not in _BY_NAME:
            raise ValueError(f"unknown rule {r.name!r}; known: {sorted(_BY_NAME)}")
        if r.formula != _BY_NAME[r.name].formula:
            raise ValueError(f"rule {r.name!r} has formula {r.formula!r}, the solvers implement "
                             f"{_BY_NAME[r.name].formula!r}")
        if r.name == CONSTRAINT:
            if seen_constraint:
                raise ValueError("the sum constraint is given twice")
            if r.weight is not None:
                raise ValueError("the sum constraint is a hard rule: its weight must be None")
            seen_constraint = True
            continue
        if r.name in out:
            raise ValueError(f"rule {r.name!r} is given twice")
        if r.weight is None or not math.isfinite(r.weight) or r.weight < 0:
            raise ValueError(f"rule {r.name!r} needs a finite weight >= 0, got {r.weight!r}")
        if r.hinge not in HINGES:
            raise ValueError(f"rule {r.name!r}: hinge must be one of {HINGES}, got {r.hinge!r}")
        out[r.name] = r
    if not seen_constraint:
        raise ValueError(f"the rules must include the hard constraint {CONSTRAINT!r} "
                         "(Choose(+F) = 1 .)")
    return out


# -- groundings -------------------------------------------------------------------------------

def _as_truth(name: str, value: object, ndim: int) -> FloatArray:
    """``value`` as a read-only float64 array of ``ndim`` dimensions with entries in [0, 1]."""
    arr = np.array(value, dtype=np.float64)
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} has non-finite values")
    if arr.size and (arr.min() < 0.0 or arr.max() > 1.0):
        raise ValueError(f"{name} must lie in [0, 1], got values in "
                         f"[{arr.min():.6g}, {arr.max():.6g}]")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Groundings:
    """The observed atoms of one frontier selection, all truth values in [0, 1].

    - ``cooccur_obj`` (O,): ``IsCooccur(G, o)``, the language-model prior of the goal near
      object class ``o``;
    - ``cooccur_room`` (R,): ``IsCooccur(G, r)``, the prior of the goal in room class ``r``;
    - ``near_obj`` (F, O): ``IsNearObj(f, o)``, the detection confidence of object ``o`` if it
      is within ``d_o`` of frontier ``f``, else 0;
    - ``near_room`` (F, R): ``IsNearRoom(f, r)``, likewise for rooms within ``d_r``;
    - ``short_dist`` (F,): ``ShortDist(f)``, 1 for the nearest frontier, smaller for far ones.

    Arrays are copied to read-only float64; ValueError on bad shapes, ranges or ``F = 0``.
    """

    cooccur_obj: FloatArray
    cooccur_room: FloatArray
    near_obj: FloatArray
    near_room: FloatArray
    short_dist: FloatArray

    def __post_init__(self) -> None:
        for name, ndim in (("cooccur_obj", 1), ("cooccur_room", 1), ("near_obj", 2),
                           ("near_room", 2), ("short_dist", 1)):
            object.__setattr__(self, name, _as_truth(name, getattr(self, name), ndim))
        f = self.short_dist.shape[0]
        if f == 0:
            raise ValueError("there must be at least one frontier (short_dist is empty)")
        for name, cols, what in (("near_obj", self.cooccur_obj.shape[0], "cooccur_obj"),
                                 ("near_room", self.cooccur_room.shape[0], "cooccur_room")):
            shape = getattr(self, name).shape
            if shape != (f, cols):
                raise ValueError(f"{name} must have shape (F, {what.split('_')[1][0].upper()}) "
                                 f"= ({f}, {cols}) from short_dist and {what}, got {shape}")

    @property
    def n_frontiers(self) -> int:
        """F, the number of candidate frontiers."""
        return int(self.short_dist.shape[0])

    @property
    def n_objects(self) -> int:
        """O, the number of object classes."""
        return int(self.cooccur_obj.shape[0])

    @property
    def n_rooms(self) -> int:
        """R, the number of room classes."""
        return int(self.cooccur_room.shape[0])


@dataclass(frozen=True)
class Decision:
    """The outcome of one frontier selection.

    - ``choice``: index of the chosen frontier;
    - ``loss`` (F,): the total weighted potential (unitless) of the one-hot assignment
      "choose k", for every k (every solver fills it, so the frontiers can be compared);
    - ``contributions``: weighted rule name -> (F,) contribution of that rule to ``loss``
      (summed over its groundings); the contributions sum to ``loss``; the hard constraint is
      satisfied by every one-hot assignment and has no entry;
    - ``choose`` (F,): the solver's Choose values (one-hot for ``onehot``/``bruteforce``,
      the continuous MAP state for ``admm``/``psl``);
    - ``objective``: the total weighted potential at ``choose``;
    - ``solver``: the solver's name;
    - ``iterations``: optimiser iterations (0 for one-hot, -1 where PSL does not report it);
    - ``converged``: False when ADMM stopped at ``max_iter``.
    """

    choice: int
    loss: FloatArray
    contributions: dict[str, FloatArray]
    choose: FloatArray
    objective: float
    solver: str
    iterations: int = 0
    converged: bool = True


class Solver(Protocol):
    """What :data:`SOLVERS` holds: a MAP solver of the ESC PSL model."""

    def __call__(self, groundings: Groundings, rules: Sequence[Rule]) -> Decision:
        """The chosen frontier of ``groundings`` under ``rules`` (checked ESC rules, the sum
        constraint included); ``Decision.solver`` is the registered name."""
        ...


SOLVERS: Registry[Solver] = Registry(
    "solver", modules=("esc.planner.psl.onehot", "esc.planner.psl.admm",
                       "esc.planner.psl.engine"))
"""PSL solvers by name (the planner's ``solver`` parameter); one ``@SOLVERS.register`` line each.
A solver in another module adds that module to ``modules`` (docs/extending.md)."""


def _argbest(values: FloatArray, lowest: bool) -> int:
    """Index of the smallest (``lowest``) or largest value; near-ties go to the lowest index."""
    best = float(values.min() if lowest else values.max())
    tol = TIE_TOL * max(1.0, abs(best))
    hit = values <= best + tol if lowest else values >= best - tol
    return int(np.flatnonzero(hit)[0])


def _h(x: FloatArray, squared: bool) -> FloatArray:
    """The hinge exponent: ``x`` or ``x**2``."""
    return x * x if squared else x


def _bodies(g: Groundings) -> dict[str, FloatArray]:
    """The Łukasiewicz body truth of every ground rule, by rule: (F, O), (F, R) or (F,).

    Positive rules: ``max(0, c + n - 1)``; negative: ``max(0, (1 - c) + n - 1) = max(0, n - c)``;
    short_dist: ``s``.
    """
    return {
        "object_pos": np.maximum(0.0, g.cooccur_obj[None, :] + g.near_obj - 1.0),
        "object_neg": np.maximum(0.0, g.near_obj - g.cooccur_obj[None, :]),
        "room_pos": np.maximum(0.0, g.cooccur_room[None, :] + g.near_room - 1.0),
        "room_neg": np.maximum(0.0, g.near_room - g.cooccur_room[None, :]),
        "short_dist": g.short_dist,
    }


def _per_frontier(body: FloatArray, rule: Rule) -> FloatArray:
    """(F,) the weighted potential a frontier's groundings of ``rule`` pay when they pay."""
    assert rule.weight is not None
    pot = _h(body, rule.squared)
    return rule.weight * (pot.sum(axis=1) if pot.ndim == 2 else pot)


def onehot_losses(groundings: Groundings,
                  rules: Sequence[Rule]) -> tuple[FloatArray, dict[str, FloatArray]]:
    """``L(k) = sum_f P_f - P_k + N_k`` for every k and each rule's share of it, vectorised."""
    weighted = _check_rules(rules)
    bodies = _bodies(groundings)
    contributions: dict[str, FloatArray] = {}
    for name, rule in weighted.items():
        per = _per_frontier(bodies[name], rule)
        contributions[name] = per.sum() - per if name in _POSITIVE else per
    loss = np.zeros(groundings.n_frontiers)
    for c in contributions.values():
        loss = loss + c
    return loss, contributions


def relaxed_objective(groundings: Groundings, rules: Sequence[Rule],
                      choose: npt.ArrayLike) -> float:
    """The HL-MRF energy ``sum_i w_i phi_i(Y)`` of Choose values ``choose`` (F,) (the hard
    constraint is not checked here)."""
    weighted = _check_rules(rules)
    y = np.asarray(choose, dtype=np.float64)
    if y.shape != (groundings.n_frontiers,):
        raise ValueError(f"choose must have shape ({groundings.n_frontiers},), got {y.shape}")
    bodies = _bodies(groundings)
    total = 0.0
    for name, rule in weighted.items():
        assert rule.weight is not None
        b = bodies[name]
        yy = y[:, None] if b.ndim == 2 else y
        dist = np.maximum(0.0, b - yy) if name in _POSITIVE else np.maximum(0.0, b - 1.0 + yy)
        total += rule.weight * float(_h(dist, rule.squared).sum())
    return total


def solve(groundings: Groundings, rules: Sequence[Rule], solver: str) -> Decision:
    """Select a frontier with the solver registered as ``solver`` in :data:`SOLVERS`
    (``onehot``, ``admm``, ``psl``, ...); ValueError for an unknown name."""
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    return SOLVERS.get(solver)(groundings, rules)
