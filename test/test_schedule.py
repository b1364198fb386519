"""mapping_node's frame scheduling (esc.mapping.schedule) on literal stamps (ns) and times (s)."""

from __future__ import annotations

from typing import Any

import numpy as np

from esc.mapping.schedule import (
    DEPTH_FRAMES_KEPT,
    DETECTIONS_KEPT,
    DepthFrame,
    FramePose,
    FrameSchedule,
    Located,
)
from esc.sync import Pose2D

EYE = np.eye(4)


class Hooks:
    """A node that records what the schedule asks of it; poses come from ``poses`` by stamp
    (missing: ``wait``), or a fixed reason from ``reasons``."""

    def __init__(self) -> None:
        self.poses: dict[int, FramePose] = {}
        self.reasons: dict[int, str] = {}
        self.refuse: set[int] = set()
        self.log: list[tuple[Any, ...]] = []
        self.now = 0.0

    def locate(self, stamp_ns: int, camera_frame: str, arrived_s: float) -> Located:
        if stamp_ns in self.poses:
            return self.poses[stamp_ns], "ok", ""
        return None, self.reasons.get(stamp_ns, "wait"), ""

    def map_frame(self, stamp_ns: int, frame: DepthFrame, found: FramePose) -> bool:
        self.log.append(("map", stamp_ns))
        return stamp_ns not in self.refuse

    def no_pose(self, why: str, detail: str, camera_frame: str) -> None:
        self.log.append(("no_pose", why))

    def fuse(self, objects: Any, rooms: Any, frame: DepthFrame, found: FramePose) -> None:
        self.log.append(("fuse", objects, rooms))

    def publish(self, header_stamp: Any, pose: Pose2D, arrived_s: float | None) -> float:
        self.log.append(("publish", header_stamp, arrived_s))
        return self.now

    def drop(self, reason: str) -> None:
        self.log.append(("drop", reason))

    def warn(self, line: str) -> None:
        self.log.append(("warn", line))


def make(lockstep: bool) -> tuple[FrameSchedule, Hooks]:
    hooks = Hooks()
    s = FrameSchedule(lockstep, detection_timeout_s=1.0, publish_period_s=0.2, hooks=hooks,
                      clock=lambda: hooks.now)
    s.ready = True
    return s, hooks


def frame(stamp: int, arrived_s: float = 0.0) -> DepthFrame:
    return DepthFrame(np.ones((2, 2), np.float32), f"h{stamp}", arrived_s, "cam")


def pose(x: float) -> FramePose:
    return (x, 0.0, 0.0), EYE


def events(h: Hooks, kind: str) -> list[tuple[Any, ...]]:
    return [e for e in h.log if e[0] == kind]


def test_lockstep_maps_every_frame_in_order_and_publishes_once_detections_are_fused() -> None:
    s, h = make(lockstep=True)
    s.add_depth(200, frame(200))  # a later frame first (a replayed bag), both before odometry
    s.add_depth(100, frame(100))
    assert s.pending == 100 and not events(h, "map")
    h.poses = {100: pose(0.0), 200: pose(0.1)}
    s.pose_arrived()
    assert events(h, "map") == [("map", 100)] and s.waiting == (100, 0.0)
    s.add_detections(100, "objects", "o100")
    assert not events(h, "publish")  # its rooms array is still on its way
    s.add_detections(100, "rooms", "r100")
    assert events(h, "fuse") == [("fuse", "o100", "r100")]
    # The maps of 100 go out, then 200 is mapped and waits for its own detections.
    assert events(h, "publish") == [("publish", "h100", 0.0)]
    assert events(h, "map") == [("map", 100), ("map", 200)] and s.waiting == (200, 0.0)
    s.add_depth(200, frame(200))  # re-sent by the simulator: mapped once
    assert ("drop", "repeat") in h.log and s.mapped == 200


def test_lockstep_waits_for_the_pose_then_maps() -> None:
    s, h = make(lockstep=True)
    s.add_depth(100, frame(100))
    assert not events(h, "map") and s.pending == 100  # odometry not here yet
    h.poses[100] = pose(0.0)
    s.pose_arrived()
    assert events(h, "map") == [("map", 100)]


def test_lockstep_publishes_without_detections_after_the_timeout() -> None:
    s, h = make(lockstep=True)
    h.poses = {100: pose(0.0), 200: pose(0.1)}
    s.add_depth(100, frame(100))
    s.add_depth(200, frame(200))
    h.now = 1.0
    s.housekeeping()
    assert not events(h, "publish")  # 1.0 s is not more than detection_timeout_s
    h.now = 1.01
    s.housekeeping()
    assert ("drop", "detections_late") in h.log and len(events(h, "warn")) == 1
    assert "none within 1 s" in events(h, "warn")[0][1]
    assert events(h, "publish") == [("publish", "h100", 0.0)]
    assert s.waiting == (200, 1.01)  # the next frame is mapped and waits


def test_a_frame_without_pose_is_dropped_and_the_next_one_mapped() -> None:
    s, h = make(lockstep=True)
    s.add_depth(100, frame(100))
    s.add_depth(200, frame(200))
    h.reasons[100] = "late"
    h.poses[200] = pose(0.0)
    s.pose_arrived()
    assert events(h, "no_pose") == [("no_pose", "late")] and s.pending == 200
    s.housekeeping()  # the next call maps the next frame
    assert events(h, "map") == [("map", 200)]
    s.add_depth(100, frame(100))  # older than the mapped frame: a repeat
    assert h.log[-1] == ("drop", "repeat")


def test_a_refused_frame_is_not_mapped() -> None:
    s, h = make(lockstep=False)
    h.poses[100] = pose(0.0)
    h.refuse.add(100)
    s.add_depth(100, frame(100))
    s.housekeeping()
    assert events(h, "map") == [("map", 100)] and s.mapped == -1 and s.dirty is None


def test_live_maps_the_newest_frame_and_publishes_at_most_every_period() -> None:
    s, h = make(lockstep=False)
    h.poses = {100: pose(0.0), 200: pose(0.1), 300: pose(0.2)}
    s.add_depth(100, frame(100, 0.0))
    s.add_depth(200, frame(200, 0.01))  # 100 was never mapped: stale
    assert ("drop", "stale") in h.log and not events(h, "map")
    h.now = 0.02
    s.housekeeping()
    assert events(h, "map") == [("map", 200)]
    assert events(h, "publish") == [("publish", "h200", 0.01)]
    s.add_depth(300, frame(300, 0.03))
    h.now = 0.1
    s.housekeeping()  # mapped, but the last publication is 0.08 s old
    assert events(h, "map")[-1] == ("map", 300) and len(events(h, "publish")) == 1
    h.now = 0.22
    s.housekeeping()
    assert events(h, "publish")[-1] == ("publish", "h300", 0.03)


def test_live_fuses_detections_of_a_stale_frame_and_republishes() -> None:
    s, h = make(lockstep=False)
    h.poses = {100: pose(0.0), 200: pose(0.1)}
    s.add_depth(100, frame(100))
    s.add_depth(200, frame(200))
    s.housekeeping()  # maps 200 and publishes it
    assert len(events(h, "publish")) == 1
    s.add_detections(100, "objects", "o100")
    s.add_detections(100, "rooms", "r100")  # 100 was skipped as stale: its pose is looked up
    assert events(h, "fuse") == [("fuse", "o100", "r100")]
    h.now = 1.0
    s.housekeeping()  # the newest maps again, with the fused detections (no latency figure)
    assert events(h, "publish")[-1] == ("publish", "h200", None)


def test_detections_whose_frame_is_gone_or_pushed_out_are_unmatched() -> None:
    s, h = make(lockstep=False)
    h.poses[100] = pose(0.0)
    s.add_depth(100, frame(100))
    s.housekeeping()
    s.add_detections(50, "objects", "o50")
    s.add_detections(50, "rooms", "r50")  # no depth frame 50 was ever received
    assert h.log.count(("drop", "detections_unmatched")) == 1 and not events(h, "fuse")
    for k in range(DETECTIONS_KEPT + 1):  # single arrays of future stamps fill the buffer
        s.add_detections(1000 + k, "objects", "o")
    assert h.log.count(("drop", "detections_unmatched")) == 2


def test_depth_frames_kept_are_bounded_and_clear_forgets_them() -> None:
    s, h = make(lockstep=True)  # no pose: every frame waits
    for k in range(DEPTH_FRAMES_KEPT + 5):
        s.add_depth(100 + k, frame(100 + k))
    # The pending frame follows the oldest one kept.
    assert len(s.depths) == DEPTH_FRAMES_KEPT and s.pending == 105
    h.poses = {k: pose(0.0) for k in range(100, 140)}
    s.pose_arrived()  # 100 .. 104 are gone: the oldest kept is mapped
    assert events(h, "map") == [("map", 105)]
    s.clear(keep_inputs=True)
    assert s.mapped == -1 and s.waiting is None and len(s.depths) == DEPTH_FRAMES_KEPT
    s.clear()
    assert s.pending is None and not len(s.depths) and not len(s.frame_poses)


def test_nothing_is_mapped_before_camera_info() -> None:
    s, h = make(lockstep=True)
    s.ready = False
    h.poses[100] = pose(0.0)
    s.add_depth(100, frame(100))
    assert not events(h, "map")
    s.ready = True
    s.pose_arrived()
    assert events(h, "map") == [("map", 100)]
