"""Recorded frontier decisions: what ``esc bench decision`` times and checks.

A :class:`DecisionCase` holds everything one frontier decision of the policy reads: the
occupancy grid (as its message carries it), the robot's pose, the semantic objects and room
layer, the prior tables and the agent's blacklist. :func:`record_decisions` collects them from
in-process episodes; :func:`decide` takes a decision again, from the grid to the chosen
frontier (frontier extraction, path distances, groundings, solve), with a given extraction
function, so the same case can be decided by the reference and the current code.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import pickle
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from esc.mapping.frontiers import Frontier
from esc.planner.config import PlannerConfig
from esc.planner.groundings import RoomLayer, SemanticObject
from esc.planner.policy import Agent, MapView, make_agent
from esc.planner.view import quantised_frontiers

# (grid, resolution_m, origin, robot_xy, robot_radius_m, min_size_cells) -> frontiers
Extractor = Callable[[npt.NDArray[np.int8], float, tuple[float, float], tuple[float, float],
                      float, int], list[Frontier]]

FORMAT = 1  # the pickle's layout version


@dataclass(frozen=True)
class DecisionCase:
    """One frontier decision's inputs (map frame, metres)."""

    episode_id: str
    goal: str
    config: PlannerConfig
    grid: npt.NDArray[np.int8]
    resolution_m: float
    origin: tuple[float, float]
    pose: tuple[float, float, float]
    robot_radius_m: float
    min_frontier_cells: int
    objects: tuple[SemanticObject, ...]
    rooms: RoomLayer | None
    object_prior: dict[str, float]
    room_prior: dict[str, float]
    blacklist: tuple[tuple[float, float], ...]


def decide(case: DecisionCase, extract: Extractor) -> tuple[tuple[float, float] | None, float]:
    """The frontier ``case``'s agent chooses with ``extract``; also the time it took, s.

    The time runs from the grid to the choice: extraction with path distances, the
    candidates' filters, groundings and the solve (the agent's own
    :meth:`~esc.planner.policy.Agent.choose_frontier`).
    """
    agent: Agent = make_agent(case.config, case.goal, case.object_prior, case.room_prior,
                              case.pose)
    agent.state.blacklist = list(case.blacklist)
    t0 = time.perf_counter()
    view = MapView(case.grid, case.resolution_m, case.origin,
                   lambda: quantised_frontiers(extract(
                       case.grid, case.resolution_m, case.origin, case.pose[:2],
                       case.robot_radius_m, case.min_frontier_cells)),
                   case.objects, case.rooms)
    choice = agent.choose_frontier(case.pose, view)
    dt = time.perf_counter() - t0
    return (None if choice is None else (choice.x, choice.y)), dt


@contextlib.contextmanager
def reference_groundings() -> Iterator[None]:
    """Within: the groundings as first written (:func:`esc.planner.groundings.
    near_rooms_reference`), for the reference timing of ``esc bench decision``."""
    from esc.planner import groundings

    current = groundings.near_rooms
    groundings.near_rooms = groundings.near_rooms_reference
    try:
        yield
    finally:
        groundings.near_rooms = current


def same_choice(a: tuple[float, float] | None, b: tuple[float, float] | None,
                tol_m: float = 1e-6) -> bool:
    """Whether two decisions chose the same frontier (both none counts as the same)."""
    if a is None or b is None:
        return a is b
    return math.dist(a, b) <= tol_m


def record_decisions(split: str, episodes: int, every: int = 1, method: str = "esc",
                     width: int = 160, height: int = 120,
                     progress: Callable[[str], None] = print) -> list[DecisionCase]:
    """Run ``episodes`` episodes of ``split`` (every ``every``-th, so that they spread over
    its houses) in-process and keep every frontier decision (the agent's
    :attr:`~esc.planner.policy.Agent.on_choice` hook)."""
    from esc.eval.inproc import EvalSettings, InprocRunner
    from esc.mapping.config import MappingConfig
    from esc.sim.episodes import load_split

    mcfg = MappingConfig()
    cases: list[DecisionCase] = []
    runner = InprocRunner(EvalSettings(width=width, height=height, keep_trajectory=False))
    try:
        for ep in load_split(split)[::every][:episodes]:
            def keep(agent: Agent, pose: tuple[float, float, float], view: MapView,
                     episode_id: str = ep.episode_id) -> None:
                cases.append(DecisionCase(
                    episode_id, agent.goal, agent.config, view.grid.copy(),
                    view.resolution_m, view.origin, pose, mcfg.robot_radius_m,
                    mcfg.min_frontier_cells, tuple(view.objects), view.rooms,
                    dict(agent.object_prior), dict(agent.room_prior),
                    tuple(agent.state.blacklist)))

            n0 = len(cases)
            rec = runner.run(ep, method, split, on_choice=keep)
            progress(f"  {split}/{ep.episode_id} ({ep.goal}): {len(cases) - n0} decisions, "
                     f"{rec['steps']} steps, {'success' if rec['success'] else 'failure'}")
    finally:
        runner.close()
    return cases


def save_cases(cases: Sequence[DecisionCase], path: Path) -> None:
    """Write ``cases`` to ``path`` (a pickle of plain data and numpy arrays)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        pickle.dump({"format": FORMAT, "cases": [dataclasses.asdict(c) for c in cases]}, f)


def load_cases(path: Path) -> list[DecisionCase]:
    """Read cases written by :func:`save_cases` (only files this project wrote: pickle)."""
    with path.open("rb") as f:
        data = pickle.load(f)
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{path}: not a decision file of format {FORMAT}")
    out = []
    for d in data["cases"]:
        d["config"] = PlannerConfig(**d["config"])
        d["objects"] = tuple(SemanticObject(**o) for o in d["objects"])
        d["rooms"] = None if d["rooms"] is None else RoomLayer(**d["rooms"])
        d["origin"] = tuple(d["origin"])
        d["pose"] = tuple(d["pose"])
        d["blacklist"] = tuple(tuple(b) for b in d["blacklist"])
        out.append(DecisionCase(**d))
    return out


class DecisionFileError(ValueError):
    """A decision file that :func:`load_cases` cannot read; ``path`` is the file."""

    def __init__(self, path: Path, reason: str) -> None:
        super().__init__(reason)
        self.path = path


def load_or_record(path: Path, split: str, episodes: int, every: int,
                   progress: Callable[[str], None] | None = None) -> list[DecisionCase]:
    """The cases of ``path``; when it does not exist, record them first
    (:func:`record_decisions`: ``episodes`` of ``split``, every ``every``-th, method esc) and
    save them there. ``progress`` gets a line on what is read or recorded and one per recorded
    episode.

    :raises DecisionFileError: when ``path`` exists but is not a decision file of this format.
    """
    say = progress or (lambda _: None)
    if path.exists():
        try:
            cases = load_cases(path)
        except (ValueError, OSError, KeyError, TypeError, EOFError,
                pickle.UnpicklingError) as exc:
            raise DecisionFileError(path, str(exc)) from None
        say(f"{len(cases)} recorded decisions from {path}")
        return cases
    say(f"recording decisions: {episodes} episodes of {split} (every {every}-th), method esc "
        f"-> {path}")
    cases = record_decisions(split, episodes, every, progress=say)
    save_cases(cases, path)
    return cases
