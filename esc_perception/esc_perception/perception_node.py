"""perception_node: grounds the object and room prompts in every RGB frame (section 3.1).

Subscribes ``/camera/color/image_raw`` and ``/esc/goal``; with the ``sim`` backend also the
simulator's semantic sensor (``/sim/semantic/instances``, ``/sim/semantic/instance_table``)
and ``/camera/depth/image_raw``, joined to the colour frame by stamp. Publishes
``/esc/detections/objects`` and ``/esc/detections/rooms``: one array per processed frame,
stamped with the frame's stamp, holding the detections at or above ``threshold``. A goal that
is not in the object prompt is added to it (open vocabulary).

Live: the node always grounds the **newest** complete frame and drops older ones (counted as
``stale`` on ``/esc/status``), so its latency stays bounded whatever the camera rate; in
lockstep there is one frame at a time and each is grounded once (a re-sent frame is a
``repeat``). Colour stamps that go backwards (a new episode, a bag loop) restart the join.

A backend that cannot load (a missing model folder) or fails on a frame is reported on
``/esc/status`` and the log; the node stays up and publishes nothing for that frame.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from sensor_msgs.msg import Image
from std_msgs.msg import String

from esc.goals import GoalState
from esc.perception.config import PerceptionConfig
from esc.perception.detection import (
    Detector,
    DetectorError,
    SemanticFrame,
    detect_frame,
    make_detector,
    needs_semantics,
)
from esc.perception.prompts import with_goal
from esc.ros import convert
from esc.ros.lifecycle import ManagedNode
from esc.ros.msgtypes import detection_classes
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc.sync import CLOCK_BACK_TOLERANCE_NS, ClockWatch, StampBuffer, StampJoin
from esc_interfaces import msg as esc_msg

FRAMES_KEPT = 4  # colour/depth/semantic frames kept per stream while their partners come
CAMERA_STALE_S = 2.0  # the colour stream is reported stale after this long without a frame


class PerceptionNode(ManagedNode):
    """Prompt-based grounding of objects and rooms. A lifecycle node (:mod:`esc.ros.lifecycle`)."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides). With
        ``autostart`` (the default) it configures and activates itself."""
        super().__init__("perception_node", **kwargs)

    def teardown(self) -> None:
        """Cleaned up: the model and the state go."""
        self.detector = None
        self.__dict__.pop("status", None)  # its publisher is gone: errors go to the log

    def setup(self) -> None:
        """Configure: parameters, the detector (its model loads here), publishers and
        subscriptions."""
        self.config = declare_config(self, PerceptionConfig)
        self.status = StatusReporter(self)
        self.goal = GoalState()
        self.object_phrases = with_goal(self.config.object_prompt, "")
        self.room_phrases = with_goal(self.config.room_prompt, "")
        detection2d_array = detection_classes()[0]
        self._pub_obj = self.create_publisher(
            detection2d_array, "/esc/detections/objects", pub_qos("/esc/detections/objects"))
        self._pub_room = self.create_publisher(
            detection2d_array, "/esc/detections/rooms", pub_qos("/esc/detections/rooms"))
        self._pub_info = self.create_publisher(esc_msg.DetectionInfo, "/esc/detections/info",
                                               pub_qos("/esc/detections/info"))
        self._info_sent: tuple[str, str] | None = None
        self.detector: Detector | None = None
        self.frames = 0
        # The backend's needs, from DETECTORS (sim: the simulator's semantic sensor).
        self.semantic = needs_semantics(self.config.backend)
        streams = ("rgb", "depth", "semantic") if self.semantic else ("rgb",)
        self._join = StampJoin(streams, FRAMES_KEPT, self.status.stats.drops)
        self._arrived: StampBuffer[float] = StampBuffer(FRAMES_KEPT * 2)  # first arrival
        self._stamps = ClockWatch(CLOCK_BACK_TOLERANCE_NS)
        self._last_rgb = -1.0  # monotonic time of the last colour frame
        self._table: tuple[dict[int, str], dict[int, str], dict[int, str]] | None = None
        self._house_seed = 0
        self.create_subscription(Image, "/camera/color/image_raw", self._on_image,
                                 sub_qos("/camera/color/image_raw"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        if self.semantic:
            self.create_subscription(Image, "/camera/depth/image_raw", self._on_depth,
                                     sub_qos("/camera/depth/image_raw"))
            self.create_subscription(Image, "/sim/semantic/instances", self._on_semantic,
                                     sub_qos("/sim/semantic/instances"))
            self.create_subscription(esc_msg.InstanceTable, "/sim/semantic/instance_table",
                                     self._on_table, sub_qos("/sim/semantic/instance_table"))
        self.status.start_stats(self._stale)
        t0 = time.monotonic()
        try:
            self.detector = make_detector(self.config)
        except DetectorError as exc:
            self.status.error(f"detector backend {self.config.backend!r} did not load: {exc}",
                              phase="failed")
            return
        self.status.ok(f"detector {self.detector.backend} ({self.detector.model}) loaded in "
                       f"{time.monotonic() - t0:.1f} s; threshold {self.config.threshold}",
                       phase="ready")

    def _publish_info(self, header: Any) -> None:
        """Latch what the detections mean (once per goal and camera frame)."""
        assert self.detector is not None
        self._pub_info.publish(convert.detection_info_msg(
            header.stamp, header.frame_id, self.goal.goal, list(self.object_phrases),
            list(self.room_phrases), self.detector.backend, self.detector.model,
            self.config.threshold))
        self._info_sent = (self.goal.goal, header.frame_id)

    def _stale(self) -> tuple[str, ...]:
        if self._last_rgb < 0 or time.monotonic() - self._last_rgb <= CAMERA_STALE_S:
            return ()
        return ("/camera/color/image_raw",)

    # -- inputs ------------------------------------------------------------------------------
    def _on_goal(self, msg: String) -> None:
        goal = self.status.offer_goal(self.goal, msg.data)
        if goal is None:
            return
        self.object_phrases = with_goal(self.config.object_prompt, goal)
        self._join.clear()  # the next frame (a lockstep re-send too) is grounded with it
        added = "" if goal in self.config.object_prompt else " (added to the prompt)"
        self.status.ok(f"goal {goal!r}{added}: {len(self.object_phrases)} object "
                       "phrases", phase="grounding")

    def _on_table(self, msg: Any) -> None:
        table = self.status.decode(convert.instance_table,
                                   msg, "ignored the instance table", drop=None)
        if table is None:
            return
        self._table = table
        self._house_seed = int(msg.house_seed)
        self._try()

    def _put(self, stream: str, msg: Image, value: np.ndarray) -> None:
        stamp = convert.time_to_ns(msg.header.stamp)
        if stream == "rgb":
            self._last_rgb = time.monotonic()
        epoch = self._stamps.observe(stream, stamp)
        if epoch == "old":  # a frame from before the clock went back
            self.status.stats.drop("old_epoch")
            return
        if epoch == "new_epoch":
            self._join.clear()
            self._arrived.clear()
            self.status.warn("camera stamps went backwards (a new episode or a bag played "
                             "in a loop): the frames before it are dropped")
        if not self._join.put(stream, stamp, (value, msg.header)):
            return
        if stamp not in self._arrived:
            self._arrived.put(stamp, time.monotonic())
        self._try()

    def _on_image(self, msg: Image) -> None:
        rgb = self.status.decode(lambda m: convert.image_to_array(m, expected=("rgb8", "bgr8")),
                                 msg, "dropped a colour frame", drop="bad_input")
        if rgb is None:
            return
        if msg.encoding == "bgr8":
            rgb = rgb[..., ::-1].copy()
        self._put("rgb", msg, rgb)

    def _on_depth(self, msg: Image) -> None:
        depth = self.status.decode(convert.depth_to_metres,
                                   msg, "dropped a depth frame", drop="bad_input")
        if depth is None:
            return
        self._put("depth", msg, depth)

    def _on_semantic(self, msg: Image) -> None:
        ids = self.status.decode(lambda m: convert.image_to_array(m, expected=("32SC1",)),
                                 msg, "dropped a semantic frame", drop="bad_input")
        if ids is None:
            return
        self._put("semantic", msg, ids)

    # -- detection ---------------------------------------------------------------------------
    def _try(self) -> None:
        """Detect in the newest frame whose streams are all here (older ones are stale)."""
        if self.detector is None:
            return
        if self.semantic and self._table is None:
            return
        stamp = self._join.newest_complete(after=self._join.last_taken)
        if stamp is None:
            return
        parts = self._join.take(stamp)
        rgb, header = parts["rgb"]  # type: ignore[misc]
        semantics = None
        if self.semantic:
            assert self._table is not None
            cats, types, rooms = self._table
            semantics = SemanticFrame(parts["semantic"][0], parts["depth"][0],  # type: ignore[index]
                                      cats, types, rooms, self._house_seed, stamp)
        try:
            objects, rooms_ = detect_frame(self.detector, rgb, self.object_phrases,
                                           self.room_phrases, semantics, self.config.threshold)
        except DetectorError as exc:
            self.status.stats.drop("detector_failed")
            self.status.error(f"detection failed on a frame: {exc}")
            return
        except Exception as exc:
            self.status.stats.drop("detector_failed")
            self.status.error(f"detector raised {type(exc).__name__}: {exc}")
            return
        if self._info_sent != (self.goal.goal, header.frame_id):
            self._publish_info(header)
        self._pub_obj.publish(convert.detections_msg(objects, header))
        self._pub_room.publish(convert.detections_msg(rooms_, header))
        arrived = self._arrived.pop(stamp)
        self.status.stats.done(None if arrived is None else time.monotonic() - arrived)
        self.frames += 1
        if self.frames == 1:
            self.status.ok(f"first frame: {len(objects)} objects, {len(rooms_)} rooms",
                           phase="grounding")


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_perception perception_node``."""
    return run(PerceptionNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
