"""Where the robot and the camera were when a depth frame was taken (mapping_node's side of
``pose_source``, docs/frames.md).

With TF (``pose_source`` tf, or auto once TF has come): the camera pose is tf2's
``map_frame -> camera frame`` and the robot pose ``map_frame -> robot_frame``, both at the
frame's stamp. Without it: the odometry pose at the stamp (:func:`esc.sync.pose_at`, from the
buffered ``/odom`` messages) with the ``camera_*`` mount parameters
(:func:`esc.mapping.mapper.camera_pose`). What happens when a lookup finds nothing is the
shared rule :class:`esc.pose_source.PoseSource`.

Reasons a frame finds no pose (:data:`NO_POSE`, each a drop counter on ``/esc/status``):
tf2's (``late``, ``too_old``, ``unconnected``, ``bad``, ``tf_jump``, ``no_frame``) and the
odometry buffer's, prefixed ``odom_`` (``odom_too_old``, ``odom_gap``), which are counted as
``no_pose``.
"""

from __future__ import annotations

import time
from typing import Any

from esc.frames import pose2d
from esc.mapping.config import MappingConfig
from esc.mapping.mapper import camera_pose
from esc.mapping.schedule import Located
from esc.pose_source import PoseSource
from esc.ros.tf import TfInput, say_source
from esc.sync import Pose2D, StampBuffer, pose_at

# Why a depth frame found no pose in TF: the drop counter's word and the status line's words.
NO_POSE = {
    "late": ("tf_late", "its transform did not arrive within tf_timeout_s"),
    "too_old": ("tf_too_old", "its transform is no longer in the tf2 cache"),
    "unconnected": ("tf_unconnected", "no transform between the frames"),
    "bad": ("tf_bad", "tf2 refused the lookup"),
    "tf_jump": ("tf_jump", "its stamp lies inside a jump of the transform"),
    "no_frame": ("no_frame_id", "the image has no frame_id and camera_frame is empty"),
}
ODOM_PREFIX = "odom_"  # a reason of the odometry buffer (esc.sync.PoseLookup), not of tf2
ERRORS = ("unconnected", "no_frame")  # reasons said as errors (a configuration to fix)


class CameraLocator:
    """The camera pose of each depth frame, for :class:`esc.mapping.schedule.FrameSchedule`.

    :param config: mapping_node's settings (frames, timeouts, the ``camera_*`` mount).
    :param tf: the node's tf2 input, None when it reads no TF.
    :param source: the node's pose-source rule.
    :param status: the node's :class:`esc.ros.status.StatusReporter`.
    :param poses: the odometry poses by stamp (ns), in ``map_frame``.
    """

    def __init__(self, config: MappingConfig, tf: TfInput | None, source: PoseSource,
                 status: Any, poses: StampBuffer[Pose2D]) -> None:
        self.config, self.tf, self.source = config, tf, source
        self.status, self.poses = status, poses

    def _tf_pose(self, stamp_ns: int, camera_frame: str) -> Located:
        """Robot pose and camera pose of a frame from tf2: (pose, reason, detail)."""
        assert self.tf is not None
        c = self.config
        jump = self.tf.jump_around(stamp_ns)
        if jump is not None:
            return None, "tf_jump", (f"{jump.parent} -> {jump.child} moved "
                                     f"{jump.distance_m:.2f} m between two messages")
        cam = self.tf.lookup(c.map_frame, camera_frame, stamp_ns)
        if cam.matrix is None:
            return None, cam.reason, cam.detail
        base = self.tf.lookup(c.map_frame, c.robot_frame, stamp_ns)
        if base.matrix is None:
            return None, base.reason, base.detail
        return (pose2d(base.matrix), cam.matrix), "ok", ""

    def locate(self, stamp_ns: int, camera_frame: str, arrived_s: float) -> Located:
        """Where the robot and the camera were at a depth frame's stamp (ns): (pose, reason,
        detail); reason ``wait`` while its transform or odometry may still come, ``late``
        when its transform did not come in time; ``arrived_s``: when the frame came in
        (monotonic s)."""
        c = self.config
        if self.tf is not None and self.source.uses_tf:
            if not camera_frame:
                return None, "no_frame", ""
            found, why, detail = self._tf_pose(stamp_ns, camera_frame)
            if found is not None:
                say_source(self.status, self.source, "tf",
                           f"camera pose from TF: {c.map_frame} -> {camera_frame}")
                return found, "ok", ""
            verdict = self.source.after_miss(why, time.monotonic() - arrived_s)
            if verdict in ("wait", "late"):
                return None, verdict, detail
            if verdict == "drop":
                return None, why, detail
            say_source(self.status, self.source, "odom", f"no TF on /tf or /tf_static within "
                       f"{c.tf_timeout_s:g} s: the camera pose comes from /odom and the "
                       "camera_* parameters", warn=True)
        found_odom = pose_at(self.poses, stamp_ns, round(c.sync_tolerance_s * 1e9),
                             round(c.pose_gap_s * 1e9))
        if found_odom.pose is None:
            reason = found_odom.reason
            return None, reason if reason == "wait" else ODOM_PREFIX + reason, ""
        return (found_odom.pose, camera_pose(c, found_odom.pose)), "ok", ""

    def no_pose(self, why: str, detail: str, camera_frame: str) -> None:
        """Count a depth frame dropped for want of a pose; say why once per kind."""
        if why in NO_POSE:
            word, text = NO_POSE[why]
            self.status.stats.drop(word)
            line = (f"dropping depth frames: {text} ({self.config.map_frame} -> "
                    f"{camera_frame or '?'}{'; ' + detail if detail else ''}); mapping resumes "
                    "when TF does")
            say_source(self.status, self.source, word, line, error=why in ERRORS, warn=True)
        else:  # the odometry buffer: too old, or a gap
            self.status.stats.drop("no_pose")
            what = why.removeprefix(ODOM_PREFIX).replace("_", " ")
            self.status.warn(f"dropped a depth frame: no odometry around its stamp ({what})")
