"""Consensus ADMM on the convex relaxation of the ESC PSL model (Bach et al. 2017)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from esc.planner.psl.model import (
    _POSITIVE,
    SOLVERS,
    Decision,
    FloatArray,
    Groundings,
    Rule,
    _argbest,
    _bodies,
    _check_rules,
    onehot_losses,
    relaxed_objective,
)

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
