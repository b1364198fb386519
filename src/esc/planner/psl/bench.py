"""``esc bench psl``: the solvers' times on random groundings."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Mapping, Sequence
from functools import partial

import numpy as np

from esc.planner.psl.engine import solve_psl
from esc.planner.psl.model import (
    SOLVERS,
    Decision,
    Groundings,
    _argbest,
    rules_for,
)
from esc.planner.psl.onehot import enumerated_onehot_losses, solve_bruteforce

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
