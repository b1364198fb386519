"""The real PSL engine through ``pslpython`` (Java), as a solver."""

from __future__ import annotations

import re
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from esc.planner.psl.model import (
    SOLVERS,
    Decision,
    FloatArray,
    Groundings,
    Rule,
    _argbest,
    _check_rules,
    onehot_losses,
    relaxed_objective,
)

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
