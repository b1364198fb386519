"""One new implementation per extension point, registered here with one decorator line, is
reachable through the normal path: the config choices, the factory or service the node uses,
the node itself and the ``esc`` command line (docs/extending.md). The detector and the prior
backend each have one setting of their own, declared as the node parameter ``<name>.<field>``
and handed to their factory."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from esc.cli import build_parser, main
from esc.config import fields_of, from_mapping, param
from esc.docs import parameters_markdown
from esc.eval.rows import parse_row
from esc.mapping.frontiers import Frontier
from esc.perception.config import PerceptionConfig
from esc.perception.detection import (
    DETECTORS,
    Detection,
    DetectorError,
    SemanticFrame,
    detect_frame,
    make_detector,
    needs_semantics,
)
from esc.planner.config import PlannerConfig
from esc.planner.methods import METHODS, Choosing, Selection
from esc.planner.policy import MapView, make_agent
from esc.planner.psl import (
    SOLVERS,
    Decision,
    Groundings,
    Rule,
    bench,
    onehot_losses,
    random_groundings,
    rules_for,
    solve,
)
from esc.reasoning.backend import PRIORS, PriorError, check_kind
from esc.reasoning.config import ReasoningConfig
from esc.reasoning.service import PriorService


def _choices(cls: type, field: str) -> Any:
    return next(meta for name, _, meta, _ in fields_of(cls) if name == field)


# -- a prior backend ----------------------------------------------------------------------------

@dataclass(frozen=True)
class FixedSettings:
    """The ``fixed`` backend's own setting: the parameter ``fixed.score``."""

    score: float = param(0.3, "The score of every candidate.", min=0.0, max=1.0)


class FixedBackend:
    """``score`` (0.3 by default) for every candidate."""

    name, model = "fixed", ""
    built = 0

    def __init__(self, score: float) -> None:
        self.value = score
        self.prompt_version = f"fixed-{score}"

    @classmethod
    def from_config(cls, config: ReasoningConfig, settings: FixedSettings) -> FixedBackend:
        cls.built += 1
        return cls(settings.score)

    @staticmethod
    def identity(config: ReasoningConfig, settings: FixedSettings) -> tuple[str, str, str]:
        return "fixed", "", f"fixed-{settings.score}"

    def score(self, goal: str, candidates: Sequence[str], kind: str
              ) -> npt.NDArray[np.float64]:
        check_kind(kind)
        return np.full(len(candidates), self.value)


@pytest.fixture
def fixed_prior() -> Iterator[type[FixedBackend]]:
    PRIORS.register("fixed", help="0.3 everywhere", config=FixedSettings)(FixedBackend)
    FixedBackend.built = 0
    try:
        yield FixedBackend
    finally:
        PRIORS.unregister("fixed")


def test_prior_backend_is_a_choice_and_served(fixed_prior: type, tmp_path: Path) -> None:
    meta = _choices(ReasoningConfig, "backend")
    assert "fixed" in meta.choices
    assert "fixed (0.3 everywhere)" in meta.full_description()  # ros2 param describe
    config = from_mapping(ReasoningConfig, {"backend": "fixed", "cache_dir": str(tmp_path)})
    first = PriorService(config).table("toilet", ["bathroom", "kitchen"], "room")
    assert (first.backend, first.scores, first.cached) == ("fixed", [0.3, 0.3], False)
    again = PriorService(config)  # identity() without building: served from the cache
    assert again.table("toilet", ["bathroom", "kitchen"], "room").cached
    assert again._backend is None and fixed_prior.built == 1
    assert not again.loads_model  # the node neither warms it up nor warns about English
    # its own setting, as the parameter fixed.score (a parameter file's `fixed: {score: ..}`)
    config = from_mapping(ReasoningConfig, {"backend": "fixed", "fixed.score": 0.25,
                                            "cache_dir": str(tmp_path)})
    assert config.backends == {"fixed": FixedSettings(0.25)}
    assert PriorService(config).table("toilet", ["bathroom"], "room").scores == [0.25]
    with pytest.raises(ValueError, match=r"fixed\.score: 2\.0 is above the maximum 1\.0"):
        from_mapping(ReasoningConfig, {"backend": "fixed", "fixed.score": 2.0})
    with pytest.raises(ValueError, match="unknown parameter"):
        from_mapping(ReasoningConfig, {"backend": "fixed", "fixed.scale": 0.5})
    doc = parameters_markdown()  # docs/parameters.md lists it in its own section
    assert "### reasoning_node: `fixed` prior backend" in doc and "| `fixed.score` |" in doc


def test_prior_backend_gone_after_unregistering(fixed_prior: type) -> None:
    PRIORS.unregister("fixed")
    try:
        assert "fixed" not in _choices(ReasoningConfig, "backend").choices
        with pytest.raises(ValueError, match="unknown parameter"):
            from_mapping(ReasoningConfig, {"fixed.score": 0.5})
        with pytest.raises(ValueError, match="not one of embedding"):
            from_mapping(ReasoningConfig, {"backend": "fixed"})
        service = PriorService(dataclasses.replace(ReasoningConfig(), backend="fixed"))
        with pytest.raises(PriorError, match=r"unknown prior backend 'fixed' \(known: "
                                             r"embedding, deberta, chat, table, uniform, "
                                             r"oracle-weights, oracle-soft, oracle, constant, "
                                             r"shuffled\)"):
            service.table("toilet", ["bathroom"], "room")
    finally:
        PRIORS.register("fixed", config=FixedSettings)(FixedBackend)  # the fixture removes it


def test_prior_backend_from_the_cli(fixed_prior: type, capsys: pytest.CaptureFixture[str]
                                    ) -> None:
    args = build_parser().parse_args(["prior", "--goal", "toilet", "--backend", "fixed"])
    assert args.backend == "fixed"
    assert main(["prior", "--goal", "toilet", "--kind", "room", "--backend", "fixed",
                 "--candidates", "bathroom,kitchen", "--no-cache", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["backend"] == "fixed" and out["scores"] == {"bathroom": 0.3, "kitchen": 0.3}
    with pytest.raises(SystemExit):
        build_parser().parse_args(["prior", "--help"])
    assert "fixed" in capsys.readouterr().out


def test_prior_backend_in_reasoning_node(fixed_prior: type, ros_context: Any) -> None:
    from esc_reasoning.reasoning_node import ReasoningNode
    from helpers import spin_until, spinning
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from std_msgs.msg import String

    from esc.ros.qos import pub_qos, sub_qos
    from esc_interfaces.msg import PriorTable

    node = ReasoningNode(context=ros_context, parameter_overrides=[
        Parameter("backend", value="fixed"), Parameter("use_cache", value=False),
        Parameter("fixed.score", value=0.7)])
    probe = Node("probe", context=ros_context)
    got: list[Any] = []
    probe.create_subscription(PriorTable, "/esc/prior", got.append, sub_qos("/esc/prior"))
    goal = probe.create_publisher(String, "/esc/goal", pub_qos("/esc/goal"))
    assert "fixed" in node.describe_parameter("backend").additional_constraints
    described = node.describe_parameter("fixed.score")  # declared under the backend's name
    assert described.description == "The score of every candidate."
    assert described.floating_point_range[0].to_value == 1.0
    assert node.config.backends == {"fixed": FixedSettings(0.7)}
    assert not node.has_parameter("chat.base_url")  # only the backends in use are declared
    with spinning(ros_context, node, probe) as ex:
        goal.publish(String(data="toilet"))
        assert spin_until(ex, lambda: len(got) == 2, 10.0)
    assert {t.backend for t in got} == {"fixed"}
    assert all(s == pytest.approx(0.7) for t in got for s in t.scores)


# -- a detector ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class CornerSettings:
    """The ``corner`` detector's own setting: the parameter ``corner.size_px``."""

    size_px: int = param(10, "Side of the box in the corner.", unit="px", min=1, max=1000)


class CornerDetector:
    """Every phrase, scored 0.8, in the image's top-left ``size`` x ``size`` pixels."""

    backend, model = "corner", "none"

    def __init__(self, size: int) -> None:
        self.size = size

    @classmethod
    def from_config(cls, config: PerceptionConfig, settings: CornerSettings) -> CornerDetector:
        return cls(settings.size_px)

    def detect(self, rgb: npt.NDArray[np.uint8], phrases: Sequence[str],
               semantics: SemanticFrame | None = None, kind: str = "object"
               ) -> list[Detection]:
        half = self.size / 2.0
        return [Detection(p, 0.8, (half, half, float(self.size), float(self.size)))
                for p in phrases]


@pytest.fixture
def corner_detector() -> Iterator[None]:
    DETECTORS.register("corner", help="boxes in the corner", config=CornerSettings)(
        CornerDetector)
    try:
        yield
    finally:
        DETECTORS.unregister("corner")


def test_detector_is_a_choice_and_built(corner_detector: None) -> None:
    meta = _choices(PerceptionConfig, "backend")
    assert meta.choices.names() == ("sim", "transformers", "corner")
    assert "corner (boxes in the corner)" in meta.full_description()
    config = from_mapping(PerceptionConfig, {"backend": "corner"})
    detector = make_detector(config)
    assert isinstance(detector, CornerDetector) and not needs_semantics("corner")
    assert needs_semantics("sim")
    objects, rooms = detect_frame(detector, np.zeros((20, 20, 3), np.uint8), ["toilet"],
                                  ["bathroom"], None, threshold=0.61)
    assert [d.label for d in objects] == ["toilet"] and [d.label for d in rooms] == ["bathroom"]
    assert objects[0].box == (5.0, 5.0, 10.0, 10.0)  # corner.size_px's default
    sized = make_detector(from_mapping(PerceptionConfig, {"backend": "corner",
                                                          "corner.size_px": 6}))
    assert isinstance(sized, CornerDetector) and sized.size == 6
    assert "| `corner.size_px` | int | `10` | 1 … 1000 |" in parameters_markdown()
    with pytest.raises(DetectorError, match=r"unknown detector backend 'nope' \(known: sim, "
                                            r"transformers, corner\)"):
        make_detector(dataclasses.replace(config, backend="nope"))


def test_detector_in_perception_node(corner_detector: None, ros_context: Any) -> None:
    from esc_perception.perception_node import PerceptionNode
    from rclpy.parameter import Parameter

    node = PerceptionNode(context=ros_context,
                          parameter_overrides=[Parameter("backend", value="corner"),
                                               Parameter("corner.size_px", value=4)])
    try:
        assert isinstance(node.detector, CornerDetector) and node.detector.size == 4
        described = node.describe_parameter("corner.size_px")
        assert described.description == "Side of the box in the corner. [px]"
        assert described.integer_range[0].to_value == 1000
        assert not node.has_parameter("sim.noise")  # the sim backend is not in use
        assert node.semantic is False  # RGB only: no semantic sensor subscriptions
        assert "corner" in node.describe_parameter("backend").additional_constraints
    finally:
        node.destroy_node()


# -- a solver -----------------------------------------------------------------------------------

def solve_last(groundings: Groundings, rules: Sequence[Rule]) -> Decision:
    """Always the last frontier (a test solver)."""
    loss, contributions = onehot_losses(groundings, rules)
    k = groundings.n_frontiers - 1
    choose = np.zeros(groundings.n_frontiers)
    choose[k] = 1.0
    return Decision(k, loss, contributions, choose, float(loss[k]), "last")


@pytest.fixture
def last_solver() -> Iterator[None]:
    SOLVERS.register("last", help="the last frontier")(solve_last)
    try:
        yield
    finally:
        SOLVERS.unregister("last")


def test_solver_is_a_choice_and_dispatched(last_solver: None) -> None:
    meta = _choices(PlannerConfig, "solver")
    assert tuple(meta.choices) == ("onehot", "admm", "psl", "last")
    assert from_mapping(PlannerConfig, {"solver": "last"}).solver == "last"
    g = random_groundings(4, 3, 2, np.random.default_rng(1))
    d = solve(g, rules_for(True, True), "last")
    assert (d.solver, d.choice) == ("last", 3)
    out = bench(sizes=(5,), objects=3, rooms=2, repeats={"onehot": 1, "admm": 1, "last": 1},
                with_psl=False)
    assert {"onehot_5", "admm_5", "last_5"} <= set(out) and "psl_5" not in out


def test_solver_from_the_cli(last_solver: None, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "psl", "--sizes", "5", "--objects", "3", "--rooms", "2", "--no-psl",
                 "--solvers", "last", "onehot", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {"last_5", "onehot_5"} <= set(out) and "admm_5" not in out
    with pytest.raises(SystemExit):
        build_parser().parse_args(["bench", "psl", "--help"])
    assert "onehot, admm, psl, last" in capsys.readouterr().out


def test_solver_in_planner_node(last_solver: None, ros_context: Any) -> None:
    """planner_node accepts and describes it (its policy calls :func:`solve` with it)."""
    _planner_node_takes(ros_context, "solver", "last")


def _planner_node_takes(ros_context: Any, name: str, value: str) -> None:
    """planner_node accepts ``name := value`` and lists ``value`` among the parameter's
    choices."""
    from esc_planner.planner_node import PlannerNode
    from rclpy.parameter import Parameter

    node = PlannerNode(context=ros_context, parameter_overrides=[Parameter(name, value=value)])
    try:
        assert getattr(node.config, name) == value
        assert value in node.describe_parameter(name).additional_constraints
    finally:
        node.destroy_node()


# -- a frontier method --------------------------------------------------------------------------

class Farthest:
    """The candidate with the longest path (a toy: the opposite of ``gow``)."""

    reads_prior = False

    def select(self, c: Choosing) -> Selection:
        return Selection(int(np.argmax(c.path_m)), -np.asarray(c.path_m, np.float64))


@pytest.fixture
def farthest_method() -> Iterator[None]:
    METHODS.register("farthest", help="the farthest frontier")(Farthest())
    try:
        yield
    finally:
        METHODS.unregister("farthest")


def _view(paths: Sequence[float]) -> MapView:
    fronts = [Frontier(i, (1.0 + i, 0.5), 10, d, (0, i)) for i, d in enumerate(paths)]
    return MapView(np.zeros((40, 40), np.int8), 0.05, (0.0, 0.0), fronts)


def test_frontier_method_is_a_choice_dispatched_and_a_row(farthest_method: None) -> None:
    meta = _choices(PlannerConfig, "method")
    assert "farthest" in tuple(meta.choices)
    cfg = from_mapping(PlannerConfig, {"method": "farthest"})
    agent = make_agent(cfg, "toilet", {"sink": 0.9}, {"bathroom": 0.9}, (0.0, 0.0, 0.0),
                       counterfactual=True)
    choice = agent.choose_frontier((0.0, 0.0, 0.0), _view([2.0, 5.0, 3.0]))
    assert choice is not None and (choice.method, choice.index) == ("farthest", 1)
    assert choice.uniform_index is None  # it reads no prior: nothing to compare
    assert parse_row("farthest").method == "farthest"
    with pytest.raises(ValueError, match="reads no prior"):
        parse_row("farthest@uniform")
    assert "farthest" in parameters_markdown()


def test_frontier_method_in_planner_node(farthest_method: None, ros_context: Any) -> None:
    """planner_node accepts and describes it."""
    _planner_node_takes(ros_context, "method", "farthest")
