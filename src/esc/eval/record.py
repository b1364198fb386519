"""The episode record: what one (episode, row) run leaves behind, built the same way by every
runner (in-process, the node graph) and read by the tables, the ledger and the pictures.

The JSON form (:meth:`EpisodeRecord.as_dict`) is the one ``results/<run>/records/`` and the
ledgers hold; :data:`SCHEMA_VERSION` is written to ``run.json`` as ``record_schema``. Fields a
runner does not measure are None and left out of the JSON (the node graph's runner has no
per-choice solve times, for example), so a record never claims a value nobody measured.

Frames and units: ``map`` (the house frame in the simulator), metres, seconds, milliseconds
where the name says ``_ms``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from esc.planner.outcome import StopReason
from esc.sim.metrics import EpisodeResult

SCHEMA_VERSION = 2
"""1: the records before this module (same keys; the shape lived in a docstring); 2: built by
:class:`EpisodeRecord`, ``record_schema`` in ``run.json``."""

# Keys of the JSON form that measure the machine, not the episode: reruns differ in them.
TIMINGS = ("wall_s", "solve_ms")

# Keys of the JSON form that a runner may leave out (None), in their place in the order.
OPTIONAL = ("frontier_object_distances_m", "action_space", "solver", "prior", "collisions",
            "prior_changed_choice", "graph", "solve_ms", "hypotheses", "goal_first_step")


@dataclass
class EpisodeRecord:
    """One episode run with one row (``method``, e.g. ``esc@shuffled``).

    :param result: the Habitat metrics of the episode (:class:`~esc.sim.metrics.EpisodeResult`).
    :param goal_detected: the planner's semantic map held the goal at some step.
    :param goal_target_xy: where it drove to for the goal (``map``, m), None if never.
    :param end_reason: why the search ended.
    :param chosen_frontiers: each frontier choice (step, x, y, loss, rules, candidates).
    :param trajectory: the robot's pose ``[x, y, yaw]`` each step (may be empty: not kept).
    :param wall_s: the run's wall time (a timing, not a result: reruns differ).
    :param failure: the failure class (:func:`esc.eval.failures.classify`), "" on success.
    :param action_space: ``discrete`` or ``continuous``; ``solver``: the PSL solver; ``prior``:
        the prior backend the row read; ``collisions``: blocked moves in the simulator.
    :param prior_changed_choice: per ESC choice, 1 where a uniform prior would have chosen
        another frontier from the same groundings.
    :param graph: the node graph's mode (``ros-lockstep``, ``ros-realtime``); None in-process.
    :param solve_ms: each choice's grounding and PSL inference time (a timing).
    :param goal_first_step: the control step at which the planner's semantic map first held
        the goal (None: never, or not measured).
    :param hypotheses: the goal hypotheses of the view-point approach
        (:meth:`esc.planner.approach.Hypothesis.as_dict`, with ``true_goal``); None with
        ``approach: paper-v1``, which has none.
    """

    episode_id: str
    split: str
    method: str
    house_seed: int
    house_profile: str
    goal: str
    result: EpisodeResult
    goal_detected: bool
    goal_target_xy: list[float] | None
    end_reason: StopReason
    chosen_frontiers: list[dict[str, Any]] = field(default_factory=list)
    trajectory: list[list[float]] = field(default_factory=list)
    wall_s: float = 0.0
    failure: str = ""
    action_space: str | None = None
    solver: str | None = None
    prior: str | None = None
    collisions: int | None = None
    prior_changed_choice: list[int] | None = None
    graph: str | None = None
    solve_ms: list[float] | None = None
    hypotheses: list[dict[str, Any]] | None = None
    goal_first_step: int | None = None

    def as_dict(self) -> dict[str, Any]:
        """The JSON form: the result's metrics inline, unmeasured (None) fields left out."""
        res = self.result.as_dict()
        if res.get("frontier_object_distances_m") is None:
            res.pop("frontier_object_distances_m", None)
        d: dict[str, Any] = {
            "episode_id": self.episode_id, "split": self.split, "method": self.method,
            "house_seed": self.house_seed, "house_profile": self.house_profile,
            "goal": self.goal, **res,
            "action_space": self.action_space, "solver": self.solver, "prior": self.prior,
            "collisions": self.collisions, "goal_detected": self.goal_detected,
            "goal_target_xy": self.goal_target_xy, "end_reason": str(self.end_reason),
            "chosen_frontiers": self.chosen_frontiers,
            "prior_changed_choice": self.prior_changed_choice,
            "trajectory": self.trajectory, "graph": self.graph, "wall_s": self.wall_s,
            "solve_ms": self.solve_ms, "goal_first_step": self.goal_first_step,
            "hypotheses": self.hypotheses, "failure": self.failure}
        return {k: v for k, v in d.items() if not (k in OPTIONAL and v is None)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> EpisodeRecord:
        """The record of a JSON form (of either schema; a ledger's compact records lack the
        trajectory and choices, which read as empty).

        :raises KeyError: a required field is missing; ValueError: an unknown end reason.
        """
        names = {f.name for f in dataclasses.fields(EpisodeResult)}
        res = {k: d[k] for k in names if k in d}
        res.setdefault("frontier_object_distances_m", None)
        own = {f.name for f in dataclasses.fields(cls)} - {"result"}
        kw = {k: d[k] for k in own if k in d}
        kw["end_reason"] = StopReason(d["end_reason"])
        return cls(result=EpisodeResult(**res), **kw)


def differing_fields(a: Mapping[str, Any], b: Mapping[str, Any],
                     ignore: Sequence[str] = TIMINGS) -> list[str]:
    """The fields (sorted) in which two episode records' JSON forms differ, those of
    ``ignore`` (the timings) aside; a field only one has counts. Empty: the same episode."""
    skip = set(ignore)
    return sorted(k for k in set(a) | set(b) if k not in skip and a.get(k) != b.get(k))
