"""TF input of the nodes: a tf2 ``Buffer`` filled by a ``TransformListener``.

tf2 (``tf2_ros``, ``tf2_msgs``) has no PyPI wheel: it comes from a full ROS 2 install or is built
from ``../shared/vendor`` by ``scripts/setup.sh``. Without it the nodes run on ``/odom`` and the
camera parameters, and say so in one line (:data:`TF2_MISSING`).

On top of the plain listener, :class:`TfInput`

* restarts the buffer when the stamps of a frame go backwards by more than
  :data:`esc.sync.CLOCK_BACK_TOLERANCE_NS` (a new simulated episode, a bag played in a loop):
  tf2 would otherwise reject the new transforms as older than its 10 s cache;
* refuses transforms that are not finite or whose rotation is not a unit quaternion;
* notices a transform that **jumps** (a translation change larger than ``max_jump_m`` between
  two consecutive messages of one parent/child pair): :meth:`TfInput.jump_around` tells a node
  that a stamp lies inside the jump, where tf2 would interpolate a pose the robot never had;
* classifies every failed lookup (:class:`Lookup`): the transform is on its way (``wait``),
  older than the cache (``too_old``), no TF at all yet (``no_tf``), or the frames are not
  connected (``unconnected``, with the frames that are known).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rclpy.node import Node

from esc.frames import Matrix, planar_T, pose2d
from esc.pose_source import PoseSource
from esc.ros import convert
from esc.sync import CLOCK_BACK_TOLERANCE_NS, ClockWatch, Pose2D

try:  # tf2 is optional: vendor-built or from a full ROS 2 install
    import tf2_py
    from tf2_msgs.msg import TFMessage
    from tf2_ros.buffer import Buffer
    from tf2_ros.transform_listener import TransformListener
    HAVE_TF2 = True
except ImportError:  # pragma: no cover - depends on the install
    HAVE_TF2 = False
    TransformListener = object

TF2_MISSING = ("tf2_ros is not installed (no ROS 2 install and no ../shared/vendor build): "
               "the camera pose comes from /odom and the camera_* parameters")
JUMPS_KEPT = 8


@dataclass(frozen=True)
class Lookup:
    """A transform lookup: the 4x4 ``target_T_source`` or why there is none.

    :param reason: ``ok``, ``wait`` (newer data not here yet), ``too_old``, ``no_tf``,
        ``unconnected`` or ``bad`` (a transform tf2 refused).
    :param detail: one line for the status topic.
    """

    matrix: Matrix | None
    reason: str
    detail: str = ""


@dataclass(frozen=True)
class Jump:
    """A transform that moved more than the jump threshold between two messages."""

    parent: str
    child: str
    before_ns: int
    after_ns: int
    distance_m: float


class _Listener(TransformListener):  # type: ignore[misc,valid-type]
    """tf2_ros's listener, its callbacks routed through :meth:`TfInput._take`."""

    def __init__(self, owner: TfInput, buffer: Any, node: Node) -> None:
        self._owner = owner
        super().__init__(buffer, node)

    def unregister(self) -> None:
        """Destroy the subscriptions that exist. tf2_ros's ``__del__`` calls this, and its
        own version assumes ``__init__`` finished: a stop that shut the context down while
        the listener subscribed (``create_subscription`` raised) left it without ``tf_sub``,
        and its collection printed ``AttributeError: '_Listener' object has no attribute
        'tf_sub'`` at exit (esc bench stop, 1 of 50 ros2 launch SIGINT runs; issue 31)."""
        for name in ("tf_sub", "tf_static_sub"):
            sub = self.__dict__.pop(name, None)
            if sub is not None:
                self.node.destroy_subscription(sub)

    def callback(self, data: Any) -> None:
        self._owner._take(data, static=False)

    def static_callback(self, data: Any) -> None:
        self._owner._take(data, static=True)


class TfInput:
    """A tf2 buffer with a listener on ``/tf`` and ``/tf_static`` for one node.

    :param node: the node that subscribes (its executor runs the callbacks).
    :param max_jump_m: a translation change larger than this between two consecutive messages
        of one transform is a jump.
    :param on_update: called after each ``/tf`` or ``/tf_static`` message was taken in.
    :param on_error: called with a one-line reason for a refused transform.
    """

    def __init__(self, node: Node, max_jump_m: float,
                 on_update: Callable[[], None] | None = None,
                 on_error: Callable[[str], None] | None = None) -> None:
        if not HAVE_TF2:
            raise RuntimeError(TF2_MISSING)
        self.buffer = Buffer()
        self.max_jump_m = max_jump_m
        self.on_update = on_update
        self.on_error = on_error
        self.received = 0  # transforms taken in since start
        self.restarts = 0  # buffer restarts for stamps that went backwards
        self.jumps: list[Jump] = []
        self._last: dict[tuple[str, str], tuple[int, tuple[float, float, float]]] = {}
        self._epochs = ClockWatch(CLOCK_BACK_TOLERANCE_NS)
        self.listener = _Listener(self, self.buffer, node)

    # -- input -----------------------------------------------------------------------------
    def _take(self, data: Any, static: bool) -> None:
        for t in data.transforms:
            try:
                convert.transform_to_matrix(t)
            except convert.ConversionError as exc:
                if self.on_error is not None:
                    self.on_error(f"ignored a transform {t.header.frame_id} -> "
                                  f"{t.child_frame_id}: {exc}")
                continue
            stamp = convert.time_to_ns(t.header.stamp)
            if not static:
                epoch = self._epochs.observe(t.child_frame_id, stamp)
                if epoch == "old":
                    continue  # a late message from before the clock went back
                if epoch == "new_epoch":
                    self.clear()
                self._watch_jump(t, stamp)
            try:
                if static:
                    self.buffer.set_transform_static(t, "esc")
                else:
                    self.buffer.set_transform(t, "esc")
            except Exception as exc:  # tf2 raises its own exception types
                if self.on_error is not None:
                    self.on_error(f"tf2 refused a transform {t.header.frame_id} -> "
                                  f"{t.child_frame_id}: {exc}")
                continue
            self.received += 1
        if self.on_update is not None:
            self.on_update()

    def _watch_jump(self, t: Any, stamp: int) -> None:
        key = (t.header.frame_id, t.child_frame_id)
        v = t.transform.translation
        xyz = (float(v.x), float(v.y), float(v.z))
        last = self._last.get(key)
        if last is not None and stamp > last[0]:
            d = math.dist(xyz, last[1])
            if d > self.max_jump_m:
                self.jumps.append(Jump(key[0], key[1], last[0], stamp, d))
                del self.jumps[:-JUMPS_KEPT]
        if last is None or stamp >= last[0]:
            self._last[key] = (stamp, xyz)

    def clear(self) -> None:
        """Forget the dynamic transforms (static ones stay, as tf2 keeps them)."""
        self.buffer.clear()
        self._last.clear()
        self.jumps.clear()
        self.restarts += 1

    # -- queries ---------------------------------------------------------------------------
    def jump_around(self, stamp_ns: int) -> Jump | None:
        """The jump whose two messages enclose ``stamp_ns`` (strictly), if any: a pose
        interpolated there was never the robot's."""
        for j in reversed(self.jumps):
            if j.before_ns < stamp_ns < j.after_ns:
                return j
        return None

    def jump_since(self, stamp_ns: int) -> Jump | None:
        """The newest jump that happened after ``stamp_ns`` (its second message is newer)."""
        for j in reversed(self.jumps):
            if j.after_ns > stamp_ns:
                return j
        return None

    def lookup(self, target: str, source: str, stamp_ns: int | None) -> Lookup:
        """``target_T_source`` at ``stamp_ns`` (None: the newest common time)."""
        from rclpy.time import Time

        when = Time() if stamp_ns is None else Time(nanoseconds=stamp_ns)
        try:
            ts = self.buffer.lookup_transform_core(target, source, when)
        except tf2_py.ExtrapolationException as exc:
            try:
                newest = self.buffer.lookup_transform_core(target, source, Time())
            except tf2_py.TransformException:
                return Lookup(None, "wait", str(exc).splitlines()[0])
            have = convert.time_to_ns(newest.header.stamp)
            if stamp_ns is not None and have < stamp_ns:
                return Lookup(None, "wait", f"newest {target} -> {source} is "
                                            f"{(stamp_ns - have) / 1e9:.3f} s older")
            return Lookup(None, "too_old", f"{target} -> {source} at this stamp is no longer "
                                           "in the tf2 cache")
        except (tf2_py.LookupException, tf2_py.ConnectivityException) as exc:
            if not self.received:
                return Lookup(None, "no_tf", "no transform on /tf or /tf_static yet")
            frames = sorted(self.frames())
            return Lookup(None, "unconnected", f"no transform {target} -> {source} "
                          f"({str(exc).splitlines()[0]}); known frames: "
                          f"{', '.join(frames) or 'none'}")
        except tf2_py.TransformException as exc:
            return Lookup(None, "bad", str(exc).splitlines()[0])
        try:
            return Lookup(convert.transform_to_matrix(ts), "ok")
        except convert.ConversionError as exc:
            return Lookup(None, "bad", str(exc))

    def frames(self) -> set[str]:
        """Names of the frames the buffer knows."""
        out: set[str] = set()
        for line in self.buffer.all_frames_as_string().splitlines():
            words = line.rstrip(".").split()  # "Frame cam exists with parent base_link."
            if len(words) == 6 and words[0] == "Frame":
                out.update((words[1], words[5]))
        return out


def tf_input(node: Node, source: PoseSource, max_jump_m: float,
             on_update: Callable[[], None] | None = None,
             on_error: Callable[[str], None] | None = None) -> TfInput | None:
    """The node's :class:`TfInput` when ``source`` reads TF (None: poses from odometry). Each
    TF message taken in tells ``source`` (:meth:`PoseSource.tf_arrived`), then ``on_update``."""
    if not source.reads_tf:
        return None

    def update() -> None:
        source.tf_arrived()
        if on_update is not None:
            on_update()

    return TfInput(node, max_jump_m, update, on_error)


def say_source(status: Any, source: PoseSource, state: str, line: str, warn: bool = False,
               error: bool = False) -> None:
    """One status line (``status``: a :class:`esc.ros.status.StatusReporter`) per change of
    where poses come from, or why they do not (``state``)."""
    if source.changed(state):
        (status.error if error else status.warn if warn else status.ok)(line)


def odometry_in_map(tf: TfInput | None, source: PoseSource, status: Any, map_frame: str,
                    pose: Pose2D, odom_frame: str, stamp_ns: int) -> Pose2D | None:
    """An odometry pose (x m, y m, yaw rad in ``odom_frame``) in ``map_frame``: moved by
    tf2's ``map_frame -> odom_frame`` at ``stamp_ns`` (or the newest: it changes slowly), as
    it is without TF (``tf`` None, ``pose_source`` auto while no TF has come, or odom). None
    when there is no pose (said once on ``status`` through :func:`say_source`). A caller that
    cannot wait for TF (the planner, ``wait_s`` 0)."""
    if tf is None or odom_frame == map_frame:
        return pose
    if not odom_frame:
        say_source(status, source, "no_frame", "odometry without a frame_id: its pose is "
                   f"taken as {map_frame}", warn=True)
        return pose
    if not source.uses_tf:  # auto, and no TF has come since the fallback
        return pose
    look = tf.lookup(map_frame, odom_frame, stamp_ns)
    if look.matrix is None and look.reason in ("wait", "too_old"):
        look = tf.lookup(map_frame, odom_frame, None)
    if look.matrix is not None:
        say_source(status, source, "tf", f"robot pose in {map_frame} from TF "
                   f"{map_frame} -> {odom_frame}")
        return pose2d(look.matrix @ planar_T(*pose))
    if source.after_miss(look.reason, waited_s=0.0) == "odom":
        say_source(status, source, "odom", f"no TF yet: the robot pose is the odometry's "
                   f"({odom_frame} taken as {map_frame})", warn=True)
        return pose
    say_source(status, source, look.reason, f"holding still: no robot pose in "
               f"{map_frame} ({look.detail})", error=look.reason != "no_tf")
    return None


def tf_message(transforms: list[Any]) -> Any:
    """A ``tf2_msgs/TFMessage`` of ``geometry_msgs/TransformStamped`` messages."""
    return TFMessage(transforms=transforms)

