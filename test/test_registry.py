"""esc.registry: registering, looking up, errors, lazy built-ins, and registry-backed choices."""

from __future__ import annotations

import argparse
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

from esc.config import ParamMeta, fields_of, from_mapping, param
from esc.registry import LazyNames, Registry, UnknownNameError


def _fresh() -> Registry[type]:
    return Registry("widget")


def test_register_get_names_help() -> None:
    reg = _fresh()

    @reg.register("round", help="a  round\n widget")
    class Round:
        pass

    @reg.register("square")
    class Square:
        pass

    assert reg.get("round") is Round and reg.get("square") is Square
    assert reg.names() == ("round", "square") == tuple(reg)
    assert "round" in reg and "oval" not in reg and 3 not in reg
    assert len(reg) == 2
    assert reg.help("round") == "a round widget" and reg.help("square") == ""
    assert reg.describe() == "round (a round widget), square"
    assert reg.entry("round").module == __name__
    assert "round, square" in repr(reg)


def test_decorator_returns_the_object_unchanged() -> None:
    reg: Registry[object] = Registry("solver")

    def solve(a: int, b: int = 2) -> int:
        return a + b

    assert reg.register("plus")(solve) is solve
    assert reg.get("plus") is solve


def test_duplicate_name_is_refused() -> None:
    reg = _fresh()

    @reg.register("round")
    class Round:
        pass

    class Other:
        pass

    with pytest.raises(ValueError, match=r"widget 'round' is already registered by .*Round"):
        reg.register("round")(Other)
    assert reg.get("round") is Round
    reg.add("round", Round)  # the same object again (a module imported twice) is no conflict
    assert reg.names() == ("round",)
    values: Registry[str] = Registry("word")
    values.add("w", "one")
    with pytest.raises(ValueError, match="already registered by 'one'"):
        values.add("w", "two")  # plain values are compared by identity


def test_unknown_name_error_lists_the_known_names() -> None:
    reg = _fresh()
    reg.add("b", int)
    reg.add("a", str)
    with pytest.raises(UnknownNameError) as info:
        reg.get("c")
    assert str(info.value) == "unknown widget 'c' (known: b, a)"
    assert isinstance(info.value, KeyError)
    assert (info.value.name, info.value.known) == ("c", ("b", "a"))
    with pytest.raises(KeyError, match="known: none"):
        _fresh().get("c")


@pytest.mark.parametrize("bad", ["", " x", "a b", "a,b", "table:file", "-x", "x\n"])
def test_names_must_be_plain(bad: str) -> None:
    with pytest.raises(ValueError, match="must be letters"):
        _fresh().add(bad, int)


def test_required_attributes_are_checked() -> None:
    reg: Registry[type] = Registry("backend", requires=("from_config",))

    class NoFactory:
        pass

    with pytest.raises(TypeError, match=r"backend 'x': .*NoFactory has no from_config"):
        reg.register("x")(NoFactory)
    assert "x" not in reg


def test_unregister() -> None:
    reg = _fresh()
    reg.add("a", int)
    reg.unregister("a")
    assert reg.names() == ()
    with pytest.raises(UnknownNameError):
        reg.unregister("a")


def test_builtin_modules_load_on_first_lookup_and_come_first(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch
                                                               ) -> None:
    """The built-ins' modules are imported when a name is first read (not when the registry
    is made), and they come before other registrations, in the order of ``modules``."""
    reg: Registry[object] = Registry("gadget", modules=("esc_test_gadgets_b",
                                                        "esc_test_gadgets_a"))
    for name in ("a", "b"):
        (tmp_path / f"esc_test_gadgets_{name}.py").write_text(textwrap.dedent(f"""
            import test_registry_holder

            @test_registry_holder.REG.register({name!r})
            class Gadget:
                label = {name.upper()!r}
        """))
    holder = type(sys)("test_registry_holder")
    holder.REG = reg  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "test_registry_holder", holder)
    monkeypatch.syspath_prepend(str(tmp_path))
    for m in ("esc_test_gadgets_a", "esc_test_gadgets_b"):
        monkeypatch.delitem(sys.modules, m, raising=False)

    class Mine:  # registered first, from elsewhere
        pass

    reg.add("mine", Mine)
    assert "esc_test_gadgets_a" not in sys.modules  # nothing imported yet
    assert reg.names() == ("b", "a", "mine")
    assert reg.get("a").label == "A"  # type: ignore[attr-defined]
    assert reg.entry("b").module == "esc_test_gadgets_b"


def test_config_choices_read_the_registry_live() -> None:
    """A registry as a param's choices: an implementation registered after the dataclass was
    defined is allowed, listed with its help, and shown by the descriptor text."""
    reg: Registry[object] = Registry("mode")
    reg.add("fast", object(), help="the quick one")

    @dataclass(frozen=True)
    class Cfg:
        mode: str = param("fast", "Mode.", choices=reg)

    [(_, _, meta, _)] = fields_of(Cfg)
    with pytest.raises(ValueError, match="'slow' is not one of fast"):
        from_mapping(Cfg, {"mode": "slow"})
    reg.add("slow", object(), help="the careful one")
    assert from_mapping(Cfg, {"mode": "slow"}).mode == "slow"
    assert meta.full_description() == ("Mode. One of: fast (the quick one), slow (the careful "
                                       "one).")
    assert ParamMeta("Speed.", choices=("a", "b")).choices_text() == "a, b"


def test_lazy_names_as_argparse_choices() -> None:
    names = LazyNames("esc.planner.psl:SOLVERS")
    p = argparse.ArgumentParser(prog="t", exit_on_error=False)
    p.add_argument("--solver", metavar="SOLVER", choices=names, help="one of %(choices)s")
    assert p.parse_args(["--solver", "admm"]).solver == "admm"
    assert "onehot, admm, psl" in p.format_help()
    with pytest.raises(argparse.ArgumentError, match="invalid choice: 'nope'"):
        p.parse_args(["--solver", "nope"])
    with pytest.raises(TypeError, match="not a Registry"):
        list(LazyNames("esc.planner.psl:HINGES"))


def test_a_registration_may_bring_its_own_settings() -> None:
    @dataclass(frozen=True)
    class Gain:
        gain: float = param(1.0, "Gain.", min=0.0)

    reg: Registry[type] = Registry("thing")
    reg.add("plain", int)
    reg.add("tuned", float, config=Gain)
    assert reg.config("plain") is None and reg.settings("plain") is None
    assert reg.config("tuned") is Gain and reg.entry("tuned").prefix == "tuned."
    assert reg.settings("tuned") == Gain() and reg.settings("tuned", {}) == Gain()
    assert reg.settings("tuned", {"tuned": Gain(2.0)}) == Gain(2.0)
    assert [e.name for e in reg.configured()] == ["tuned"]
    with pytest.raises(TypeError, match="are not a Gain"):
        reg.settings("tuned", {"tuned": 2.0})
    with pytest.raises(ValueError, match="prefixes parameter names"):
        reg.add("tuned-2", str, config=Gain)  # not a token of a ROS parameter name
    with pytest.raises(TypeError, match="is not a dataclass"):
        reg.add("odd", str, config=dict)

    @dataclass(frozen=True)
    class Bare:
        gain: float

    with pytest.raises(TypeError, match="gain have no default"):
        reg.add("bare", str, config=Bare)
