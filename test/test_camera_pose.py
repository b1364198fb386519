"""mapping_node's camera pose of a depth frame without TF (esc.ros.camera_pose): the odometry
buffer's answers, and why a frame finds none, counted and said as what it is."""

from __future__ import annotations

import pytest

from esc.mapping.config import MappingConfig
from esc.pose_source import PoseSource
from esc.ros.camera_pose import CameraLocator
from esc.sync import DropCounter, Pose2D, StampBuffer

pytestmark = pytest.mark.ros  # esc.ros imports rclpy

MS = 1_000_000


class Lines:
    """What a StatusReporter would publish: (level, text), and its drop counter."""

    def __init__(self) -> None:
        self.stats = DropCounter()
        self.said: list[tuple[str, str]] = []

    def ok(self, text: str, phase: str | None = None) -> None:
        self.said.append(("ok", text))

    def warn(self, text: str, phase: str | None = None) -> None:
        self.said.append(("warn", text))

    def error(self, text: str, phase: str | None = None) -> None:
        self.said.append(("error", text))


def locator() -> tuple[CameraLocator, Lines]:
    cfg = MappingConfig(pose_source="odom", sync_tolerance_s=0.01, pose_gap_s=0.2)
    poses: StampBuffer[Pose2D] = StampBuffer(10)
    for t_ms, x in ((1000, 0.0), (1100, 0.1), (2000, 1.0)):  # a 0.9 s gap after 1.1 s
        poses.put(t_ms * MS, (x, 0.0, 0.0))
    lines = Lines()
    return CameraLocator(cfg, None, PoseSource("odom", False, 0.0), lines, poses), lines


def test_odometry_poses_are_interpolated_and_misses_named_as_odometry_misses() -> None:
    loc, lines = locator()
    found, why, _ = loc.locate(1050 * MS, "camera", 0.0)
    assert why == "ok" and found is not None and found[0][0] == pytest.approx(0.05)
    assert loc.locate(3000 * MS, "camera", 0.0)[1] == "wait"  # newer than every pose
    assert loc.locate(500 * MS, "camera", 0.0)[1] == "odom_too_old"
    assert loc.locate(1500 * MS, "camera", 0.0)[1] == "odom_gap"
    loc.no_pose("odom_too_old", "", "camera")
    loc.no_pose("odom_gap", "", "camera")
    # Not tf2's "no longer in the tf2 cache": the odometry buffer had nothing around it.
    assert lines.stats.counts() == {"no_pose": 2}
    assert lines.said == [
        ("warn", "dropped a depth frame: no odometry around its stamp (too old)"),
        ("warn", "dropped a depth frame: no odometry around its stamp (gap)")]


def test_a_tf_miss_is_counted_by_its_reason_and_said_once() -> None:
    loc, lines = locator()
    loc.no_pose("too_old", "", "camera")
    loc.no_pose("too_old", "", "camera")
    loc.no_pose("unconnected", "no path", "camera")
    assert lines.stats.counts() == {"tf_too_old": 2, "tf_unconnected": 1}
    assert [level for level, _ in lines.said] == ["warn", "error"]
    assert "no longer in the tf2 cache (map -> camera)" in lines.said[0][1]
