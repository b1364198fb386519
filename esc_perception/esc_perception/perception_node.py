"""perception_node: grounds the object and room prompts in every RGB frame.

Subscribes ``/camera/color/image_raw`` and ``/esc/goal``; publishes
``/esc/detections/objects`` and ``/esc/detections/rooms`` (one array per frame, stamped with
the frame's stamp).

Detector backends are not built yet: the node publishes empty arrays with the prompt phrases
and reports this on ``/esc/status``.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import String

from esc.perception.config import PerceptionConfig
from esc.perception.prompts import with_goal
from esc.ros import convert
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces.msg import Detection2DArray


class PerceptionNode(Node):
    """Prompt-based grounding of objects and rooms."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("perception_node", **kwargs)
        self.config = declare_config(self, PerceptionConfig)
        self.status = StatusReporter(self)
        self.object_phrases = with_goal(self.config.object_prompt, "")
        self._pub_obj = self.create_publisher(Detection2DArray, "/esc/detections/objects",
                                              pub_qos("/esc/detections/objects"))
        self._pub_room = self.create_publisher(Detection2DArray, "/esc/detections/rooms",
                                               pub_qos("/esc/detections/rooms"))
        self.create_subscription(Image, "/camera/color/image_raw", self._on_image,
                                 sub_qos("/camera/color/image_raw"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        self.status.warn(f"detector backend {self.config.backend!r} is not implemented yet: "
                         "publishing empty detections", phase="idle")

    def _on_goal(self, msg: String) -> None:
        self.object_phrases = with_goal(self.config.object_prompt, msg.data)
        self.status.ok(f"goal {msg.data!r}: {len(self.object_phrases)} object phrases")

    def _on_image(self, msg: Image) -> None:
        try:
            convert.image_to_array(msg, expected=("rgb8", "bgr8"))
        except convert.ConversionError as exc:
            self.status.error(f"dropped a colour frame: {exc}")
            return
        for pub, phrases in ((self._pub_obj, self.object_phrases),
                             (self._pub_room, self.config.room_prompt)):
            out = Detection2DArray()
            out.header = msg.header
            out.phrases = list(phrases)
            out.backend = self.config.backend
            out.model = self.config.model
            pub.publish(out)


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_perception perception_node``."""
    return run(PerceptionNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
