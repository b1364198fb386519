"""The prior tables planner_node has received, and whether a search can start (ROS-free).

reasoning_node publishes two tables per goal on ``/esc/prior``: ``object`` (how likely the goal
is near each object label) and ``room`` (in each room label), scores in [0, 1]. The planner
keeps the newest table of each kind with the goal it was made for; a new goal drops the tables
of other goals. A method that reads the priors (:func:`esc.planner.methods.reads_prior`) starts
its search only once both tables of the running goal are here; any other starts without them.

>>> tables = PriorTables()
>>> tables.put("object", "bed", {"pillow": 0.9})
>>> tables.missing("bed", "esc"), tables.missing("bed", "gow")
(True, False)
>>> tables.put("room", "bed", {"bedroom": 1.0})
>>> tables.missing("bed", "esc"), tables.scores("bed")
(False, ({'pillow': 0.9}, {'bedroom': 1.0}))
"""

from __future__ import annotations

from esc.planner.methods import reads_prior

PRIOR_KINDS = ("object", "room")  # the two tables a search that reads priors needs


class PriorTables:
    """The newest prior table of each kind, with its goal."""

    def __init__(self) -> None:
        self._tables: dict[str, tuple[str, dict[str, float]]] = {}  # kind -> (goal, scores)

    def put(self, kind: str, goal: str, scores: dict[str, float]) -> None:
        """The table of ``kind`` made for ``goal``: score (0..1) per label."""
        self._tables[kind] = (goal, scores)

    def keep(self, goal: str) -> None:
        """A new goal: the tables of every other goal go."""
        self._tables = {k: v for k, v in self._tables.items() if v[0] == goal}

    def _mine(self, goal: str) -> dict[str, dict[str, float]]:
        return {k: scores for k, (g, scores) in self._tables.items() if g == goal}

    def missing(self, goal: str, method: str) -> bool:
        """True when ``method`` reads the priors and a table of ``goal`` is not here yet.

        :raises esc.registry.UnknownNameError: for an unknown method.
        """
        return reads_prior(method) and not set(PRIOR_KINDS) <= set(self._mine(goal))

    def scores(self, goal: str) -> tuple[dict[str, float], dict[str, float]]:
        """The object and room scores of ``goal`` (empty for a table not here)."""
        mine = self._mine(goal)
        return mine.get("object", {}), mine.get("room", {})
