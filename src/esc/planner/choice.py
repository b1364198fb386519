"""One frontier decision and its candidates, as the policy takes it and the records keep it
(:meth:`esc.planner.policy.Agent.choose_frontier`). Positions in ``map``, metres."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Candidate:
    """One candidate frontier of a decision.

    :param x: position in ``map``, metres.
    :param y: position in ``map``, metres.
    :param path_m: path distance from the robot, metres.
    :param loss: its one-hot loss (GoW: the path distance; random-frontier: 0).
    :param rules: each rule's share of the loss, by rule name.
    """

    x: float
    y: float
    path_m: float
    loss: float
    rules: dict[str, float]


@dataclass
class FrontierChoice:
    """One frontier decision, with why it won."""

    step: int
    x: float
    y: float
    method: str
    candidates: list[Candidate]
    index: int
    loss: float
    rules: dict[str, float]
    solve_ms: float = 0.0  # wall time of the grounding and the PSL inference, milliseconds
    # With Agent(counterfactual=True): the candidate a uniform prior (0.5 everywhere, no
    # commonsense) would have chosen from the same groundings; None when not computed.
    uniform_index: int | None = None

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (episode records)."""
        return {"step": self.step, "x": self.x, "y": self.y, "loss": self.loss,
                "rules": self.rules, "candidates": len(self.candidates)}
