"""Frontier-selection methods: how the agent picks one of the candidate frontiers.

Each method is one registration in :data:`METHODS` (the planner's ``method`` parameter, the
rows of ``esc eval`` and their order in the tables). A method gets the candidates of one
decision as a :class:`Choosing` and returns a :class:`Selection`; ``reads_prior`` says whether
its choice depends on the commonsense tables (only such a method can be given a row prior,
``esc@uniform``, and only its choices are compared with a uniform prior's). docs/extending.md
adds one.

Built in, in table order: ``gow`` (greedy: the closest frontier), ``random-frontier``, and the
PSL methods ``esc-object``, ``esc-room`` and ``esc`` (the paper's object and room rules,
:mod:`esc.planner.psl`). Frames: ``map``, metres.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import numpy.typing as npt

from esc.planner.groundings import RoomLayer, SemanticObject, ground
from esc.planner.psl import Groundings, Rule, solve
from esc.registry import Registry

__all__ = ["METHODS", "Choosing", "FrontierMethod", "PslMethod", "Selection", "reads_prior"]


@dataclass(frozen=True)
class Choosing:
    """One decision's inputs.

    :param xy: (N, 2) candidate frontier positions in ``map``, metres (N >= 1).
    :param path_m: the robot's path distance to each, metres.
    :param objects: the semantic map's objects; ``rooms``: its room layer (None: none yet).
    :param object_prior: IsCooccur(goal, object) by object label; ``room_prior`` by room.
    :param rules: the active PSL rules for (use objects, use rooms), weighted as configured.
    :param solver: the PSL solver's name (:data:`esc.planner.psl.SOLVERS`).
    :param d_object_m: a frontier is near an object within this; ``d_room_m``: in a room.
    :param rng: the episode's random stream (``random-frontier``).
    """

    xy: npt.NDArray[np.float64]
    path_m: Sequence[float]
    objects: Sequence[SemanticObject]
    rooms: RoomLayer | None
    object_prior: Mapping[str, float]
    room_prior: Mapping[str, float]
    rules: Callable[[bool, bool], list[Rule]]
    solver: str
    d_object_m: float
    d_room_m: float
    rng: np.random.Generator


@dataclass(frozen=True)
class Selection:
    """A method's answer: the chosen candidate's index, every candidate's loss (lower is
    better; only compared within one decision), each rule's share of it by rule name, and
    the rules' groundings it was solved on (None for a method without rules)."""

    index: int
    loss: npt.NDArray[np.float64]
    rules: dict[str, npt.NDArray[np.float64]] = field(default_factory=dict)
    groundings: Groundings | None = None


class FrontierMethod(Protocol):
    """What :data:`METHODS` holds."""

    @property
    def reads_prior(self) -> bool:
        """Whether the choice depends on the prior tables."""
        ...

    def select(self, c: Choosing) -> Selection:
        """Choose among ``c``'s candidates."""
        ...


METHODS: Registry[FrontierMethod] = Registry(
    "frontier method", modules=("esc.planner.methods",), requires=("select",))
"""Frontier-selection methods by name (the planner's ``method`` parameter)."""


def reads_prior(method: str) -> bool:
    """Whether the method registered as ``method`` reads the prior tables (UnknownNameError
    for an unknown name)."""
    return bool(METHODS.get(method).reads_prior)


class Greedy:
    """The closest candidate by path distance (GoW's frontier choice; ties: the first)."""

    reads_prior = False

    def select(self, c: Choosing) -> Selection:
        """The candidate with the shortest path; its loss is the path length."""
        return Selection(int(np.argmin(c.path_m)), np.asarray(c.path_m, np.float64))


class RandomFrontier:
    """A candidate drawn uniformly from the episode's random stream."""

    reads_prior = False

    def select(self, c: Choosing) -> Selection:
        """One uniform draw; every loss is 0."""
        return Selection(int(c.rng.integers(len(c.path_m))), np.zeros(len(c.path_m)))


@dataclass(frozen=True)
class PslMethod:
    """ESC: the soft commonsense rules (objects, rooms or both) over the candidates, solved
    by the configured PSL solver."""

    use_objects: bool
    use_rooms: bool
    reads_prior: bool = True

    def groundings(self, c: Choosing) -> Groundings:
        """Every rule's groundings for ``c``'s candidates."""
        g, _, _ = ground(c.xy, c.path_m, c.objects, c.rooms, c.object_prior, c.room_prior,
                         c.d_object_m, c.d_room_m)
        return g

    def select(self, c: Choosing) -> Selection:
        """The solver's MAP choice, with the one-hot losses and rule contributions."""
        g = self.groundings(c)
        d = solve(g, c.rules(self.use_objects, self.use_rooms), c.solver)
        return Selection(int(d.choice), d.loss, d.contributions, g)

    def uniform_choice(self, c: Choosing, groundings: Groundings | None = None) -> int:
        """The index a uniform prior (0.5 everywhere: no commonsense) would choose from the
        same groundings (evaluation only: how often commonsense decides); ``groundings``:
        those :meth:`select` made for ``c`` (grounded again when not given)."""
        g = groundings if groundings is not None else self.groundings(c)
        flat = dataclasses.replace(g, cooccur_obj=np.full_like(g.cooccur_obj, 0.5),
                                   cooccur_room=np.full_like(g.cooccur_room, 0.5))
        return int(solve(flat, c.rules(self.use_objects, self.use_rooms), c.solver).choice)


METHODS.add("gow", Greedy(), help="the closest frontier; greedy, no commonsense")
METHODS.add("random-frontier", RandomFrontier(), help="a random frontier")
METHODS.add("esc-object", PslMethod(True, False), help="ESC with the object rules only")
METHODS.add("esc-room", PslMethod(False, True), help="ESC with the room rules only")
METHODS.add("esc", PslMethod(True, True), help="ESC: the object and the room rules, the paper's")
