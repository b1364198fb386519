"""Which depth frame mapping_node maps next, when detections are fused and when maps go out
(ROS-free).

Stamps are integer nanoseconds (the header stamps of the messages); times are monotonic
wall-clock seconds (:func:`time.monotonic`, or the ``clock`` given), so the timeouts run
while a lockstep clock stands still.

* **Live** (``lockstep`` false): only the newest depth frame is mapped; a newer frame that
  comes before an older one was mapped replaces it (the older one counts as ``stale``). Maps
  changed since the last publication go out at most every ``publish_period_s``
  (:meth:`FrameSchedule.housekeeping`).
* **Lockstep**: every frame is mapped, oldest first; a mapped frame's maps wait for its
  detections and go out once they are fused, or after ``detection_timeout_s`` without them
  (``detections_late``); the next frame is mapped after that publication.
* **Detections** (an ``objects`` and a ``rooms`` array of one stamp) are fused with the depth
  frame and camera pose of the same stamp, once that frame is mapped (or was skipped as
  stale: its pose is then looked up for them). Arrays whose frame is gone, or that are
  pushed out of the buffer, count as ``detections_unmatched``.

What is node-specific (the pose lookup, the map update, the fusion, the publication, the
status lines) comes in through :class:`ScheduleHooks`; mapping_node implements them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from esc.frames import Matrix
from esc.sync import Pose2D, StampBuffer

DEPTH_FRAMES_KEPT = 30  # depth frames kept for detections that come after them (3 s at 10 Hz)
DETECTIONS_KEPT = 30  # detection arrays kept while their depth frame or pose is on its way
DETECTION_KINDS = ("objects", "rooms")  # the two arrays fused together
FramePose = tuple[Pose2D, Matrix]  # robot (x, y, yaw) and map_T_camera of one depth frame
# A pose lookup: (pose, reason, detail); reason "ok", "wait" (ask again later) or why not.
Located = tuple[FramePose | None, str, str]


@dataclass(frozen=True)
class DepthFrame:
    """One received depth frame.

    :param depth: (H, W) metres, NaN where there is no reading.
    :param header_stamp: the message's stamp, handed back to :meth:`ScheduleHooks.publish`.
    :param arrived_s: when it came in (monotonic s).
    :param camera_frame: the optical frame its pose is looked up for.
    """

    depth: npt.NDArray[np.float32]
    header_stamp: Any
    arrived_s: float
    camera_frame: str


class ScheduleHooks(Protocol):
    """What :class:`FrameSchedule` asks of the node."""

    def locate(self, stamp_ns: int, camera_frame: str, arrived_s: float) -> Located:
        """The frame's pose; reason ``wait`` while it may still come."""

    def map_frame(self, stamp_ns: int, frame: DepthFrame, found: FramePose) -> bool:
        """Map the frame at this pose; False when it was refused."""

    def no_pose(self, why: str, detail: str, camera_frame: str) -> None:
        """A frame given up for want of a pose (``why``: the lookup's reason)."""

    def fuse(self, objects: Any, rooms: Any, frame: DepthFrame, found: FramePose) -> None:
        """Fuse the two detection arrays of the frame."""

    def publish(self, header_stamp: Any, pose: Pose2D, arrived_s: float | None) -> float:
        """Publish the maps as of that frame; return when (monotonic s). ``arrived_s`` None:
        a republication for detections."""

    def drop(self, reason: str) -> None:
        """Count an input dropped for ``reason``."""

    def warn(self, line: str) -> None:
        """Say ``line`` as a warning."""


class FrameSchedule:
    """The mapping node's frame scheduling.

    :param lockstep: every frame in order (True) or the newest (False).
    :param detection_timeout_s: lockstep: how long a mapped frame's maps wait for its
        detections.
    :param publish_period_s: live: least time between two publications.
    :param hooks: the node's side.
    :param clock: monotonic seconds.
    """

    def __init__(self, lockstep: bool, detection_timeout_s: float, publish_period_s: float,
                 hooks: ScheduleHooks, clock: Callable[[], float] = time.monotonic) -> None:
        self.lockstep = lockstep
        self.detection_timeout_s = detection_timeout_s
        self.publish_period_s = publish_period_s
        self.hooks = hooks
        self.clock = clock
        self.ready = False  # the camera intrinsics are known: frames can be mapped
        self.depths: StampBuffer[DepthFrame] = StampBuffer(DEPTH_FRAMES_KEPT)
        self.frame_poses: StampBuffer[FramePose] = StampBuffer(DEPTH_FRAMES_KEPT)
        self.dets: StampBuffer[dict[str, Any]] = StampBuffer(DETECTIONS_KEPT)
        self.pending: int | None = None  # the next depth frame to map
        self.mapped = -1  # stamp of the newest mapped frame
        # Lockstep: the mapped frame whose maps wait for its detections (stamp, since).
        self.waiting: tuple[int, float] | None = None
        # Live: maps changed since the last publication: (stamp, pose, arrival or None).
        self.dirty: tuple[Any, Pose2D, float | None] | None = None
        self.last_publish = -math.inf

    def clear(self, keep_inputs: bool = False) -> None:
        """The maps were cleared: nothing is mapped or waiting; unless ``keep_inputs``, the
        buffered frames and detections go too."""
        if not keep_inputs:
            self.depths.clear()
            self.dets.clear()
            self.frame_poses.clear()
            self.pending = None
        self.mapped = -1
        self.waiting = None
        self.dirty = None

    # -- inputs ----------------------------------------------------------------------------
    def add_depth(self, stamp_ns: int, frame: DepthFrame) -> None:
        """A depth frame came (a re-sent one is dropped as ``repeat``: mapped once). Lockstep
        maps it at once if it can; live leaves that to :meth:`housekeeping`, so frames that
        queued while the node was busy are all taken in first (cheaply), then the newest of
        them is mapped."""
        if stamp_ns <= self.mapped or stamp_ns in self.depths:
            self.hooks.drop("repeat")
            return
        self.depths.put(stamp_ns, frame)
        if self.lockstep:  # every frame, in order: the oldest one not mapped yet
            if self.pending is None or stamp_ns < self.pending:
                self.pending = stamp_ns
            self.integrate_pending()
            return
        if self.pending is not None and self.pending < stamp_ns:
            self.hooks.drop("stale")  # the older frame was never mapped
        if self.pending is None or self.pending < stamp_ns:
            self.pending = stamp_ns

    def add_detections(self, stamp_ns: int, kind: str, msg: Any) -> None:
        """A detection array of ``kind`` (``objects`` or ``rooms``) came."""
        got = self.dets.get(stamp_ns) or {}
        got[kind] = msg
        if self.dets.put(stamp_ns, got) is not None:
            self.hooks.drop("detections_unmatched")
        self.fuse_ready()

    def pose_arrived(self) -> None:
        """Odometry came: lockstep maps a frame that waited for it; detections whose frame
        was skipped as stale may now find its pose."""
        if self.lockstep:  # live: the housekeeping timer maps the newest frame
            self.integrate_pending()
        self.fuse_ready()

    # -- mapping ---------------------------------------------------------------------------
    def integrate_pending(self) -> None:
        """Map the pending depth frame once its pose is known (live: the newest; lockstep:
        the oldest not mapped yet, then the next)."""
        if self.pending is None or not self.ready:
            return
        if self.lockstep and self.waiting is not None:
            return  # the previous frame's maps are still waiting for its detections
        stamp_ns = self.pending
        frame = self.depths.get(stamp_ns)
        if frame is None:
            self.pending = self._next_pending(stamp_ns)
            return
        found, why, detail = self.hooks.locate(stamp_ns, frame.camera_frame, frame.arrived_s)
        if found is None:
            if why == "wait":
                return  # its transform or odometry is on its way
            self.pending = self._next_pending(stamp_ns)
            self.hooks.no_pose(why, detail, frame.camera_frame)
            return
        self.pending = self._next_pending(stamp_ns)
        if not self.hooks.map_frame(stamp_ns, frame, found):
            return
        self.mapped = stamp_ns
        self.frame_poses.put(stamp_ns, found)
        if self.lockstep:
            self.waiting = (stamp_ns, self.clock())
        else:
            self.dirty = (frame.header_stamp, found[0], frame.arrived_s)
        self.fuse_ready()

    def _next_pending(self, done_ns: int) -> int | None:
        """Lockstep: the oldest received frame after ``done_ns`` (None live: only the newest
        frame is ever mapped, and a newer one replaces it when it comes)."""
        if not self.lockstep:
            return None
        return min((s for s in self.depths.stamps() if s > done_ns), default=None)

    def fuse_ready(self) -> None:
        """Fuse every pair of detection arrays whose depth frame is mapped or skipped as
        stale, with that frame's depth and pose. Lockstep: the waiting frame's maps go out
        once its pair is in; live: the next publication shows them."""
        if not self.ready:
            return
        for stamp_ns, got in self.dets.items():
            if len(got) < len(DETECTION_KINDS) or stamp_ns > self.mapped:
                continue  # its partner array or its frame is still on its way
            frame = self.depths.get(stamp_ns)
            found = self.frame_poses.get(stamp_ns)
            if found is None and frame is not None:  # a frame skipped as stale: no waiting
                found, _, _ = self.hooks.locate(stamp_ns, frame.camera_frame, -math.inf)
            self.dets.pop(stamp_ns)
            if frame is None or found is None:
                self.hooks.drop("detections_unmatched")
                continue
            self.hooks.fuse(got["objects"], got["rooms"], frame, found)
            if self.lockstep:
                if self.waiting is not None and self.waiting[0] == stamp_ns:
                    self._publish_waiting()
            elif self.dirty is None:  # the newest maps are out: publish them again with these
                last = self.depths.get(self.mapped)
                mapped = self.frame_poses.get(self.mapped)
                if last is not None and mapped is not None:
                    self.dirty = (last.header_stamp, mapped[0], None)

    def _publish_waiting(self) -> None:
        assert self.waiting is not None
        stamp_ns, _ = self.waiting
        self.waiting = None
        frame = self.depths.get(stamp_ns)
        found = self.frame_poses.get(stamp_ns)
        if frame is not None and found is not None:
            self.last_publish = self.hooks.publish(frame.header_stamp, found[0],
                                                   frame.arrived_s)
        self.integrate_pending()

    def housekeeping(self) -> None:
        """The node's steady timer. Maps a frame that may have waited out its TF timeout;
        live: publishes what changed once ``publish_period_s`` has passed; lockstep:
        publishes a frame whose detections did not come in time (perception down or slow)."""
        now = self.clock()
        self.integrate_pending()
        if self.lockstep:
            if self.waiting is not None and now - self.waiting[1] > self.detection_timeout_s:
                self.hooks.drop("detections_late")
                self.hooks.warn(f"published a map without detections: none within "
                                f"{self.detection_timeout_s:g} s (is perception_node "
                                "running?)")
                self._publish_waiting()
            return
        if self.dirty is not None and now - self.last_publish >= self.publish_period_s:
            stamp, pose, arrived = self.dirty
            self.dirty = None
            self.last_publish = self.hooks.publish(stamp, pose, arrived)
