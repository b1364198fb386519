"""Config dataclasses: parameter metadata, validation, and the shipped parameter file."""

from __future__ import annotations

from dataclasses import dataclass

import pytest
from helpers import ROOT

from esc.config import ParamMeta, fields_of, from_mapping, named_backends, param, to_mapping
from esc.docs import NODE_CONFIGS, parameters_markdown
from esc.params import ParamFileError, load_param_file, params_for
from esc.sim.config import SimConfig


@dataclass(frozen=True)
class Demo:
    size: int = param(4, "A size.", unit="px", min=1, max=10)
    gain: float = param(0.5, "A gain.", min=0.0, max=1.0)
    mode: str = param("a", "A mode.", choices=("a", "b"))
    names: tuple[str, ...] = param(("x",), "Some names.")
    flag: bool = param(False, "A flag.")


def test_defaults_and_overrides() -> None:
    d = from_mapping(Demo, {"size": 7, "gain": 1, "names": ["p", "q"], "flag": True})
    assert (d.size, d.gain, d.names, d.flag, d.mode) == (7, 1.0, ("p", "q"), True, "a")
    assert isinstance(d.gain, float)
    assert to_mapping(d) == {"size": 7, "gain": 1.0, "mode": "a", "names": ["p", "q"],
                             "flag": True}


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"size": 11}, "above the maximum"),
        ({"size": 0}, "below the minimum"),
        ({"size": 2.5}, "expected an integer"),
        ({"size": True}, "expected an integer"),
        ({"gain": float("nan")}, "finite"),
        ({"gain": "high"}, "expected a number"),
        ({"mode": "c"}, "not one of a, b"),
        ({"flag": 1}, "true or false"),
        ({"names": "x"}, "expected a list"),
        ({"sizes": 3}, "unknown parameter"),
    ],
)
def test_bad_values_are_refused_with_the_field_name(values: dict[str, object],
                                                    message: str) -> None:
    with pytest.raises(ValueError, match=message):
        from_mapping(Demo, values)


def test_list_defaults_must_be_tuples() -> None:
    with pytest.raises(TypeError):
        param([1, 2], "no")


def test_full_description_carries_unit_and_choices() -> None:
    meta = ParamMeta("Speed.", unit="m/s", choices=("slow", "fast"))
    assert meta.full_description() == "Speed. [m/s] One of: slow, fast."


CONFIGS = NODE_CONFIGS


@pytest.mark.parametrize("cls", list(CONFIGS.values()))
def test_every_field_is_documented(cls: type) -> None:
    for name, default, meta, _ in fields_of(cls):
        assert meta.description.endswith("."), name
        if isinstance(default, (int, float)) and not isinstance(default, bool):
            if meta.min is not None:
                assert default >= meta.min, name
            if meta.max is not None:
                assert default <= meta.max, name
        if meta.choices:
            assert default in meta.choices, name


def test_shipped_parameter_file_matches_the_configs() -> None:
    files = load_param_file(ROOT / "src" / "esc_bringup" / "params" / "esc.yaml")
    for node, cls in CONFIGS.items():
        values = {k: v for k, v in params_for(node, files).items() if k != "use_sim_time"}
        from_mapping(cls, values)  # raises on a typo or an out-of-range value


def test_sim_defaults_are_the_papers_agent() -> None:
    c = SimConfig()
    k = c.intrinsics()
    assert (c.robot_radius_m, c.camera_height_m, c.depth_max_m) == (0.18, 0.88, 5.0)
    assert (k.width, k.height) == (640, 480)
    assert k.hfov_deg == pytest.approx(79.0)
    assert (c.max_step_m, c.max_turn_deg) == (0.25, 30.0)


def test_param_file_errors(tmp_path: object) -> None:
    from pathlib import Path

    d = Path(str(tmp_path))
    with pytest.raises(ParamFileError, match="cannot read"):
        load_param_file(d / "missing.yaml")
    (d / "bad.yaml").write_text("a: [1,\n")
    with pytest.raises(ParamFileError, match="not valid YAML"):
        load_param_file(d / "bad.yaml")
    (d / "flat.yaml").write_text("mapping_node:\n  resolution_m: 0.1\n")
    with pytest.raises(ParamFileError, match="ros__parameters"):
        load_param_file(d / "flat.yaml")
    (d / "ok.yaml").write_text(
        "/**:\n  ros__parameters:\n    a: 1\n"
        "n:\n  ros__parameters:\n    a: 2\n    grp:\n      b: x\n")
    files = load_param_file(d / "ok.yaml")
    assert params_for("n", files) == {"a": 2, "grp.b": "x"}
    assert params_for("other", files) == {"a": 1}


def test_parameter_docs_are_current() -> None:
    doc = (ROOT / "docs" / "parameters.md").read_text()
    assert parameters_markdown() in doc, "regenerate docs/parameters.md: esc info --params"


def test_backend_settings_are_parameters_under_the_backends_name() -> None:
    from esc.perception.config import PerceptionConfig
    from esc.perception.sim_detector import SimSettings
    from esc.reasoning.chat import ChatSettings
    from esc.reasoning.config import ReasoningConfig

    assert PerceptionConfig().backends == {}  # every backend at its defaults
    c = from_mapping(PerceptionConfig, {"sim.noise": "harsh", "sim.depth_max_m": 4.0})
    assert c.backends == {"sim": SimSettings(noise="harsh", depth_max_m=4.0)}
    with pytest.raises(ValueError, match="noise: 'loud' is not one of perfect, paper, harsh"):
        from_mapping(PerceptionConfig, {"sim.noise": "loud"})
    with pytest.raises(ValueError, match=r"unknown parameter.*sim_noise"):
        from_mapping(PerceptionConfig, {"sim_noise": "paper"})  # the name before issue 22
    r = from_mapping(ReasoningConfig, {"backend": "chat", "chat.base_url": "http://h:1/v1"})
    assert r.backends == {"chat": ChatSettings(base_url="http://h:1/v1")}
    # the backends a node declares: the chosen one, and the one a control wraps
    names = {(): ["embedding"], (("backend", "chat"),): ["chat"],
             (("backend", "uniform"),): [],
             (("backend", "shuffled"), ("control_of", "chat")): ["chat"]}
    for given, expected in names.items():
        assert [e.name for e in named_backends(ReasoningConfig, dict(given))] == expected
    assert [e.name for e in named_backends(PerceptionConfig, {})] == ["sim"]
