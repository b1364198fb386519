"""The PSL model of ESC frontier selection and three MAP solvers (paper section 3.3, appendix A.3).

The model, in PSL's own notation (``G`` the goal, ``O`` an object class, ``R`` a room class,
``F`` a candidate frontier)::

    w: IsCooccur(G, O) & IsNearObj(F, O) -> Choose(F)        object_pos
    w: !IsCooccur(G, O) & IsNearObj(F, O) -> !Choose(F)      object_neg
    w: IsCooccur(G, R) & IsNearRoom(F, R) -> Choose(F)       room_pos
    w: !IsCooccur(G, R) & IsNearRoom(F, R) -> !Choose(F)     room_neg
    w: ShortDist(F) -> Choose(F)                             short_dist
    Choose(+F) = 1 .                                         sum_constraint (hard)

All atom values are truth values in [0, 1] (unitless). Under Łukasiewicz semantics a ground rule
``body -> head`` has the distance to satisfaction ``max(0, body - head)`` with
``a & b = max(0, a + b - 1)`` and ``!a = 1 - a``; its potential is ``w`` times that distance
(``linear`` hinge, ``p = 1``) or its square (``squared`` hinge, ``p = 2``).

One-hot loss. With ``Choose = e_k`` (frontier ``k`` chosen, the others 0) every ground rule of a
frontier ``f`` pays as follows (``h(x) = x`` or ``x**2``, ``c`` the prior, ``n`` the near value,
``s`` the short distance):

- a positive rule of ``f`` pays ``w h(max(0, c + n - 1))`` (resp. ``w h(s)``) when ``f != k``
  (head 0) and nothing when ``f == k`` (head 1, the body is at most 1);
- a negative rule of ``f`` pays ``w h(max(0, n - c))`` when ``f == k`` (head ``!1 = 0``) and
  nothing when ``f != k`` (head 1).

With ``P_f`` the sum of the positive potentials of frontier ``f`` and ``N_f`` that of its
negative potentials (each over every object or room)::

    L(k) = sum_f P_f - P_k + N_k

so the one-hot solver is ``O(F (O + R))`` and the contribution of a positive rule to ``L(k)`` is
``sum_f P_f - P_k`` (the other frontiers pay it), that of a negative rule is ``N_k``.

Solvers: :func:`solve_onehot` (the paper's), :func:`solve_admm` (consensus ADMM on the convex
relaxation, Bach et al. 2017), :func:`solve_psl` (the real PSL engine through ``pslpython``),
and :func:`solve_bruteforce` (a plain-loop reference of the one-hot loss, for tests).
"""

from __future__ import annotations

import math
import re
import shutil
import statistics
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any, Protocol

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


SOLVERS: Registry[Solver] = Registry("solver", modules=(__name__,))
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


# -- one-hot and brute force ------------------------------------------------------------------

def _onehot(k: int, n: int) -> FloatArray:
    y = np.zeros(n)
    y[k] = 1.0
    return y


@SOLVERS.register("onehot", help="the paper's: the best one-hot assignment, exact and fast")
def solve_onehot(groundings: Groundings, rules: Sequence[Rule]) -> Decision:
    """The paper's one-hot solver: the frontier whose one-hot assignment has the lowest loss."""
    loss, contributions = onehot_losses(groundings, rules)
    k = _argbest(loss, lowest=True)
    return Decision(k, loss, contributions, _onehot(k, groundings.n_frontiers),
                    float(loss[k]), "onehot", 0)


def solve_bruteforce(groundings: Groundings, rules: Sequence[Rule]) -> Decision:
    """Reference: enumerate every one-hot assignment and evaluate every ground rule with plain
    Python loops and the Łukasiewicz operators (``O(F^2 (O + R))``, for tests)."""
    weighted = _check_rules(rules)

    def land(a: float, b: float) -> float:
        return max(0.0, a + b - 1.0)

    def potential(rule: Rule, body: float, head: float) -> float:
        assert rule.weight is not None
        d = max(0.0, body - head)
        return rule.weight * (d * d if rule.squared else d)

    nf = groundings.n_frontiers
    co = [float(v) for v in groundings.cooccur_obj]
    cr = [float(v) for v in groundings.cooccur_room]
    no = groundings.near_obj.tolist()
    nr = groundings.near_room.tolist()
    sd = [float(v) for v in groundings.short_dist]
    loss = np.zeros(nf)
    contributions = {name: np.zeros(nf) for name in weighted}
    for k in range(nf):
        choose = [1.0 if f == k else 0.0 for f in range(nf)]
        for name, rule in weighted.items():
            total = 0.0
            for f in range(nf):
                y = choose[f]
                if name == "short_dist":
                    total += potential(rule, sd[f], y)
                    continue
                prior, near = (co, no[f]) if name.startswith("object") else (cr, nr[f])
                for j in range(len(prior)):
                    if name.endswith("_pos"):
                        total += potential(rule, land(prior[j], near[j]), y)
                    else:
                        total += potential(rule, land(1.0 - prior[j], near[j]), 1.0 - y)
            contributions[name][k] = total
            loss[k] += total
    k = _argbest(loss, lowest=True)
    return Decision(k, loss, contributions, _onehot(k, nf), float(loss[k]), "bruteforce", 0)


def enumerated_onehot_losses(groundings: Groundings, rules: Sequence[Rule]) -> FloatArray:
    """(F,) the one-hot losses by evaluating the full energy at every vertex ``e_k`` at once
    (an (F, F, O) tensor): the brute-force enumeration vectorised, independent of the
    ``L(k) = sum P - P_k + N_k`` shortcut; for checks at sizes where the loops are too slow."""
    weighted = _check_rules(rules)
    bodies = _bodies(groundings)
    eye = np.eye(groundings.n_frontiers)  # eye[k, f] = Choose(f) under assignment k
    loss = np.zeros(groundings.n_frontiers)
    for name, rule in weighted.items():
        assert rule.weight is not None
        b = bodies[name]
        y = eye[:, :, None] if b.ndim == 2 else eye
        dist = np.maximum(0.0, b[None] - y) if name in _POSITIVE else np.maximum(
            0.0, b[None] - 1.0 + y)
        pot = _h(dist, rule.squared)
        loss += rule.weight * pot.reshape(groundings.n_frontiers, -1).sum(axis=1)
    return loss


# -- ADMM -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Potentials:
    """The ground hinges ``w * max(0, a * y[var] + c) ** p`` that can be non-zero on [0, 1]."""

    var: npt.NDArray[np.intp]
    a: FloatArray
    c: FloatArray
    w: FloatArray
    squared: npt.NDArray[np.bool_]


def _potentials(groundings: Groundings, weighted: Mapping[str, Rule]) -> _Potentials:
    """Every ground rule as one hinge over a single Choose atom, vectorised by rule.

    Positive: ``max(0, body - y)`` (a = -1, c = body); negative: ``max(0, body - 1 + y)``
    (a = +1, c = body - 1). Groundings with ``body = 0`` are identically 0 on [0, 1] and are
    dropped, as PSL drops trivially satisfied ground rules.
    """
    bodies = _bodies(groundings)
    parts: list[tuple[npt.NDArray[np.intp], FloatArray, FloatArray, FloatArray,
                      npt.NDArray[np.bool_]]] = []
    for name, rule in weighted.items():
        assert rule.weight is not None
        b = bodies[name]
        b2 = b if b.ndim == 2 else b[:, None]
        f_idx, j_idx = np.nonzero(b2 > 0.0)
        vals = b2[f_idx, j_idx]
        m = vals.shape[0]
        if name in _POSITIVE:
            a, c = -np.ones(m), vals
        else:
            a, c = np.ones(m), vals - 1.0
        parts.append((f_idx.astype(np.intp), a, c, np.full(m, rule.weight),
                      np.full(m, rule.squared)))
    if not parts:
        empty = np.zeros(0)
        return _Potentials(np.zeros(0, np.intp), empty, empty, empty, np.zeros(0, bool))
    return _Potentials(*(np.concatenate(p) for p in zip(*parts, strict=True)))


def admm_map(groundings: Groundings, rules: Sequence[Rule], rho: float = 1.0,
             max_iter: int = 20000, tol: float = 1e-6) -> tuple[FloatArray, int, bool]:
    """Consensus ADMM MAP inference of the relaxed HL-MRF over Choose in [0, 1]^F with
    ``sum Choose = 1``.

    Every ground potential keeps a local copy ``z_j`` of its Choose atom and a scaled dual
    ``u_j``; the hard constraint keeps a local copy of all F atoms. One iteration: closed-form
    local minimisation of ``w phi(z) + rho/2 (z - v)^2`` with ``v = y - u`` (linear hinge: a
    step of at most ``w / rho`` clipped at the hinge; squared hinge: a Newton step; constraint:
    projection onto the hyperplane ``sum z = 1``), consensus (average of ``z + u`` over the
    copies of each atom, clipped to [0, 1]), dual ascent ``u += z - y``. Stops when the primal
    and dual residuals are below ``sqrt(n) tol + tol * scale`` (Boyd et al. 2011, 3.3.1), ``n``
    the number of local copies. Returns (Choose values projected onto the feasible set by
    :func:`project_feasible`, iterations, converged).
    """
    if rho <= 0 or not math.isfinite(rho):
        raise ValueError(f"rho must be a positive finite step size, got {rho}")
    if max_iter < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter}")
    weighted = _check_rules(rules)
    pot = _potentials(groundings, weighted)
    nf = groundings.n_frontiers
    step = pot.w / rho                      # linear: the largest move of a local copy
    shrink = 2.0 * pot.w / (rho + 2.0 * pot.w)  # squared: Newton step factor (a^2 = 1)
    counts = np.bincount(pot.var, minlength=nf).astype(np.float64) + 1.0  # + constraint copy
    n_copies = float(counts.sum())
    y = np.full(nf, 1.0 / nf)
    z = y[pot.var].copy()
    u = np.zeros_like(z)                    # scaled duals of the potentials' copies
    zc = y.copy()                           # the constraint's copy of every atom
    uc = np.zeros(nf)
    it = 0
    converged = False
    for it in range(1, max_iter + 1):  # noqa: B007 (the count is returned)
        v = y[pot.var] - u
        lin = pot.a * v + pot.c
        move = np.where(pot.squared, shrink * np.maximum(lin, 0.0),
                        np.clip(lin, 0.0, step))
        z = v - pot.a * move
        vc = y - uc
        zc = vc - (vc.sum() - 1.0) / nf
        y_old = y
        acc = np.bincount(pot.var, weights=z + u, minlength=nf) + zc + uc
        y = np.clip(acc / counts, 0.0, 1.0)
        r_pot = z - y[pot.var]
        r_c = zc - y
        u = u + r_pot
        uc = uc + r_c
        primal = math.sqrt(float(r_pot @ r_pot + r_c @ r_c))
        dy = y - y_old
        dual = rho * math.sqrt(float(counts @ (dy * dy)))
        eps_pri = math.sqrt(n_copies) * tol + tol * max(
            math.sqrt(float(z @ z + zc @ zc)), math.sqrt(float(counts @ (y * y))))
        eps_dual = math.sqrt(n_copies) * tol + tol * rho * math.sqrt(float(u @ u + uc @ uc))
        if primal <= eps_pri and dual <= eps_dual:
            converged = True
            break
    return project_feasible(y), it, converged


def project_feasible(v: npt.ArrayLike, iterations: int = 100) -> FloatArray:
    """Euclidean projection of ``v`` (F,) onto ``{y in [0, 1]^F : sum y = 1}``:
    ``clip(v - tau, 0, 1)`` with the shift ``tau`` found by bisection (the sum is monotone in
    ``tau``). ADMM's consensus point meets the constraint only to ``O(tol sqrt(n))``; the
    projection makes the reported Choose values feasible, so their energy is an upper bound of
    the relaxed optimum."""
    x = np.asarray(v, dtype=np.float64)
    lo, hi = float(x.min()) - 1.0, float(x.max())  # sum(clip(x - lo)) >= 1 >= sum(clip(x - hi))
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if np.clip(x - mid, 0.0, 1.0).sum() > 1.0:
            lo = mid
        else:
            hi = mid
    y = np.clip(x - 0.5 * (lo + hi), 0.0, 1.0)
    return y


@SOLVERS.register("admm", help="consensus ADMM on the convex relaxation")
def solve_admm(groundings: Groundings, rules: Sequence[Rule], rho: float = 1.0,
               max_iter: int = 20000, tol: float = 1e-6) -> Decision:
    """MAP of the convex relaxation by consensus ADMM (:func:`admm_map`); the frontier with the
    largest Choose value is chosen. ``loss``/``contributions`` are the one-hot losses."""
    y, iterations, converged = admm_map(groundings, rules, rho, max_iter, tol)
    loss, contributions = onehot_losses(groundings, rules)
    return Decision(_argbest(y, lowest=False), loss, contributions, y,
                    relaxed_objective(groundings, rules, y), "admm", iterations, converged)


# -- real PSL ---------------------------------------------------------------------------------

class PSLUnavailable(RuntimeError):  # noqa: N818 (the name the planner API uses)
    """The PSL engine cannot run here (no pslpython, no bundled jar, or no Java VM)."""


_PREDICATES = (("IsCooccur", 2), ("IsNearObj", 2), ("IsNearRoom", 2), ("ShortDist", 1),
               ("Choose", 1))


def _psl_rule_text(rule: Rule) -> str:
    """The rule text sent to PSL. ``G`` ranges over the single goal, so it is bound to the
    constant ``'g'``: PSL refuses a variable that appears only in a negated atom
    (``!IsCooccur(G, O)``), and binding a one-constant variable leaves the groundings as they
    are."""
    return re.sub(r"\bG\b", "'g'", rule.text)


def _psl_engine() -> tuple[Any, Any, Any, Any, Callable[[], None]]:
    """(Model, Predicate, Rule, Partition, start_jvm), or PSLUnavailable."""
    try:
        import jpype  # type: ignore[import-untyped]
        import pslpython.runtime  # type: ignore[import-untyped]
        from pslpython.model import Model  # type: ignore[import-untyped]
        from pslpython.partition import Partition  # type: ignore[import-untyped]
        from pslpython.predicate import Predicate  # type: ignore[import-untyped]
        from pslpython.rule import Rule as PSLRule  # type: ignore[import-untyped]
    except ImportError as exc:
        raise PSLUnavailable(f"pslpython is not importable: {exc}") from exc
    jar = Path(pslpython.runtime.JAR_PATH)
    if not jar.is_file():
        raise PSLUnavailable(f"the PSL runtime jar is missing: {jar}")

    def start_jvm() -> None:
        if jpype.isJVMStarted():
            return
        try:
            jvm = jpype.getDefaultJVMPath()
        except Exception as exc:  # jpype.JVMNotFoundException and kin
            where = shutil.which("java")
            raise PSLUnavailable(f"no Java VM found for PSL (java on PATH: {where}; set "
                                 f"JAVA_HOME): {exc}") from exc
        jpype.startJVM(jvm, classpath=[str(jar)])

    return Model, Predicate, PSLRule, Partition, start_jvm


def psl_map(groundings: Groundings, rules: Sequence[Rule],
            psl_options: Mapping[str, str | int | float | bool] | None = None) -> FloatArray:
    """MAP Choose values (F,) from the real PSL engine (``pslpython``, ADMM by default).

    Constants: ``g`` the goal, ``o{j}`` / ``r{j}`` object and room classes, ``f{k}``
    frontiers. ``IsCooccur``, ``IsNearObj``, ``IsNearRoom`` and ``ShortDist`` carry only
    observations, so PSL treats them as closed (missing atoms are 0: only non-zero near values
    are written); ``Choose`` has all F atoms as targets (open). The JVM starts in-process on the
    first call (seconds) and stays up. Raises PSLUnavailable or RuntimeError.
    """
    _check_rules(rules)
    model_cls, predicate_cls, rule_cls, partition, start_jvm = _psl_engine()
    start_jvm()
    model = model_cls("esc")
    preds = {name: predicate_cls(name, size=size) for name, size in _PREDICATES}
    for p in preds.values():
        model.add_predicate(p)
    for r in rules:  # all checked: the weighted ones and the sum constraint
        model.add_rule(rule_cls(_psl_rule_text(r)))
    obs = partition.OBSERVATIONS
    g = groundings
    cooccur = [["g", f"o{j}", float(v)] for j, v in enumerate(g.cooccur_obj)]
    cooccur += [["g", f"r{j}", float(v)] for j, v in enumerate(g.cooccur_room)]
    if cooccur:
        preds["IsCooccur"].add_data(obs, cooccur)
    for name, near, tag in (("IsNearObj", g.near_obj, "o"), ("IsNearRoom", g.near_room, "r")):
        fi, ji = np.nonzero(near)
        if fi.size:
            preds[name].add_data(obs, [[f"f{f}", f"{tag}{j}", float(near[f, j])]
                                       for f, j in zip(fi.tolist(), ji.tolist(), strict=True)])
    preds["ShortDist"].add_data(obs, [[f"f{k}", float(v)] for k, v in enumerate(g.short_dist)])
    preds["Choose"].add_data(partition.TARGETS, [[f"f{k}"] for k in range(g.n_frontiers)])
    with tempfile.TemporaryDirectory(prefix="esc-psl-") as tmp:
        options: dict[str, str | int | float | bool] = {
            "runtime.log.level": "WARN",
            "runtime.db.h2.path": str(Path(tmp) / "psl_h2"),
            "runtime.db.sqlite.path": str(Path(tmp) / "psl_sqlite"),
        }
        options.update(psl_options or {})
        try:
            results = model.infer(psl_options=options)
        except PSLUnavailable:
            raise
        except Exception as exc:  # Java exceptions surface as jpype types
            raise RuntimeError(f"PSL inference failed: {exc}") from exc
    frame = results.get(preds["Choose"])
    if frame is None:
        raise RuntimeError("PSL returned no Choose atoms")
    y = np.full(g.n_frontiers, np.nan)
    for name, value in zip(frame[0].tolist(), frame["truth"].tolist(), strict=True):
        y[int(str(name)[1:])] = float(value)
    if np.isnan(y).any():
        raise RuntimeError(f"PSL returned Choose for {int((~np.isnan(y)).sum())} of "
                           f"{g.n_frontiers} frontiers")
    return y


@SOLVERS.register("psl", help="the real PSL engine: pslpython, needs Java")
def solve_psl(groundings: Groundings, rules: Sequence[Rule],
              psl_options: Mapping[str, str | int | float | bool] | None = None) -> Decision:
    """MAP by the real PSL engine (:func:`psl_map`); the largest Choose value is chosen;
    ``loss``/``contributions`` are the one-hot losses."""
    y = psl_map(groundings, rules, psl_options)
    loss, contributions = onehot_losses(groundings, rules)
    return Decision(_argbest(y, lowest=False), loss, contributions, y,
                    relaxed_objective(groundings, rules, y), "psl", -1)


def solve(groundings: Groundings, rules: Sequence[Rule], solver: str) -> Decision:
    """Select a frontier with the solver registered as ``solver`` in :data:`SOLVERS`
    (``onehot``, ``admm``, ``psl``, ...); ValueError for an unknown name."""
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    return SOLVERS.get(solver)(groundings, rules)


# -- benchmark --------------------------------------------------------------------------------

def random_groundings(n_frontiers: int, n_objects: int, n_rooms: int,
                      rng: np.random.Generator) -> Groundings:
    """A random instance: uniform priors and short distances; each frontier is near 0-3 objects
    and 0-2 rooms with confidences uniform in [0.2, 1]."""
    near_obj = np.zeros((n_frontiers, n_objects))
    near_room = np.zeros((n_frontiers, n_rooms))
    for near, most in ((near_obj, 3), (near_room, 2)):
        cols = near.shape[1]
        if cols == 0:
            continue
        k = rng.integers(0, min(most, cols) + 1, size=n_frontiers)
        keys = rng.random((n_frontiers, cols)).argsort(axis=1)  # a random column order per row
        mask = np.arange(cols)[None, :] < k[:, None]
        rows = np.repeat(np.arange(n_frontiers), cols).reshape(n_frontiers, cols)
        near[rows[mask], keys[mask]] = rng.uniform(0.2, 1.0, size=int(mask.sum()))
    return Groundings(rng.random(n_objects), rng.random(n_rooms), near_obj, near_room,
                      rng.random(n_frontiers))


def _median_ms(fn: Callable[[], Decision], repeats: int) -> tuple[float, Decision]:
    """Median wall time of ``fn`` over ``repeats`` calls, in milliseconds, and its result."""
    times: list[float] = []
    out: Decision | None = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    assert out is not None
    return statistics.median(times), out


BenchEntry = dict[str, float | bool | str]


def bench(sizes: Sequence[int] = (50, 200, 500), objects: int = 30, rooms: int = 9,
          repeats: Mapping[str, int] | None = None, seed: int = 0, with_psl: bool = True,
          use_object: bool = True, use_room: bool = True, hinge: str = "linear",
          python_bruteforce_max: int = 50, solvers: Sequence[str] | None = None
          ) -> dict[str, BenchEntry]:
    """Time each solver per inference on one random instance per size (full ESC rules by
    default) and check its choice against the brute-force one-hot optimum.

    ``solvers``: names in :data:`SOLVERS` (default: every registered one; ``psl`` only with
    ``with_psl``). ``repeats`` maps a name to its timing runs (default 200 for ``onehot``, 3
    for ``psl``, 20 for the others).

    The reference optimum is :func:`solve_bruteforce` (plain loops) for sizes up to
    ``python_bruteforce_max``; above it the loops take O(F^2 (O + R)) Python steps (~20 M at
    F = 500), so the optimum comes from :func:`enumerated_onehot_losses` (the same enumeration
    vectorised), after checking on the first size (always run with the loops) that it equals
    the loops' losses to 1e-9.

    Keys: ``{solver}_{F}`` -> ``ms_median`` (per inference), ``agrees_with_bruteforce`` and,
    when PSL ran, ``ratio_to_psl`` (PSL time / this solver's time); ``admm_{F}`` also has
    ``iterations``; ``reference_{F}`` -> ``method`` and ``ms``; ``psl_first_call_ms`` (JVM
    start included, excluded from the medians); ``check_vectorised_vs_loops`` -> ``ok``.
    """
    reps = {"onehot": 200, "admm": 20, "psl": 3, **(repeats or {})}
    names = [n for n in (SOLVERS.names() if solvers is None else solvers)
             if with_psl or n != "psl"]
    for name in names:
        SOLVERS.get(name)  # an unknown name fails before any timing
    with_psl = "psl" in names
    rng = np.random.default_rng(seed)
    rules = rules_for(use_object, use_room, hinge)
    out: dict[str, BenchEntry] = {}
    if with_psl:
        warm = random_groundings(5, objects, rooms, rng)
        t0 = time.perf_counter()
        solve_psl(warm, rules)
        out["psl_first_call_ms"] = {"ms": (time.perf_counter() - t0) * 1e3}
    checked = False
    for size in sizes:
        g = random_groundings(size, objects, rooms, rng)
        t0 = time.perf_counter()
        if size <= python_bruteforce_max or not checked:
            ref_loss = solve_bruteforce(g, rules).loss
            method = "python-loops"
            if not checked:
                enum_loss = enumerated_onehot_losses(g, rules)
                ok = bool(np.allclose(enum_loss, ref_loss, rtol=0.0, atol=1e-9))
                out["check_vectorised_vs_loops"] = {"ok": ok, "size": float(size)}
                checked = True
        else:
            ref_loss = enumerated_onehot_losses(g, rules)
            method = "vectorised-enumeration"
        out[f"reference_{size}"] = {"method": method, "ms": (time.perf_counter() - t0) * 1e3}
        best = _argbest(ref_loss, lowest=True)
        timed: dict[str, Callable[[], Decision]] = {
            name: partial(SOLVERS.get(name), g, rules) for name in names}
        for name, fn in timed.items():
            ms, d = _median_ms(fn, reps.get(name, 20))
            entry: BenchEntry = {"ms_median": ms, "agrees_with_bruteforce": d.choice == best}
            if name == "admm" or d.iterations > 0:
                entry["iterations"] = float(d.iterations)
            out[f"{name}_{size}"] = entry
        if with_psl:
            psl_ms = float(out[f"psl_{size}"]["ms_median"])
            for name in timed:
                entry = out[f"{name}_{size}"]
                entry["ratio_to_psl"] = psl_ms / max(float(entry["ms_median"]), 1e-9)
    return out
