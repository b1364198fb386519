"""ament index lookup, and the installed layout ``ros2 run`` needs."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from helpers import ROOT

from esc import ament
from esc.launch import GRAPH


def _fake_prefix(root: Path, pkg: str, exe: str) -> Path:
    (root / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (root / "share" / "ament_index" / "resource_index" / "packages" / pkg).write_text("")
    (root / "lib" / pkg).mkdir(parents=True)
    path = root / "lib" / pkg / exe
    path.write_text("#!/bin/sh\n")
    path.chmod(0o755)
    return path


def test_lookup_in_search_order(tmp_path: Path) -> None:
    a = _fake_prefix(tmp_path / "a", "pkg", "exe")
    _fake_prefix(tmp_path / "b", "pkg", "exe")
    env = {"AMENT_PREFIX_PATH": f"{tmp_path / 'a'}{os.pathsep}{tmp_path / 'b'}"}
    assert ament.executable("pkg", "exe", env) == a
    with pytest.raises(ament.NotInstalledError, match="no executable 'other'"):
        ament.executable("pkg", "other", env)
    with pytest.raises(ament.NotInstalledError, match="not in the ament index"):
        ament.package_prefix("nope", env)


def test_not_executable_is_not_found(tmp_path: Path) -> None:
    exe = _fake_prefix(tmp_path, "pkg", "exe")
    exe.chmod(0o644)
    with pytest.raises(ament.NotInstalledError):
        ament.executable("pkg", "exe", {"AMENT_PREFIX_PATH": str(tmp_path)})


@pytest.mark.parametrize("spec", GRAPH, ids=lambda s: s.executable)
def test_every_node_is_installed_ros2_run_compatibly(spec: object) -> None:
    pkg, exe = spec.package, spec.executable  # type: ignore[attr-defined]
    install = ROOT / "install" / pkg
    assert (install / "lib" / pkg / exe).is_file(), "run make build"
    assert os.access(install / "lib" / pkg / exe, os.X_OK)
    assert (install / "share" / "ament_index" / "resource_index" / "packages" / pkg).is_file()
    assert (install / "share" / pkg / "package.xml").is_file()
    assert ament.executable(pkg, exe) == install / "lib" / pkg / exe


def test_bringup_and_interfaces_are_indexed() -> None:
    assert (ament.share_dir("esc_bringup") / "params" / "esc.yaml").is_file()
    assert (ament.share_dir("esc_bringup") / "config" / "fastdds_shm.xml").is_file()
    assert (ament.share_dir("esc_interfaces") / "msg" / "Detection2DArray.msg").is_file()
