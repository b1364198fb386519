"""mapping_node: navigation map, semantic map and frontiers from depth, pose and detections.

Subscribes ``/camera/depth/image_raw``, ``/camera/camera_info``, ``/odom`` and the detection
topics; publishes ``/esc/map``, ``/esc/semantic_map``, ``/esc/frontiers`` and
``/esc/frontiers/markers``, each stamped with the depth frame it includes last.

Depth projection is not built yet: the published grid stays all unknown (-1) and carries no
frontiers; the node reports this on ``/esc/status``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

from esc.mapping.config import MappingConfig
from esc.ros import convert
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces.msg import Detection2DArray, FrontierArray, SemanticMap


class MappingNode(Node):
    """Maps of the explored house."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("mapping_node", **kwargs)
        self.config = declare_config(self, MappingConfig)
        self.status = StatusReporter(self)
        n = self.config.cells
        self.grid = np.full((n, n), -1, dtype=np.int8)
        self.intrinsics = None
        self.pose: tuple[float, float, float] | None = None
        self._pub_map = self.create_publisher(OccupancyGrid, "/esc/map", pub_qos("/esc/map"))
        self._pub_sem = self.create_publisher(SemanticMap, "/esc/semantic_map",
                                              pub_qos("/esc/semantic_map"))
        self._pub_front = self.create_publisher(FrontierArray, "/esc/frontiers",
                                                pub_qos("/esc/frontiers"))
        self._pub_markers = self.create_publisher(MarkerArray, "/esc/frontiers/markers",
                                                  pub_qos("/esc/frontiers/markers"))
        self.create_subscription(Image, "/camera/depth/image_raw", self._on_depth,
                                 sub_qos("/camera/depth/image_raw"))
        self.create_subscription(CameraInfo, "/camera/camera_info", self._on_info,
                                 sub_qos("/camera/camera_info"))
        self.create_subscription(Odometry, "/odom", self._on_odom, sub_qos("/odom"))
        for name in ("/esc/detections/objects", "/esc/detections/rooms"):
            self.create_subscription(Detection2DArray, name, self._on_detections, sub_qos(name))
        self.status.warn("depth projection is not implemented yet: the map stays unknown",
                         phase="idle")

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            self.intrinsics = convert.intrinsics_from_msg(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored camera_info: {exc}")

    def _on_odom(self, msg: Odometry) -> None:
        try:
            self.pose = convert.odometry_to_pose2d(msg)
        except convert.ConversionError as exc:
            self.status.error(f"ignored odometry: {exc}")

    def _on_detections(self, msg: Detection2DArray) -> None:
        pass  # fused into the semantic map once projection exists

    def _on_depth(self, msg: Image) -> None:
        try:
            convert.image_to_array(msg, expected=("32FC1", "16UC1"))
        except convert.ConversionError as exc:
            self.status.error(f"dropped a depth frame: {exc}")
            return
        stamp = msg.header.stamp
        c = self.config
        origin = (c.origin_x_m, c.origin_y_m)
        grid_msg = convert.grid_to_msg(self.grid, c.resolution_m, origin, stamp)
        self._pub_map.publish(grid_msg)
        sem = SemanticMap()
        sem.header = grid_msg.header
        sem.info = grid_msg.info
        sem.room_ids = bytes(self.grid.size)
        sem.room_confidence = bytes(self.grid.size)
        self._pub_sem.publish(sem)
        fronts = FrontierArray()
        fronts.header = grid_msg.header
        self._pub_front.publish(fronts)
        self._pub_markers.publish(MarkerArray())


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_mapping mapping_node``."""
    return run(MappingNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
