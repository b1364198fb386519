"""The PSL model of ESC (esc.planner.psl): rules, groundings, the one-hot solver against brute
force and hand-derived losses, ADMM against generic convex solvers, and the real PSL engine.

The real-engine tests are the ``TestRealPSL`` class (select or deselect them with
``-k RealPSL``); they run by default and fail, not skip, when Java or the jar is missing.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from esc.planner.psl import (
    HINGES,
    RULES,
    Groundings,
    PSLUnavailable,
    Rule,
    bench,
    enumerated_onehot_losses,
    project_feasible,
    random_groundings,
    relaxed_objective,
    rules_for,
    solve,
    solve_admm,
    solve_bruteforce,
    solve_onehot,
    solve_psl,
)

COMBOS = list(itertools.product((True, False), (True, False), HINGES))


def make(co: list[float], cr: list[float], no: list[list[float]], nr: list[list[float]],
         sd: list[float]) -> Groundings:
    """Groundings from nested lists ((F, 0) near matrices where a level has no classes)."""
    f = len(sd)
    return Groundings(np.array(co), np.array(cr), np.array(no).reshape(f, len(co)),
                      np.array(nr).reshape(f, len(cr)), np.array(sd))


# -- generic convex references, written from the groundings independently of the module -----

def hinge_rows(g: Groundings, rules: list[Rule]) -> list[tuple[int, float, float, float]]:
    """Every ground potential as (frontier, a, c, weight) for ``w * max(0, a*y_f + c)^p``."""
    w = {r.name: r.weight for r in rules if r.weight is not None}
    rows: list[tuple[int, float, float, float]] = []
    for f in range(g.n_frontiers):
        if "short_dist" in w:  # ShortDist(f) -> Choose(f)
            rows.append((f, -1.0, float(g.short_dist[f]), float(w["short_dist"])))
        for level, prior, near in (("object", g.cooccur_obj, g.near_obj),
                                   ("room", g.cooccur_room, g.near_room)):
            for j in range(len(prior)):
                c, n = float(prior[j]), float(near[f, j])
                if f"{level}_pos" in w:  # max(0, (c + n - 1) - y)
                    rows.append((f, -1.0, c + n - 1.0, float(w[f"{level}_pos"])))
                if f"{level}_neg" in w:  # max(0, ((1 - c) + n - 1) - (1 - y))
                    rows.append((f, 1.0, n - c - 1.0, float(w[f"{level}_neg"])))
    return rows


def lp_optimum(g: Groundings, rules: list[Rule]) -> tuple[float, np.ndarray]:
    """Relaxed MAP with linear hinges as an LP: min sum w t, t >= a y + c, t >= 0, y in [0,1],
    sum y = 1."""
    rows = hinge_rows(g, rules)
    nf, m = g.n_frontiers, len(rows)
    cost = np.r_[np.zeros(nf), [r[3] for r in rows]]
    a_ub = np.zeros((m, nf + m))
    b_ub = np.zeros(m)
    for i, (f, a, c, _) in enumerate(rows):
        a_ub[i, f], a_ub[i, nf + i], b_ub[i] = a, -1.0, -c
    a_eq = np.r_[np.ones(nf), np.zeros(m)][None, :]
    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=[1.0],
                  bounds=[(0.0, 1.0)] * nf + [(0.0, None)] * m, method="highs")
    assert res.status == 0, res.message
    return float(res.fun), res.x[:nf]


def squared_optimum(g: Groundings, rules: list[Rule]) -> tuple[float, np.ndarray]:
    """Relaxed MAP with squared hinges by SLSQP (C^1 objective, exact gradient), best of a few
    starts."""
    rows = hinge_rows(g, rules)
    f_idx = np.array([r[0] for r in rows], int)
    a, c, w = (np.array([r[k] for r in rows]) for k in (1, 2, 3))
    nf = g.n_frontiers

    def fun(y: np.ndarray) -> tuple[float, np.ndarray]:
        h = np.maximum(0.0, a * y[f_idx] + c)
        grad = np.bincount(f_idx, weights=2.0 * w * h * a, minlength=nf)
        return float(np.sum(w * h * h)), grad

    best: tuple[float, np.ndarray] | None = None
    rng = np.random.default_rng(0)
    for start in [np.full(nf, 1.0 / nf), *(rng.dirichlet(np.ones(nf)) for _ in range(3))]:
        res = minimize(fun, start, jac=True, method="SLSQP", bounds=[(0.0, 1.0)] * nf,
                       constraints=[{"type": "eq", "fun": lambda y: y.sum() - 1.0,
                                     "jac": lambda y: np.ones_like(y)}],
                       options={"ftol": 1e-14, "maxiter": 2000})
        if best is None or res.fun < best[0]:
            best = (float(res.fun), res.x)
    assert best is not None
    return best


def convex_optimum(g: Groundings, rules: list[Rule]) -> tuple[float, np.ndarray]:
    squared = any(r.squared for r in rules)
    return squared_optimum(g, rules) if squared else lp_optimum(g, rules)


# -- rules ----------------------------------------------------------------------------------

def test_rule_texts_are_psl() -> None:
    by = {r.name: r for r in RULES}
    assert by["object_pos"].text == "1.0: IsCooccur(G, O) & IsNearObj(F, O) -> Choose(F)"
    assert by["room_neg"].text == "1.0: !IsCooccur(G, R) & IsNearRoom(F, R) -> !Choose(F)"
    assert by["sum_constraint"].text == "Choose(+F) = 1 ."
    assert by["sum_constraint"].hard and by["sum_constraint"].level == "constraint"
    assert {r.level for r in RULES} == {"object", "room", "distance", "constraint"}


def test_rules_for_weights_and_hinges() -> None:
    both = {r.name: r for r in rules_for(True, True, "squared")}
    assert set(both) == {r.name for r in RULES}
    assert both["short_dist"].weight == 2.0 and both["object_pos"].weight == 1.0
    assert both["short_dist"].text == "2.0: ShortDist(F) -> Choose(F) ^2"
    assert both["sum_constraint"].text == "Choose(+F) = 1 ."
    obj = {r.name: r for r in rules_for(True, False)}
    assert set(obj) == {"object_pos", "object_neg", "short_dist", "sum_constraint"}
    assert obj["short_dist"].text == "1.0: ShortDist(F) -> Choose(F)"
    room = {r.name for r in rules_for(False, True)}
    assert room == {"room_pos", "room_neg", "short_dist", "sum_constraint"}
    assert {r.name for r in rules_for(False, False)} == {"short_dist", "sum_constraint"}
    with pytest.raises(ValueError, match="hinge"):
        rules_for(True, True, "cubic")


def test_rules_are_checked() -> None:
    g = random_groundings(3, 2, 2, np.random.default_rng(0))
    weighted = [r for r in rules_for(True, True) if not r.hard]
    with pytest.raises(ValueError, match="hard constraint"):
        solve_onehot(g, weighted)
    with pytest.raises(ValueError, match="twice"):
        solve_onehot(g, [*rules_for(True, True), weighted[0]])
    with pytest.raises(ValueError, match="unknown rule"):
        solve_onehot(g, [*rules_for(True, True), Rule("x", "A(F) -> Choose(F)", "object")])


# -- groundings -----------------------------------------------------------------------------

def test_groundings_validation() -> None:
    ok = dict(cooccur_obj=np.array([0.2, 0.9]), cooccur_room=np.array([0.5]),
              near_obj=np.zeros((3, 2)), near_room=np.zeros((3, 1)), short_dist=np.ones(3))
    g = Groundings(**ok)
    assert (g.n_frontiers, g.n_objects, g.n_rooms) == (3, 2, 1)
    assert not g.near_obj.flags.writeable
    with pytest.raises(ValueError, match=r"near_obj must have shape \(F, O\) = \(3, 2\)"):
        Groundings(**{**ok, "near_obj": np.zeros((3, 3))})
    with pytest.raises(ValueError, match=r"near_room must have shape \(F, R\) = \(3, 1\)"):
        Groundings(**{**ok, "near_room": np.zeros((2, 1))})
    with pytest.raises(ValueError, match=r"cooccur_obj must lie in \[0, 1\]"):
        Groundings(**{**ok, "cooccur_obj": np.array([0.2, 1.5])})
    with pytest.raises(ValueError, match=r"short_dist must lie in \[0, 1\]"):
        Groundings(**{**ok, "short_dist": np.array([1.0, -0.1, 0.0])})
    with pytest.raises(ValueError, match="non-finite"):
        Groundings(**{**ok, "near_room": np.full((3, 1), np.nan)})
    with pytest.raises(ValueError, match="short_dist must be 1-D"):
        Groundings(**{**ok, "short_dist": np.ones((3, 1))})
    with pytest.raises(ValueError, match="at least one frontier"):
        Groundings(np.array([0.2]), np.array([0.5]), np.zeros((0, 1)), np.zeros((0, 1)),
                   np.zeros(0))


# -- one-hot against brute force --------------------------------------------------------------

def test_onehot_equals_bruteforce() -> None:
    rng = np.random.default_rng(42)
    shapes = [(1, 3, 2), (1, 0, 0), (2, 1, 1), (3, 4, 0), (5, 0, 3), (8, 6, 3), (13, 10, 4),
              (21, 30, 9)]
    n = 0
    for (nf, no, nr), (use_obj, use_room, hinge) in itertools.product(shapes, COMBOS):
        g = random_groundings(nf, no, nr, rng)
        rules = rules_for(use_obj, use_room, hinge)
        fast, slow = solve_onehot(g, rules), solve_bruteforce(g, rules)
        np.testing.assert_allclose(fast.loss, slow.loss, rtol=0, atol=1e-9)
        np.testing.assert_allclose(enumerated_onehot_losses(g, rules), slow.loss, rtol=0,
                                   atol=1e-9)
        assert fast.contributions.keys() == slow.contributions.keys()
        for name in fast.contributions:
            np.testing.assert_allclose(fast.contributions[name], slow.contributions[name],
                                       rtol=0, atol=1e-9)
        total = sum(fast.contributions.values(), np.zeros(nf))
        np.testing.assert_allclose(total, fast.loss, rtol=0, atol=1e-12)
        ordered = np.sort(slow.loss)
        if nf == 1 or ordered[1] - ordered[0] > 1e-9:
            assert fast.choice == slow.choice == int(np.argmin(slow.loss))
        assert fast.loss[fast.choice] <= slow.loss.min() + 1e-9
        assert fast.choose.tolist() == [float(k == fast.choice) for k in range(nf)]
        assert fast.objective == pytest.approx(fast.loss[fast.choice])
        assert fast.solver == "onehot" and fast.iterations == 0
        # the loss of "choose k" is the energy of the vertex e_k
        k = int(rng.integers(nf))
        assert relaxed_objective(g, rules, np.eye(nf)[k]) == pytest.approx(fast.loss[k])
        n += 1
    assert n == len(shapes) * len(COMBOS) == 64


def test_single_frontier() -> None:
    g = make([0.1], [0.9], [[0.8]], [[0.0]], [0.3])
    for solver in ("onehot", "admm"):
        d = solve(g, rules_for(True, True), solver)
        assert d.choice == 0 and d.choose.tolist() == pytest.approx([1.0])
        # choosing the only frontier: positives free, object_neg pays max(0, 0.8 - 0.1)
        assert d.loss.tolist() == pytest.approx([0.7])


# -- hand-derived cases ---------------------------------------------------------------------

def test_object_evidence_beats_a_nearer_frontier() -> None:
    # f0 is near an object the goal co-occurs with (c = 0.9, n = 0.9), f1 is nearer.
    g = make([0.9], [0.5], [[0.9], [0.0]], [[0.0], [0.0]], [0.2, 0.9])
    d = solve_onehot(g, rules_for(True, False))
    # P_0 = (0.9 + 0.9 - 1) + 0.2 = 1.0, P_1 = 0.9, N = 0 (n - c = 0):
    # L(0) = P_1 = 0.9, L(1) = P_0 = 1.0
    assert d.choice == 0
    np.testing.assert_allclose(d.loss, [0.9, 1.0], atol=1e-12)
    np.testing.assert_allclose(d.contributions["object_pos"], [0.0, 0.8], atol=1e-12)
    np.testing.assert_allclose(d.contributions["object_neg"], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(d.contributions["short_dist"], [0.9, 0.2], atol=1e-12)
    # with both levels the distance weight doubles: L(0) = 2 * 0.9, L(1) = 0.8 + 2 * 0.2
    both = solve_onehot(g, rules_for(True, True))
    assert both.choice == 1
    np.testing.assert_allclose(both.loss, [1.8, 1.2], atol=1e-12)


def test_neutral_priors_cancel() -> None:
    # Priors 0.5: the positive body max(0, 0.5 + n - 1) equals the negative body
    # max(0, n - 0.5). A frontier near such a class pays it when NOT chosen (positive rule) and
    # the same when chosen (negative rule): no preference either way.
    g = make([0.5], [0.5], [[0.9], [0.0]], [[0.7], [0.0]], [0.5, 0.5])
    d = solve_onehot(g, rules_for(True, True, "linear"))
    # L(0) = P_1 + N_0 = 2*0.5 + (0.4 + 0.2) = 1.6; L(1) = P_0 + N_1 = 0.4 + 0.2 + 2*0.5 = 1.6
    np.testing.assert_allclose(d.loss, [1.6, 1.6], atol=1e-12)
    assert d.choice == 0  # a tie goes to the lowest index
    expected = {"object_pos": [0.0, 0.4], "object_neg": [0.4, 0.0], "room_pos": [0.0, 0.2],
                "room_neg": [0.2, 0.0], "short_dist": [1.0, 1.0]}
    for name, values in expected.items():
        np.testing.assert_allclose(d.contributions[name], values, atol=1e-12)
    sq = solve_onehot(g, rules_for(True, True, "squared"))
    # squared: 0.4^2 + 0.2^2 + 2 * 0.5^2 = 0.16 + 0.04 + 0.5 = 0.7 for either choice
    np.testing.assert_allclose(sq.loss, [0.7, 0.7], atol=1e-12)
    np.testing.assert_allclose(sq.contributions["object_neg"], [0.16, 0.0], atol=1e-12)
    obj = solve_onehot(g, rules_for(True, False, "linear"))
    np.testing.assert_allclose(obj.loss, [0.9, 0.9], atol=1e-12)  # 0.5 + 0.4 both ways


def test_gow_like_picks_largest_short_dist() -> None:
    rng = np.random.default_rng(7)
    g = random_groundings(40, 5, 3, rng)
    for hinge in HINGES:
        d = solve_onehot(g, rules_for(False, False, hinge))
        assert d.choice == int(np.argmax(g.short_dist))
        p = g.short_dist ** (2 if hinge == "squared" else 1)
        np.testing.assert_allclose(d.loss, p.sum() - p, atol=1e-12)
        assert set(d.contributions) == {"short_dist"}


# -- ADMM -----------------------------------------------------------------------------------

LP_HAND = make([0.9, 0.9], [0.8], [[0.6, 0.0], [0.0, 0.7]], [[0.0], [0.8]], [0.55, 0.6])
"""y0 = t, y1 = 1 - t with both levels (short weight 2): f0 pays (0.5 - t) + 2 (0.55 - t),
f1 pays (t - 0.4) [object] + (t - 0.4) [room] + 2 (t - 0.4) [distance]; the slope is -3 below
t = 0.4 and +1 above it, so the unique optimum is y = (0.4, 0.6) with energy 0.1 + 0.3 = 0.4."""


def test_admm_hand_lp() -> None:
    rules = rules_for(True, True, "linear")
    opt, _ = lp_optimum(LP_HAND, rules)
    assert opt == pytest.approx(0.4, abs=1e-9)
    d = solve_admm(LP_HAND, rules)
    np.testing.assert_allclose(d.choose, [0.4, 0.6], atol=1e-4)
    assert d.objective == pytest.approx(0.4, abs=1e-4)
    assert d.choice == 1 and d.converged and d.iterations > 0 and d.solver == "admm"
    # the one-hot losses are reported too: L(0) = 4 * 0.6 = 2.4, L(1) = 0.5 + 2 * 0.55 = 1.6
    np.testing.assert_allclose(d.loss, [2.4, 1.6], atol=1e-12)


@pytest.mark.parametrize(("use_obj", "use_room", "hinge"), COMBOS)
def test_admm_reaches_the_relaxed_optimum(use_obj: bool, use_room: bool, hinge: str) -> None:
    rng = np.random.default_rng(COMBOS.index((use_obj, use_room, hinge)))
    rules = rules_for(use_obj, use_room, hinge)
    for nf in (1, 2, 4, 9, 16):
        g = random_groundings(nf, 6, 3, rng)
        opt, _ = convex_optimum(g, rules)
        d = solve_admm(g, rules)
        assert d.converged
        assert d.choose.sum() == pytest.approx(1.0, abs=1e-12)
        assert d.choose.min() >= 0.0 and d.choose.max() <= 1.0
        assert d.objective == pytest.approx(relaxed_objective(g, rules, d.choose))
        # feasible point: never below the optimum, and within 1e-3 of it
        assert opt - 1e-7 <= d.objective <= opt + 1e-3, (nf, d.objective, opt)
        assert d.choose[d.choice] >= d.choose.max() - 1e-9
        np.testing.assert_allclose(d.loss, solve_onehot(g, rules).loss, atol=1e-12)


def test_admm_arguments() -> None:
    g = random_groundings(4, 3, 2, np.random.default_rng(3))
    with pytest.raises(ValueError, match="rho"):
        solve_admm(g, rules_for(True, True), rho=0.0)
    d = solve_admm(g, rules_for(True, True), max_iter=3)
    assert d.iterations == 3 and not d.converged
    assert d.choose.sum() == pytest.approx(1.0)


def test_project_feasible() -> None:
    y = project_feasible([0.9, 0.8, -0.2, 2.0])
    assert y.sum() == pytest.approx(1.0, abs=1e-12) and y.min() >= 0 and y.max() <= 1
    np.testing.assert_allclose(project_feasible([0.2, 0.3, 0.5]), [0.2, 0.3, 0.5], atol=1e-12)


# -- the real PSL engine --------------------------------------------------------------------

class TestRealPSL:
    """pslpython with the bundled PSL jar (the JVM starts once per process, ~2 s)."""

    def test_hand_lp(self) -> None:
        rules = rules_for(True, True, "linear")
        d = solve_psl(LP_HAND, rules)  # PSL's default ADMM tolerances
        assert d.solver == "psl" and d.choice == 1
        np.testing.assert_allclose(d.choose, solve_admm(LP_HAND, rules).choose, atol=1e-2)
        assert d.objective == pytest.approx(lp_optimum(LP_HAND, rules)[0], abs=1e-2)
        np.testing.assert_allclose(d.loss, [2.4, 1.6], atol=1e-12)

    def test_squared_matches_admm(self) -> None:
        # short_dist >= 0.5 on 6 frontiers: every Choose stays below its ShortDist, so each
        # variable has an active squared hinge, the energy is strictly convex, the MAP unique.
        rng = np.random.default_rng(11)
        r = random_groundings(6, 5, 3, rng)
        g = Groundings(r.cooccur_obj, r.cooccur_room, r.near_obj, r.near_room,
                       0.5 + 0.5 * r.short_dist)
        rules = rules_for(True, True, "squared")
        admm = solve_admm(g, rules)
        assert np.all(admm.choose < g.short_dist)
        opt, y_opt = squared_optimum(g, rules)
        np.testing.assert_allclose(admm.choose, y_opt, atol=1e-3)
        tight = {"admmreasoner.epsilonabs": 1e-7, "admmreasoner.epsilonrel": 1e-6}
        d = solve_psl(g, rules, psl_options=tight)
        np.testing.assert_allclose(d.choose, admm.choose, atol=1e-2)
        assert d.objective == pytest.approx(opt, abs=1e-2)
        assert d.choice == admm.choice

    def test_linear_objective_vs_lp(self) -> None:
        g = random_groundings(10, 8, 4, np.random.default_rng(5))
        rules = rules_for(True, False, "linear")
        d = solve_psl(g, rules)
        opt, _ = lp_optimum(g, rules)
        assert d.objective == pytest.approx(opt, rel=1e-2, abs=1e-2)
        assert d.choose.sum() == pytest.approx(1.0, abs=1e-2)
        np.testing.assert_allclose(d.loss, solve_onehot(g, rules).loss, atol=1e-12)
        assert issubclass(PSLUnavailable, RuntimeError)


# -- dispatch and bench ---------------------------------------------------------------------

def test_solve_dispatch() -> None:
    g = random_groundings(5, 4, 2, np.random.default_rng(9))
    rules = rules_for(True, True)
    assert solve(g, rules, "onehot").solver == "onehot"
    assert solve(g, rules, "admm").solver == "admm"
    for bad in ("ADMM", "bruteforce", ""):
        with pytest.raises(ValueError, match="solver must be one of"):
            solve(g, rules, bad)


def test_bench_tiny() -> None:
    out = bench(sizes=(5, 7), objects=4, rooms=2, repeats={"onehot": 3, "admm": 2},
                with_psl=False)
    for key in ("onehot_5", "admm_5", "onehot_7", "admm_7"):
        assert set(out[key]) >= {"ms_median", "agrees_with_bruteforce"}
        ms = out[key]["ms_median"]
        assert isinstance(ms, float) and ms >= 0.0 and math.isfinite(ms)
        assert isinstance(out[key]["agrees_with_bruteforce"], bool)
    assert out["onehot_5"]["agrees_with_bruteforce"] is True
    assert out["onehot_7"]["agrees_with_bruteforce"] is True
    assert out["check_vectorised_vs_loops"]["ok"] is True
    assert "psl_5" not in out and "ratio_to_psl" not in out["onehot_5"]
