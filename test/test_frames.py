"""Frames, mounts and quaternions of the ROS-free core (esc.frames), on literal values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from esc.frames import (
    LINK_Q_OPTICAL,
    LINK_R_OPTICAL,
    CameraMount,
    FrameError,
    check_frame_id,
    matrix_quaternion,
    planar_T,
    pose2d,
    quaternion_matrix,
)
from esc.mapping.projection import map_T_camera


def test_optical_rotation_is_rep103() -> None:
    # Optical z (forward) is the link's x, optical x (right) is the link's -y, optical y (down)
    # is the link's -z.
    np.testing.assert_allclose(LINK_R_OPTICAL @ [0, 0, 1], [1, 0, 0])
    np.testing.assert_allclose(LINK_R_OPTICAL @ [1, 0, 0], [0, -1, 0])
    np.testing.assert_allclose(LINK_R_OPTICAL @ [0, 1, 0], [0, 0, -1])
    np.testing.assert_allclose(quaternion_matrix(*LINK_Q_OPTICAL), LINK_R_OPTICAL, atol=1e-12)


def test_mount_height_offset_and_tilt() -> None:
    m = CameraMount(height_m=1.2, forward_m=0.3, pitch_deg=30.0)
    t = m.base_T_optical()
    np.testing.assert_allclose(t[:3, 3], [0.3, 0.0, 1.2])
    axis = t[:3, :3] @ [0.0, 0.0, 1.0]  # the optical axis looks forward and 30 deg down
    np.testing.assert_allclose(axis, [math.cos(math.radians(30)), 0.0,
                                      -math.sin(math.radians(30))], atol=1e-12)
    # The point on the optical axis 2 m ahead of the camera, in base_link.
    p = t @ [0.0, 0.0, 2.0, 1.0]
    np.testing.assert_allclose(p[:3], [0.3 + 2 * math.cos(math.radians(30)), 0.0,
                                       1.2 - 2 * math.sin(math.radians(30))], atol=1e-12)


def test_map_T_camera_is_the_planar_pose_times_the_mount() -> None:
    t = map_T_camera(1.0, -2.0, 0.5, 0.7, math.radians(10), forward_m=0.2)
    want = planar_T(1.0, -2.0, 0.5) @ CameraMount(0.7, 0.2, 10.0).base_T_optical()
    np.testing.assert_allclose(t, want)
    x, y, yaw = pose2d(planar_T(1.0, -2.0, 0.5))
    assert (x, y) == (1.0, -2.0) and yaw == pytest.approx(0.5)


@pytest.mark.parametrize("q", [(0.0, 0.0, 0.0, 1.0), (0.0, 0.0, math.sin(1.0), math.cos(1.0)),
                               LINK_Q_OPTICAL, (0.1, -0.7, 0.2, 0.6782329983125269),
                               (1.0, 0.0, 0.0, 0.0)])
def test_quaternion_round_trip(q: tuple[float, float, float, float]) -> None:
    r = quaternion_matrix(*q)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    back = matrix_quaternion(r)
    sign = 1.0 if np.dot(back, q) >= 0 else -1.0
    np.testing.assert_allclose(np.multiply(back, sign), q, atol=1e-9)


@pytest.mark.parametrize("q", [(0.0, 0.0, 0.0, 0.0), (1e308, 0.0, 0.0, 1.0),
                               (math.nan, 0.0, 0.0, 1.0), (0.0, 0.0, 0.5, 0.5)])
def test_bad_quaternions_are_refused(q: tuple[float, float, float, float]) -> None:
    with pytest.raises(FrameError):
        quaternion_matrix(*q)


@pytest.mark.parametrize("name", ["map", "base_link", "robot1/base_link", "_x"])
def test_valid_frame_ids(name: str) -> None:
    assert check_frame_id(name) == name


@pytest.mark.parametrize("name", ["", "/map", "base link", "map/", "1map", "a//b", "map\n"])
def test_invalid_frame_ids_are_refused_with_the_parameter_name(name: str) -> None:
    with pytest.raises(FrameError, match="robot_frame"):
        check_frame_id(name, "robot_frame")


def test_configs_refuse_bad_frames_at_construction() -> None:
    from esc.mapping.config import MappingConfig
    from esc.planner.config import PlannerConfig

    with pytest.raises(FrameError, match="map_frame '/map'"):
        MappingConfig(map_frame="/map")
    with pytest.raises(FrameError, match="both 'base_link'"):
        MappingConfig(map_frame="base_link")
    with pytest.raises(FrameError, match="camera_frame"):
        MappingConfig(camera_frame="cam era")
    with pytest.raises(FrameError, match="map_frame"):
        PlannerConfig(map_frame="")
