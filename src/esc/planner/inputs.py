"""What planner_node decides on, and when (ROS-free): the input bookkeeping of the planner.

Stamps are integer nanoseconds (the messages' header stamps); ``now_ns`` is the node's clock
in nanoseconds (simulated time with ``use_sim_time``); arrival times are monotonic wall-clock
seconds (:func:`time.monotonic`). Poses are ``(x m, y m, yaw rad)`` in ``map_frame``.

* **Join.** The three maps of mapping_node (``map``, ``semantic``, ``frontiers``: an
  OccupancyGrid, a SemanticMap and a FrontierArray of one stamp) are joined on equal stamps;
  in **lockstep** the odometry of the same stamp joins them (:class:`esc.sync.StampJoin`,
  :data:`KEEP` values per stream).
* **Lockstep**: every complete observation is answered exactly once, oldest first
  (:meth:`PlannerInputs.lockstep_next`, :meth:`PlannerInputs.lockstep_done`). One that was not
  answered (waiting for priors, inconsistent maps) is tried again when inputs change, unless
  it had inconsistent maps and a newer complete one waits: it is then skipped.
* **Live**: one decision per control tick on the newest complete maps and the newest pose
  (:meth:`PlannerInputs.live_next`), never twice on one odometry message (``no_new_pose``).
  Odometry older than ``odom_timeout_s`` or maps older than ``maps_timeout_s`` (on the node's
  clock) are stale (:meth:`PlannerInputs.check`): the robot holds still.
* **Epochs.** A stamp that goes back by more than :data:`esc.sync.CLOCK_BACK_TOLERANCE_NS`
  (a new episode, a bag played in a loop) restarts the inputs; a message still from the old
  epoch is dropped (``old_epoch``) (:meth:`PlannerInputs.epoch`).
* **No reachable frontier.** Live, that stop ends the search only once it held on
  :data:`NO_FRONTIER_MAPS` different maps; lockstep ends it on the first, as the benchmark's
  agent does (:meth:`PlannerInputs.unconfirmed_no_frontier`).

Drops are counted in the :class:`esc.sync.DropCounter` given (the node's ``/esc/status``).

>>> inputs = PlannerInputs(lockstep=False, odom_timeout_s=1.0, maps_timeout_s=2.0)
>>> for stream in MAPS:
...     inputs.put_map(stream, 10, stream + "@10", now_ns=5)
>>> inputs.put_odom(7, now_ns=5)
>>> inputs.check(now_ns=6).stale
()
>>> inputs.live_next(have_pose=True)
(10, {'map': 'map@10', 'semantic': 'semantic@10', 'frontiers': 'frontiers@10'}, None)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from esc.planner.outcome import StopReason
from esc.sync import (
    CLOCK_BACK_TOLERANCE_NS,
    ClockWatch,
    DropCounter,
    Pose2D,
    StampBuffer,
    StampJoin,
)

KEEP = 8  # messages kept per topic while waiting for the others of the same stamp
MAPS = ("map", "semantic", "frontiers")
NO_FRONTIER_MAPS = 3  # live: maps that must agree on it before the search ends
CAMERA_FRAMES_KEPT = 64  # camera frame stamps kept with their arrival (latency statistics)
ODOM_TOPIC, MAPS_TOPIC = "/odom", "/esc/map"  # how a stale input is named


@dataclass(frozen=True)
class Check:
    """What :meth:`PlannerInputs.check` found at one live tick.

    :param stale: the inputs stale now (topic names); empty: decide.
    :param started: odometry and complete maps have both come at least once (before that a
        stale input is waited for, not a failure).
    :param newly_stale: started, and ``stale`` differs from the last tick's: say it.
    :param back: the inputs that were stale at the last tick and are all back now: say it.
    """

    stale: tuple[str, ...]
    started: bool
    newly_stale: bool = False
    back: tuple[str, ...] = ()


class PlannerInputs:
    """The planner's inputs by stamp and what was decided on them.

    :param lockstep: answer every observation once (True) or decide on the newest (False).
    :param odom_timeout_s: live: odometry older than this (node clock, s) is stale.
    :param maps_timeout_s: live: complete maps older than this (node clock, s) are stale.
    :param drops: where to count drops (a new counter when None).
    """

    def __init__(self, lockstep: bool, odom_timeout_s: float, maps_timeout_s: float,
                 drops: DropCounter | None = None) -> None:
        self.lockstep = lockstep
        self.odom_timeout_s = odom_timeout_s
        self.maps_timeout_s = maps_timeout_s
        self.drops = drops if drops is not None else DropCounter()
        # Lockstep: odometry and maps of one stamp; live: the three maps of one stamp.
        self.join = StampJoin(("odom", *MAPS) if lockstep else MAPS, KEEP, self.drops)
        self.answered = -1  # lockstep: stamp of the last observation answered
        self.dets: StampBuffer[Any] = StampBuffer(KEEP)  # detection arrays by stamp
        self.used_dets = -1  # stamp of the last detection array used for a bearing
        self.frames: StampBuffer[float] = StampBuffer(CAMERA_FRAMES_KEPT)  # stamp -> arrival
        self.decided_on = -1  # live: map stamp of the last decision
        self.pose_stamp, self.decided_pose = -1, -2  # newest odometry / last decision's
        self.clock = ClockWatch(CLOCK_BACK_TOLERANCE_NS)
        self.odom_at = -1  # node-clock ns of the newest odometry
        self.maps_at = -1  # node-clock ns of the newest complete maps
        self.stale: tuple[str, ...] = ()  # live: the inputs stale at the last tick
        self.no_frontier_maps: set[int] = set()
        self._waiting_said = ""

    # -- restarts ----------------------------------------------------------------------------
    def restart(self) -> None:
        """Forget the buffered maps, odometry and detections and what was decided on them (a
        new goal, a new epoch); the newest odometry's stamp and time stay."""
        self.join.clear()
        self.dets.clear()
        self.answered, self.used_dets, self.decided_on = -1, -1, -1
        self.decided_pose = -2
        self.maps_at = -1

    def restart_search(self) -> None:
        """A new search (same goal): no map has said "no reachable frontier" yet."""
        self.no_frontier_maps = set()

    def epoch(self, stream: str, stamp: int) -> str:
        """Check a message's stamp against its stream (``"maps"`` or ``"odom"``): ``"ok"``;
        ``"old"`` for one from before the clock went back (counted as ``old_epoch``: drop it);
        ``"new_epoch"`` when it goes back (the inputs and the camera frames are forgotten; the
        message is kept)."""
        epoch = self.clock.observe(stream, stamp)
        if epoch == "old":
            self.drops.drop("old_epoch")
        elif epoch == "new_epoch":
            self.restart()
            self.frames.clear()
        return epoch

    # -- messages ----------------------------------------------------------------------------
    def put_map(self, stream: str, stamp: int, msg: object, now_ns: int) -> None:
        """One of the three maps (``stream`` in :data:`MAPS`), received at ``now_ns``."""
        self.join.put(stream, stamp, msg)
        if not self.lockstep and self.join.newest_complete() == stamp:
            self.maps_at = now_ns

    def put_odom(self, stamp: int, now_ns: int, pose: Pose2D | None = None) -> None:
        """The odometry of ``stamp``, received at ``now_ns``; lockstep joins ``pose`` (in
        ``map_frame``) with the maps of that stamp."""
        self.pose_stamp = stamp
        self.odom_at = now_ns
        if self.lockstep:
            self.join.put("odom", stamp, pose)

    def put_dets(self, stamp: int, dets: object) -> None:
        """A detection array (for the far-goal bearing)."""
        self.dets.put(stamp, dets)

    def put_frame(self, stamp: int, arrived_s: float) -> None:
        """A camera frame's stamp and its first arrival (monotonic s)."""
        if stamp not in self.frames:
            self.frames.put(stamp, arrived_s)

    def unused_dets(self, stamp: int | None) -> Any:
        """The detection array of ``stamp`` (lockstep), or the newest (live, ``stamp`` None),
        when it was not used before (it is marked used); else None."""
        if stamp is not None:
            key, dets = stamp, self.dets.get(stamp)
        else:
            key, dets = self.dets.newest() or (-1, None)
        if dets is None or key <= self.used_dets:
            return None
        self.used_dets = key
        return dets

    # -- lockstep ----------------------------------------------------------------------------
    def lockstep_next(self) -> tuple[int, dict[str, object]] | None:
        """The oldest complete observation not answered yet: its stamp and values by stream
        (``odom``: the pose), or None."""
        stamp = self.join.oldest_complete(after=self.answered)
        if stamp is None:
            return None
        return stamp, self.join.peek(stamp)

    def lockstep_done(self, stamp: int, answered: bool, bad_maps: bool) -> bool:
        """Record the step on observation ``stamp``; True when the next one may be tried.

        Not answered: waiting (priors), or inconsistent maps (``bad_maps``) on the newest
        observation: it stays for a new try when inputs change. Inconsistent maps with a newer
        complete observation waiting: it is skipped."""
        if not answered and (not bad_maps or self.join.newest_complete(after=stamp) is None):
            return False
        self.answered = stamp
        self.join.take(stamp)
        return True

    # -- live ------------------------------------------------------------------------------
    def stale_inputs(self, now_ns: int) -> tuple[str, ...]:
        """The inputs (topic names) with no message within their timeout at ``now_ns``."""
        stale = []
        if self.odom_at < 0 or now_ns - self.odom_at > self.odom_timeout_s * 1e9:
            stale.append(ODOM_TOPIC)
        if self.maps_at < 0 or now_ns - self.maps_at > self.maps_timeout_s * 1e9:
            stale.append(MAPS_TOPIC)
        return tuple(stale)

    def check(self, now_ns: int) -> Check:
        """One live tick while a search runs: which inputs are stale, what changed since the
        last tick (:attr:`stale` follows; it stays empty until both inputs have come)."""
        stale = self.stale_inputs(now_ns)
        started = self.odom_at >= 0 and self.maps_at >= 0
        if stale:
            newly = started and stale != self.stale
            self.stale = stale if started else ()
            return Check(stale, started, newly_stale=newly)
        back, self.stale = self.stale, ()
        return Check((), started, back=back)

    def idle(self) -> None:
        """No search runs: no input counts as stale."""
        self.stale = ()

    def live_next(self, have_pose: bool) -> tuple[int, dict[str, object], float | None] | None:
        """What to decide on now: the newest complete maps' stamp, the maps by stream and
        the arrival (monotonic s) of their camera frame when these maps were not decided on
        before (for the latency statistics); None when there is nothing, no pose
        (``have_pose`` False), or no odometry since the last decision (``no_new_pose``)."""
        stamp = self.join.newest_complete()
        if stamp is None or not have_pose:
            return None
        if self.pose_stamp == self.decided_pose:
            self.drops.drop("no_new_pose")  # never decide twice on one pose: the first
            return None  # command may still be on its way (the robot then stands one step)
        arrived = self.frames.get(stamp) if stamp != self.decided_on else None
        return stamp, self.join.peek(stamp), arrived

    def decided(self, stamp: int) -> None:
        """Live: a decision was taken on the maps of ``stamp`` and the newest pose."""
        self.decided_on, self.decided_pose = stamp, self.pose_stamp

    # -- ending and lines ------------------------------------------------------------------
    def unconfirmed_no_frontier(self, reason: str, stamp: int) -> bool:
        """A stop for ``reason`` on the maps of ``stamp``: True when it must wait (live, "no
        reachable frontier" on fewer than :data:`NO_FRONTIER_MAPS` different maps: live maps
        lag the robot, a map whose frontiers are all unreachable from the pose it was made at
        may be followed by one that has some); False when the search ends."""
        if self.lockstep or reason != StopReason.NO_FRONTIER:
            return False
        self.no_frontier_maps.add(stamp)
        return len(self.no_frontier_maps) < NO_FRONTIER_MAPS

    def new_waiting(self, line: str) -> bool:
        """True when ``line`` (what the planner waits for) differs from the last one said."""
        if line == self._waiting_said:
            return False
        self._waiting_said = line
        return True
