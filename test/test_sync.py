"""The stamp-join / newest-value helpers, the goal rule and the node statistics, on literal
integers (no ROS)."""

from __future__ import annotations

import math

import pytest

from esc.goals import GoalError, GoalState, parse_goal
from esc.stats import NodeStats
from esc.sync import ClockWatch, StampBuffer, StampJoin, interpolate, pose_at


def test_buffer_keeps_the_newest_in_stamp_order() -> None:
    b: StampBuffer[str] = StampBuffer(3)
    assert b.put(10, "a") is None and b.put(30, "c") is None and b.put(20, "b") is None
    assert b.stamps() == [10, 20, 30]  # out-of-order arrival, stamp order kept
    assert b.put(40, "d") == 10  # the oldest goes
    assert b.newest() == (40, "d") and 10 not in b
    assert b.put(30, "c2") is None and b.get(30) == "c2" and len(b) == 3  # a re-sent stamp
    assert b.drop_until(30) == 2 and b.stamps() == [40]
    with pytest.raises(ValueError, match="capacity"):
        StampBuffer(0)


def test_join_hands_out_the_newest_complete_stamp_and_counts_the_skipped() -> None:
    j = StampJoin(("rgb", "depth"), capacity=4)
    for t in (1, 2, 3):
        j.put("rgb", t, f"c{t}")
    j.put("depth", 1, "d1")
    j.put("depth", 3, "d3")
    assert j.newest_complete() == 3
    assert j.take(3) == {"rgb": "c3", "depth": "d3"}
    assert j.drops.counts() == {"stale": 1}  # stamp 1 was complete and skipped
    assert j.newest_complete() is None  # everything up to 3 is gone
    assert not j.put("rgb", 3, "again") and not j.put("depth", 2, "late")
    assert j.drops.counts() == {"repeat": 1, "stale": 2}
    assert j.put("rgb", 4, "c4") and j.newest_complete(after=3) is None
    with pytest.raises(KeyError):
        j.take(4)
    with pytest.raises(KeyError, match="no stream"):
        j.put("semantic", 5, None)
    j.clear()  # a restart: older stamps are welcome again
    assert j.put("rgb", 1, "c1") and j.put("depth", 1, "d1") and j.newest_complete() == 1


def test_join_counts_samples_evicted_before_they_completed() -> None:
    j = StampJoin(("a", "b"), capacity=2)
    j.put("a", 1, 1)
    j.put("a", 2, 2)
    j.put("a", 3, 3)  # 1 never got its b
    assert j.drops.counts() == {"incomplete": 1}
    for t in (2, 3):
        j.put("b", t, t)
    j.put("a", 4, 4)  # 2 was complete: evicted without a count, from both streams
    j.put("b", 4, 4)
    assert j.drops.counts() == {"incomplete": 1}
    assert j.peek(4) == {"a": 4, "b": 4} and j.newest_complete() == 4


def test_pose_at_interpolates_holds_and_waits() -> None:
    poses: StampBuffer[tuple[float, float, float]] = StampBuffer(10)
    poses.put(100, (0.0, 0.0, 0.0))
    poses.put(200, (1.0, 2.0, math.pi / 2))
    exact = pose_at(poses, 200, tolerance=5, max_gap=150)
    assert exact.reason == "exact" and exact.pose == (1.0, 2.0, math.pi / 2)
    mid = pose_at(poses, 150, tolerance=5, max_gap=150)
    assert mid.reason == "interpolated"
    assert mid.pose == pytest.approx((0.5, 1.0, math.pi / 4))
    assert pose_at(poses, 203, 5, 150).reason == "held"
    assert pose_at(poses, 300, 5, 150) == pose_at(poses, 300, 5, 150)
    assert pose_at(poses, 300, 5, 150).reason == "wait"  # odometry is on its way
    assert pose_at(poses, 10, 5, 150).reason == "too_old"
    assert pose_at(poses, 150, 5, 50).reason == "gap"  # 100 apart, more than 50
    assert pose_at(StampBuffer(2), 1, 5, 5).reason == "wait"


def test_yaw_interpolates_along_the_shorter_arc() -> None:
    a, b = (0.0, 0.0, math.radians(170)), (0.0, 0.0, math.radians(-170))
    assert math.degrees(interpolate(a, b, 0.5)[2]) == pytest.approx(180.0) or \
        math.degrees(interpolate(a, b, 0.5)[2]) == pytest.approx(-180.0)
    assert math.degrees(interpolate(a, b, 0.25)[2]) == pytest.approx(175.0)


def test_clock_watch_sees_a_step_back_beyond_its_tolerance() -> None:
    w = ClockWatch(tolerance=10)
    assert [w.went_back(t) for t in (100, 200, 195, 300, 5, 6)] == [
        False, False, False, False, True, False]


def test_clock_watch_checks_each_stream_against_itself() -> None:
    w = ClockWatch(tolerance=10)
    # Maps lag odometry by far more than the tolerance: no jump.
    seen = [w.observe(s, t) for s, t in (("odom", 100), ("odom", 200), ("maps", 50),
                                          ("odom", 300), ("maps", 150))]
    assert seen == ["ok"] * 5
    # A reset: odometry starts again at 0; a late map of the old epoch is "old", not a
    # second jump; the new epoch's first map is fine.
    assert w.observe("odom", 0) == "new_epoch"
    assert w.observe("maps", 250) == "old"
    assert w.observe("odom", 20) == "ok"
    assert w.observe("maps", 5) == "ok"
    assert w.observe("maps", 1) == "ok"  # within the tolerance of its stream


@pytest.mark.parametrize(("raw", "goal"), [
    ("Toilet", "toilet"), ("  tv_monitor ", "tv_monitor"), ("Washing   Machine",
                                                         "washing machine"),
    ("Stühle", "stühle")])
def test_goal_rule_normalises(raw: str, goal: str) -> None:
    assert parse_goal(raw) == goal


@pytest.mark.parametrize(("raw", "why"), [
    ("", "empty"), ("   ", "empty"), ("123", "no letters"), ("!!!", "no letters"),
    ("x" * 101, "at most 100"), ("bed\x00", "control")])
def test_goal_rule_refuses(raw: str, why: str) -> None:
    with pytest.raises(GoalError, match=why):
        parse_goal(raw)


def test_goal_state_new_only_when_it_changes_or_the_search_ended() -> None:
    s = GoalState()
    assert not s.running
    assert s.offer("toilet").new and s.running
    assert not s.offer("Toilet").new  # the running goal again: nothing changes
    with pytest.raises(GoalError):
        s.offer("")
    assert s.goal == "toilet" and s.running  # a refused goal leaves the state alone
    assert s.offer("bed").new
    s.end()
    assert not s.running
    assert s.offer("bed").new and s.running  # the same goal after the end: a new search


def test_node_stats_rate_latency_drops() -> None:
    st = NodeStats(window=4)
    st.snapshot(0.0)
    for lat in (0.010, 0.020, 0.030, 0.040, 0.050):
        st.done(lat)
    st.done(None)
    st.drop("stale", 2)
    snap = st.snapshot(2.0, stale=("/odom",))
    assert snap.rate_hz == pytest.approx(3.0)  # 6 in 2 s
    assert snap.latency_ms_p50 == pytest.approx(35.0)  # the window keeps the last 4
    assert snap.processed == 6 and snap.drops == {"stale": 2}
    assert "stale: /odom" in snap.line() and "dropped stale 2" in snap.line()
    empty = NodeStats().snapshot(1.0)
    assert math.isnan(empty.latency_ms_p50) and "no latency yet" in empty.line()
