"""The ``table`` prior backend: fixed scores from a YAML or CSV file.

For users who precompute priors (with a model this machine cannot run) or want fixed ones.

YAML::

    toilet:
      object: {sink: 0.9, towel: 0.8, bed: 0.1}
      room: {bathroom: 1.0, bedroom: 0.3, kitchen: 0.05}

CSV, with this header::

    goal,kind,candidate,score
    toilet,room,bathroom,1.0

Names are matched after lower-casing and reading ``_`` as a space. Scores must lie in [0, 1];
they are used as they are (not renormalised). A goal or candidate missing from the file is an
error naming what is missing, never a silent default.
"""

from __future__ import annotations

import csv
import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import yaml

from esc.reasoning.backend import KINDS, PRIORS, PriorError, check_kind, readable

if TYPE_CHECKING:
    from esc.reasoning.config import ReasoningConfig

Table = dict[str, dict[str, dict[str, float]]]  # goal -> kind -> candidate -> score


def _key(name: str) -> str:
    return readable(str(name)).lower()


def load_table(path: Path) -> Table:
    """Read and validate a prior table file; raises :class:`PriorError`."""
    if not path.is_file():
        raise PriorError(f"prior table {path} does not exist")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise PriorError(f"prior table {path} cannot be read: {exc}") from exc
    out: Table = {}

    def put(goal: object, kind: object, cand: object, score: object, where: str) -> None:
        if kind not in KINDS:
            raise PriorError(f"{where}: kind {kind!r} is not object or room")
        try:
            value = float(score)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise PriorError(f"{where}: score {score!r} is not a number") from None
        if not 0.0 <= value <= 1.0:
            raise PriorError(f"{where}: score {value} is outside [0, 1]")
        out.setdefault(_key(str(goal)), {}).setdefault(str(kind), {})[_key(str(cand))] = value

    if path.suffix.lower() == ".csv":
        rows = list(csv.DictReader(text.splitlines()))
        if not rows or set(rows[0]) != {"goal", "kind", "candidate", "score"}:
            raise PriorError(f"prior table {path}: the header must be goal,kind,candidate,score")
        for n, row in enumerate(rows, start=2):
            put(row["goal"], row["kind"], row["candidate"], row["score"], f"{path}:{n}")
        return out
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise PriorError(f"prior table {path} is not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise PriorError(f"prior table {path}: expected goal -> kind -> candidate -> score")
    for goal, kinds in data.items():
        if not isinstance(kinds, dict):
            raise PriorError(f"prior table {path}: goal {goal!r} must map kinds to tables")
        for kind, cands in kinds.items():
            if not isinstance(cands, dict):
                raise PriorError(f"prior table {path}: {goal}.{kind} must map candidates to "
                                 "scores")
            for cand, score in cands.items():
                put(goal, kind, cand, score, f"{path} {goal}.{kind}.{cand}")
    return out


@PRIORS.register("table", help="a YAML/CSV file")
class TableBackend:
    """Scores looked up in a table file.

    :param path: YAML (``.yaml``/``.yml``) or CSV (``.csv``) file.
    """

    name = "table"
    cacheable = False  # reading the file is the cache

    @classmethod
    def from_config(cls, config: ReasoningConfig) -> TableBackend:
        """The table named by ``reasoning_node``'s ``model`` parameter."""
        if not config.model:
            raise PriorError("backend table needs the model parameter: the table file")
        return cls(config.model)

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path).expanduser()
        self.table = load_table(self.path)
        self.model = str(self.path)
        digest = hashlib.sha256(self.path.read_bytes()).hexdigest()[:12]
        self.prompt_version = f"table-{digest}"

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        """The file's scores for ``candidates``, in order."""
        check_kind(kind)
        g = _key(goal)
        if g not in self.table:
            known = ", ".join(sorted(self.table)) or "none"
            raise PriorError(f"goal {goal!r} is not in {self.path} (goals: {known})")
        row = self.table[g].get(kind, {})
        missing = [c for c in candidates if _key(c) not in row]
        if missing:
            raise PriorError(f"{self.path} has no {kind} scores for {goal!r} and "
                             f"{', '.join(missing)}")
        return np.array([row[_key(c)] for c in candidates], np.float64)
