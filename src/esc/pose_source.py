"""Where a node's poses come from: TF, odometry, or TF with a fallback to odometry (ROS-free).

The ``pose_source`` parameter of mapping_node and planner_node (docs/frames.md):

* ``tf``: tf2 only. A lookup that finds nothing waits at most ``wait_s`` (wall time) for its
  transform, then the input is given up (mapping drops the frame as ``tf_late``; the planner,
  which cannot wait, holds still).
* ``odom``: the odometry (and, for mapping, the ``camera_*`` parameters); no TF is read.
* ``auto`` (the default): tf, or odometry **while no TF has arrived at all**: a lookup that
  finds no transform on ``/tf`` or ``/tf_static`` yet waits ``wait_s``, then the node falls
  back to odometry until the next TF message comes (it wins again from then on).

The rule is one class, :class:`PoseSource`, used by both nodes; the rclpy side (the tf2
buffer, the lookups) is :mod:`esc.ros.tf`. Lookup reasons are those of
:class:`esc.ros.tf.Lookup`: ``wait``, ``too_old``, ``no_tf``, ``unconnected``, ``bad``.

>>> s = PoseSource("auto", have_tf2=True, wait_s=0.5)
>>> s.uses_tf, s.after_miss("no_tf", waited_s=0.1), s.after_miss("no_tf", waited_s=0.6)
(True, 'wait', 'odom')
>>> s.uses_tf
False
>>> s.tf_arrived(); s.uses_tf
True
"""

from __future__ import annotations

POSE_SOURCES = ("auto", "tf", "odom")


class PoseSource:
    """The pose-source rule of one node.

    :param setting: ``auto``, ``tf`` or ``odom`` (the ``pose_source`` parameter).
    :param have_tf2: whether tf2 is installed (:data:`esc.ros.tf.HAVE_TF2`).
    :param wait_s: how long (s) a lookup that found nothing may keep waiting for TF
        (mapping: ``tf_timeout_s``; the planner decides on each odometry message: 0).
    :raises ValueError: for an unknown setting, or ``tf`` without tf2.
    """

    def __init__(self, setting: str, have_tf2: bool, wait_s: float) -> None:
        if setting not in POSE_SOURCES:
            raise ValueError(f"pose_source must be one of {', '.join(POSE_SOURCES)}, "
                             f"got {setting!r}")
        if setting == "tf" and not have_tf2:
            raise ValueError("pose_source tf: tf2_ros is not installed")
        self.setting = setting
        self.wait_s = wait_s
        # Whether the node reads TF at all (it then keeps a tf2 buffer and listener).
        self.reads_tf = setting != "odom" and have_tf2
        # auto: no TF came within wait_s, odometry is used until the next TF message.
        self.tf_absent = False
        self._said = ""  # the state of the last pose-source line a node gave

    @property
    def uses_tf(self) -> bool:
        """Whether the next pose is looked up in TF (False: taken from odometry)."""
        return self.reads_tf and not self.tf_absent

    def tf_arrived(self) -> None:
        """A ``/tf`` or ``/tf_static`` message was taken in: TF wins from the next pose."""
        self.tf_absent = False

    def after_miss(self, reason: str, waited_s: float) -> str:
        """What to do with an input whose TF lookup failed for ``reason``, ``waited_s``
        seconds after it arrived: ``wait`` (ask again later), ``late`` (its transform did not
        come within ``wait_s``: give it up), ``odom`` (auto, no TF at all: use odometry from
        now on) or ``drop`` (a lookup error that waiting does not cure)."""
        if reason == "no_tf" and self.setting == "auto":
            if waited_s < self.wait_s:
                return "wait"
            self.tf_absent = True
            return "odom"
        if reason in ("wait", "no_tf"):
            return "wait" if waited_s < self.wait_s else "late"
        return "drop"

    def changed(self, state: str) -> bool:
        """True when ``state`` (a word for where poses come from, or why they do not) differs
        from the last one given here: a node says one status line per change."""
        if state == self._said:
            return False
        self._said = state
        return True
