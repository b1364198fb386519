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

The package: :mod:`~esc.planner.psl.model` (rules, groundings, losses, the solver registry),
:mod:`~esc.planner.psl.onehot`, :mod:`~esc.planner.psl.admm`, :mod:`~esc.planner.psl.engine` (the
solvers) and :mod:`~esc.planner.psl.bench`; every public name is importable from here.
"""

from esc.planner.psl.admm import admm_map, project_feasible, solve_admm
from esc.planner.psl.bench import bench, random_groundings
from esc.planner.psl.engine import PSLUnavailable, psl_map, solve_psl
from esc.planner.psl.model import (
    CONSTRAINT,
    HINGES,
    LEVELS,
    RULES,
    SOLVERS,
    TIE_TOL,
    Decision,
    FloatArray,
    Groundings,
    Rule,
    Solver,
    onehot_losses,
    relaxed_objective,
    rules_for,
    solve,
)
from esc.planner.psl.onehot import enumerated_onehot_losses, solve_bruteforce, solve_onehot

__all__ = ["CONSTRAINT", "HINGES", "LEVELS", "RULES", "SOLVERS", "TIE_TOL", "Decision",
           "FloatArray", "Groundings", "PSLUnavailable", "Rule", "Solver", "admm_map", "bench",
           "enumerated_onehot_losses", "onehot_losses", "project_feasible", "psl_map",
           "random_groundings", "relaxed_objective", "rules_for", "solve", "solve_admm",
           "solve_bruteforce", "solve_onehot", "solve_psl"]
