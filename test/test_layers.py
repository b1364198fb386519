"""The layering contracts of pyproject.toml cover every module of esc (``make lint`` runs them
with ``lint-imports``): a new top-level module must be placed in a layer or in the core."""

from __future__ import annotations

import pkgutil
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _contracts() -> dict[str, dict[str, object]]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    return {c["id"]: c for c in cfg["contracts"]}


def test_every_esc_module_is_in_a_layer_or_in_the_core() -> None:
    contracts = _contracts()
    layered = {name.strip() for layer in contracts["layers"]["layers"]  # type: ignore[attr-defined]
               for name in str(layer).replace(":", "|").split("|")}
    core = set(contracts["core"]["source_modules"])  # type: ignore[arg-type]
    assert not layered & core
    modules = {f"esc.{m.name}" for m in pkgutil.iter_modules([str(ROOT / "src" / "esc")])}
    assert modules == layered | core, (
        f"not placed: {sorted(modules - layered - core)}; gone: {sorted(layered | core - modules)}")


def test_the_core_may_not_import_any_layer() -> None:
    contracts = _contracts()
    layered = {name.strip() for layer in contracts["layers"]["layers"]  # type: ignore[attr-defined]
               for name in str(layer).replace(":", "|").split("|")}
    forbidden = set(contracts["core"]["forbidden_modules"])  # type: ignore[arg-type]
    assert layered <= forbidden
    assert "rclpy" in forbidden
