"""The one-hot solver (the paper's) and the brute-force reference of its loss."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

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
    _h,
    onehot_losses,
)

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
