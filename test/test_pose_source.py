"""The pose-source rule of mapping_node and planner_node (esc.pose_source), on literal inputs."""

from __future__ import annotations

import pytest

from esc.pose_source import PoseSource


def test_odom_reads_no_tf_and_tf_needs_tf2() -> None:
    assert not PoseSource("odom", have_tf2=True, wait_s=0.5).reads_tf
    assert not PoseSource("auto", have_tf2=False, wait_s=0.5).uses_tf  # no tf2: odometry
    with pytest.raises(ValueError, match="pose_source tf: tf2_ros is not installed"):
        PoseSource("tf", have_tf2=False, wait_s=0.5)
    with pytest.raises(ValueError, match="one of auto, tf, odom"):
        PoseSource("gps", have_tf2=True, wait_s=0.5)


def test_auto_waits_for_a_first_tf_then_falls_back_until_tf_comes() -> None:
    s = PoseSource("auto", have_tf2=True, wait_s=0.5)
    assert s.uses_tf
    assert s.after_miss("no_tf", waited_s=0.2) == "wait"
    assert s.uses_tf  # still waiting
    assert s.after_miss("no_tf", waited_s=0.5) == "odom"
    assert not s.uses_tf
    s.tf_arrived()
    assert s.uses_tf
    # TF that came but is late, or frames that do not connect, never fall back to odometry.
    assert s.after_miss("wait", waited_s=0.1) == "wait"
    assert s.after_miss("wait", waited_s=0.7) == "late"
    assert s.after_miss("unconnected", waited_s=0.0) == "drop"
    assert s.after_miss("too_old", waited_s=0.0) == "drop"
    assert s.uses_tf


def test_tf_waits_then_gives_up_and_never_falls_back() -> None:
    s = PoseSource("tf", have_tf2=True, wait_s=0.5)
    assert s.after_miss("no_tf", waited_s=0.4) == "wait"
    assert s.after_miss("no_tf", waited_s=0.6) == "late"
    assert s.after_miss("bad", waited_s=0.0) == "drop"
    assert s.uses_tf


def test_the_planner_cannot_wait() -> None:
    """wait_s 0 (the planner): auto falls back on the first odometry without any TF, tf
    holds still."""
    auto = PoseSource("auto", have_tf2=True, wait_s=0.0)
    assert auto.after_miss("no_tf", waited_s=0.0) == "odom" and not auto.uses_tf
    tf = PoseSource("tf", have_tf2=True, wait_s=0.0)
    assert tf.after_miss("no_tf", waited_s=0.0) == "late"
    assert tf.after_miss("wait", waited_s=0.0) == "late"


def test_one_line_per_change_of_state() -> None:
    s = PoseSource("auto", have_tf2=True, wait_s=0.5)
    assert [s.changed(w) for w in ("tf", "tf", "odom", "odom", "tf")] == [
        True, False, True, False, True]
