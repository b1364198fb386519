"""Pinhole intrinsics."""

from __future__ import annotations

import math

import pytest

from esc.camera import CameraIntrinsics


def test_papers_camera() -> None:
    k = CameraIntrinsics.from_hfov(640, 480, 79.0)
    assert k.fx == pytest.approx(388.19, abs=0.01)  # FEASIBILITY.md: 388.19 px
    assert k.fy == k.fx
    assert k.vfov_deg == pytest.approx(63.45, abs=0.01)  # PyBullet takes the vertical fov
    assert (k.cx, k.cy) == (319.5, 239.5)
    assert k.matrix()[0, 2] == 319.5


def test_hfov_roundtrip() -> None:
    for hfov in (30.0, 79.0, 120.0):
        assert CameraIntrinsics.from_hfov(320, 240, hfov).hfov_deg == pytest.approx(hfov)


@pytest.mark.parametrize("hfov", [0.0, 180.0, -5.0, math.nan])
def test_bad_fov(hfov: float) -> None:
    with pytest.raises(ValueError):
        CameraIntrinsics.from_hfov(640, 480, hfov)


def test_bad_size() -> None:
    with pytest.raises(ValueError):
        CameraIntrinsics(0, 480, 1.0, 1.0, 0.0, 0.0)
