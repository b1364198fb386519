"""perception_node: grounds the object and room prompts in every RGB frame (section 3.1).

Subscribes ``/camera/color/image_raw`` and ``/esc/goal``; with the ``sim`` backend also the
simulator's semantic sensor (``/sim/semantic/instances``, ``/sim/semantic/instance_table``)
and ``/camera/depth/image_raw``, matched to the colour frame by stamp. Publishes
``/esc/detections/objects`` and ``/esc/detections/rooms``: one array per frame, stamped with
the frame's stamp, holding the detections at or above ``threshold``. A goal that is not in the
object prompt is added to it (open vocabulary).

A backend that cannot load (a missing model folder) or fails on a frame is reported on
``/esc/status`` and the log; the node stays up and publishes nothing for that frame.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Header, String

from esc.perception.config import PerceptionConfig
from esc.perception.detection import Detector, DetectorError, SemanticFrame
from esc.perception.prompts import normalise_phrase, with_goal
from esc.ros import convert
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces.msg import Detection2DArray, InstanceTable

FRAMES_KEPT = 8  # colour/depth/semantic frames kept while waiting for their partners


def make_detector(config: PerceptionConfig) -> Detector:
    """The configured backend (loads its model; raises DetectorError)."""
    if config.backend == "sim":
        from esc.perception.sim_detector import SimDetector
        from esc.text import PhraseEmbedder, TextModelError

        try:
            return SimDetector(PhraseEmbedder(), config.noise(), config.depth_max_m)
        except TextModelError as exc:
            raise DetectorError(str(exc)) from exc
    if config.backend == "transformers":
        from esc.perception.hf import TransformersDetector

        if not config.model:
            raise DetectorError("backend transformers needs the model parameter: a local "
                                "folder or hub id (see docs/perception.md)")
        return TransformersDetector(config.model, device=config.device,
                                    local_files_only=config.local_files_only)
    raise DetectorError(f"unknown detector backend {config.backend!r}")


class PerceptionNode(Node):
    """Prompt-based grounding of objects and rooms."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("perception_node", **kwargs)
        self.config = declare_config(self, PerceptionConfig)
        self.status = StatusReporter(self)
        self.object_phrases = with_goal(self.config.object_prompt, "")
        self.room_phrases = with_goal(self.config.room_prompt, "")
        self._pub_obj = self.create_publisher(
            Detection2DArray, "/esc/detections/objects", pub_qos("/esc/detections/objects"))
        self._pub_room = self.create_publisher(
            Detection2DArray, "/esc/detections/rooms", pub_qos("/esc/detections/rooms"))
        self.detector: Detector | None = None
        self.frames = 0
        self._rgb: OrderedDict[int, tuple[np.ndarray, Header]] = OrderedDict()
        self._depth: OrderedDict[int, np.ndarray] = OrderedDict()
        self._sem: OrderedDict[int, np.ndarray] = OrderedDict()
        self._done: OrderedDict[int, bool] = OrderedDict()  # stamps detected already
        self._table: tuple[dict[int, str], dict[int, str], dict[int, str]] | None = None
        self._house_seed = 0
        self.create_subscription(Image, "/camera/color/image_raw", self._on_image,
                                 sub_qos("/camera/color/image_raw"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        if self.config.backend == "sim":
            self.create_subscription(Image, "/camera/depth/image_raw", self._on_depth,
                                     sub_qos("/camera/depth/image_raw"))
            self.create_subscription(Image, "/sim/semantic/instances", self._on_semantic,
                                     sub_qos("/sim/semantic/instances"))
            self.create_subscription(InstanceTable, "/sim/semantic/instance_table",
                                     self._on_table, sub_qos("/sim/semantic/instance_table"))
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

    # -- inputs ------------------------------------------------------------------------------
    def _on_goal(self, msg: String) -> None:
        goal = normalise_phrase(msg.data)
        if not goal or len(goal) > 100:
            self.status.error(f"ignored goal {msg.data[:40]!r}: empty or longer than 100 "
                              "characters")
            return
        self.object_phrases = with_goal(self.config.object_prompt, goal)
        for buf in (self._rgb, self._depth, self._sem, self._done):  # a new episode: stamps
            buf.clear()  # start again
        added = "" if goal in self.config.object_prompt else " (added to the prompt)"
        self.status.ok(f"goal {goal!r}{added}: {len(self.object_phrases)} object phrases",
                       phase="grounding")

    def _on_table(self, msg: InstanceTable) -> None:
        try:
            self._table = convert.instance_table(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored the instance table: {exc}")
            return
        self._house_seed = int(msg.house_seed)
        self._try_all()

    @staticmethod
    def _keep(buf: OrderedDict[int, Any], key: int, value: Any) -> None:
        buf[key] = value
        while len(buf) > FRAMES_KEPT:
            buf.popitem(last=False)

    def _on_image(self, msg: Image) -> None:
        try:
            rgb = convert.image_to_array(msg, expected=("rgb8", "bgr8"))
        except convert.ConversionError as exc:
            self.status.error(f"dropped a colour frame: {exc}")
            return
        if msg.encoding == "bgr8":
            rgb = rgb[..., ::-1].copy()
        stamp = convert.time_to_ns(msg.header.stamp)
        self._keep(self._rgb, stamp, (rgb, msg.header))
        self._try(stamp)

    def _on_depth(self, msg: Image) -> None:
        try:
            depth = convert.image_to_array(msg, expected=("32FC1",))
        except convert.ConversionError as exc:
            self.status.error(f"dropped a depth frame: {exc}")
            return
        stamp = convert.time_to_ns(msg.header.stamp)
        self._keep(self._depth, stamp, depth)
        self._try(stamp)

    def _on_semantic(self, msg: Image) -> None:
        try:
            ids = convert.image_to_array(msg, expected=("32SC1",))
        except convert.ConversionError as exc:
            self.status.error(f"dropped a semantic frame: {exc}")
            return
        stamp = convert.time_to_ns(msg.header.stamp)
        self._keep(self._sem, stamp, ids)
        self._try(stamp)

    # -- detection ---------------------------------------------------------------------------
    def _try_all(self) -> None:
        for stamp in list(self._rgb):
            self._try(stamp)

    def _try(self, stamp: int) -> None:
        """Detect in frame ``stamp`` once everything the backend needs for it is here."""
        if self.detector is None or stamp not in self._rgb:
            return
        if stamp in self._done:  # a re-sent frame: its detections are out already
            for buf in (self._rgb, self._depth, self._sem):
                buf.pop(stamp, None)
            return
        rgb, header = self._rgb[stamp]
        semantics = None
        if self.config.backend == "sim":
            if stamp not in self._depth or stamp not in self._sem or self._table is None:
                return
            cats, types, rooms = self._table
            semantics = SemanticFrame(self._sem.pop(stamp), self._depth.pop(stamp), cats,
                                      types, rooms, self._house_seed, stamp)
        del self._rgb[stamp]
        self._keep(self._done, stamp, True)
        try:
            objects = self.detector.detect(rgb, self.object_phrases, semantics, kind="object")
            rooms_ = self.detector.detect(rgb, self.room_phrases, semantics, kind="room")
        except DetectorError as exc:
            self.status.error(f"detection failed on a frame: {exc}")
            return
        except Exception as exc:
            self.status.error(f"detector raised {type(exc).__name__}: {exc}")
            return
        th = self.config.threshold
        for pub, dets, phrases in ((self._pub_obj, objects, self.object_phrases),
                                   (self._pub_room, rooms_, self.room_phrases)):
            kept = sorted((d for d in dets if d.score >= th), key=lambda d: -d.score)
            pub.publish(convert.detections_msg(kept, header, list(phrases),
                                               self.detector.backend, self.detector.model))
        self.frames += 1
        if self.frames == 1:
            self.status.ok(f"first frame: {sum(d.score >= th for d in objects)} objects, "
                           f"{sum(d.score >= th for d in rooms_)} rooms", phase="grounding")


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_perception perception_node``."""
    return run(PerceptionNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
