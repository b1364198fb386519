"""Stamp joins and newest values for asynchronous sensor streams (ROS-free).

A robot delivers its streams asynchronously: colour, depth and odometry of one instant arrive
in any order, some are late, some never come. Every node of the graph uses these helpers
instead of buffers of its own:

* :class:`StampBuffer` keeps the last few values of one stream by stamp;
* :class:`StampJoin` joins several streams on *equal* stamps and hands out the **newest**
  complete stamp, counting the older ones it skips as stale (a node that processes the
  newest frame never queues up, whatever the camera rate and the CPU);
* :func:`pose_at` interpolates a pose stream at an arbitrary stamp (odometry at 50 Hz,
  camera at 30 Hz);
* :class:`ClockWatch` notices a stamp that goes backwards (a new simulated episode, a bag
  played in a loop), so the node can restart its state with a logged reason;
* :class:`DropCounter` counts what was dropped and why, for ``/esc/status``.

Stamps are integers: nanoseconds in the nodes, any increasing integers in tests.

>>> j = StampJoin(("rgb", "depth"), capacity=4)
>>> all([j.put("rgb", 10, "c10"), j.put("depth", 10, "d10"), j.put("rgb", 20, "c20")])
True
>>> j.newest_complete()
10
>>> j.take(10)
{'rgb': 'c10', 'depth': 'd10'}
>>> j.put("depth", 20, "d20") and j.take(20)
{'rgb': 'c20', 'depth': 'd20'}
"""

from __future__ import annotations

import math
from collections import Counter, OrderedDict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

T = TypeVar("T")
# Stamps of a graph's streams may interleave out of order by a few frames; only a step back
# larger than this counts as the clock going backwards.
CLOCK_BACK_TOLERANCE_NS = 1_000_000_000
Pose2D = tuple[float, float, float]  # x (m), y (m), yaw (rad)


class DropCounter:
    """Counts dropped inputs by reason (cumulative since start)."""

    def __init__(self) -> None:
        self._counts: Counter[str] = Counter()

    def drop(self, reason: str, n: int = 1) -> None:
        """Count ``n`` inputs dropped for ``reason`` (a short snake_case word)."""
        if n > 0:
            self._counts[reason] += n

    def counts(self) -> dict[str, int]:
        """Drops per reason, sorted by reason."""
        return dict(sorted(self._counts.items()))


class StampBuffer(Generic[T]):
    """The last ``capacity`` values of one stream, keyed by stamp, oldest first.

    A value put again under a stamp it already holds replaces the old one (a re-sent frame).

    :param capacity: values kept; the oldest goes when a new stamp comes in beyond it.
    :raises ValueError: for a capacity below 1.
    """

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self._items: OrderedDict[int, T] = OrderedDict()

    def put(self, stamp: int, value: T) -> int | None:
        """Keep ``value`` under ``stamp``; return the stamp evicted to make room, if any.

        Values are kept in stamp order even when they arrive out of order.
        """
        in_order = not self._items or stamp >= next(reversed(self._items))
        self._items[stamp] = value  # a stamp held already keeps its place
        if not in_order:
            self._items = OrderedDict(sorted(self._items.items()))
        if len(self._items) > self.capacity:
            old, _ = self._items.popitem(last=False)
            return old
        return None

    def get(self, stamp: int) -> T | None:
        """The value of ``stamp``, None when it is not here."""
        return self._items.get(stamp)

    def pop(self, stamp: int) -> T | None:
        """Remove and return the value of ``stamp`` (None when it is not here)."""
        return self._items.pop(stamp, None)

    def newest(self) -> tuple[int, T] | None:
        """``(stamp, value)`` of the newest stamp, None when empty."""
        if not self._items:
            return None
        stamp = next(reversed(self._items))
        return stamp, self._items[stamp]

    def drop_until(self, stamp: int) -> int:
        """Remove every value with a stamp <= ``stamp``; return how many went."""
        old = [s for s in self._items if s <= stamp]
        for s in old:
            del self._items[s]
        return len(old)

    def stamps(self) -> list[int]:
        """Stamps held, oldest first."""
        return list(self._items)

    def items(self) -> Iterator[tuple[int, T]]:
        """``(stamp, value)`` pairs, oldest first."""
        return iter(list(self._items.items()))

    def clear(self) -> None:
        """Forget everything."""
        self._items.clear()

    def __contains__(self, stamp: object) -> bool:
        return stamp in self._items

    def __len__(self) -> int:
        return len(self._items)


class StampJoin:
    """Streams joined on equal stamps; the newest complete stamp wins.

    Drops are counted in ``drops`` by reason: ``stale`` (a complete sample skipped for a newer
    one, or a value older than the last taken stamp), ``repeat`` (a value of the stamp taken
    last: a re-sent frame), ``incomplete`` (a value evicted before its partners came).

    :param streams: names of the streams that make one complete sample.
    :param capacity: values kept per stream while the others of the same stamp are on their
        way.
    :param drops: where to count drops (a new counter when None).
    """

    def __init__(self, streams: Sequence[str], capacity: int,
                 drops: DropCounter | None = None) -> None:
        if not streams:
            raise ValueError("a join needs at least one stream")
        self.streams = tuple(streams)
        self._bufs: dict[str, StampBuffer[object]] = {s: StampBuffer(capacity)
                                                       for s in self.streams}
        self.drops = drops if drops is not None else DropCounter()
        self.last_taken: int | None = None

    def put(self, stream: str, stamp: int, value: object) -> bool:
        """Add one value of ``stream``; return False (and count it) when it is dropped at once:
        a value of the last taken stamp (``repeat``) or an older one (``stale``).

        :raises KeyError: for a stream not named at construction.
        """
        if stream not in self._bufs:
            raise KeyError(f"no stream {stream!r} in this join ({', '.join(self.streams)})")
        if self.last_taken is not None and stamp <= self.last_taken:
            self.drops.drop("repeat" if stamp == self.last_taken else "stale")
            return False
        evicted = self._bufs[stream].put(stamp, value)
        if evicted is not None:  # the sample of that stamp goes from every stream
            others = [b for name, b in self._bufs.items() if name != stream]
            if not all(evicted in b for b in others):
                self.drops.drop("incomplete")
            for b in others:
                b.pop(evicted)
        return True

    def _complete(self, stamp: int) -> bool:
        return all(stamp in b for b in self._bufs.values())

    def newest_complete(self, after: int | None = None) -> int | None:
        """The newest stamp every stream holds (newer than ``after`` when given), or None."""
        common = set(self._bufs[self.streams[0]].stamps())
        for s in self.streams[1:]:
            common &= set(self._bufs[s].stamps())
        if after is not None:
            common = {s for s in common if s > after}
        return max(common, default=None)

    def oldest_complete(self, after: int | None = None) -> int | None:
        """The oldest stamp every stream holds (newer than ``after`` when given), or None:
        what a consumer that answers every sample in order (lockstep, a replayed bag) takes."""
        common = set(self._bufs[self.streams[0]].stamps())
        for s in self.streams[1:]:
            common &= set(self._bufs[s].stamps())
        if after is not None:
            common = {s for s in common if s > after}
        return min(common, default=None)

    def take(self, stamp: int) -> dict[str, object]:
        """The values of ``stamp`` by stream; every value up to ``stamp`` is removed, and the
        complete samples skipped on the way are counted as ``stale``.

        :raises KeyError: when ``stamp`` is not complete.
        """
        if not self._complete(stamp):
            raise KeyError(f"stamp {stamp} is not complete")
        out = {s: self._bufs[s].get(stamp) for s in self.streams}
        skipped = {t for t in self._bufs[self.streams[0]].stamps()
                   if t < stamp and self._complete(t)}
        self.drops.drop("stale", len(skipped))
        for b in self._bufs.values():
            b.drop_until(stamp)
        self.last_taken = stamp
        return out

    def peek(self, stamp: int) -> dict[str, object]:
        """The values of a complete ``stamp`` without removing anything."""
        if not self._complete(stamp):
            raise KeyError(f"stamp {stamp} is not complete")
        return {s: self._bufs[s].get(stamp) for s in self.streams}

    def clear(self) -> None:
        """Forget every value and the last taken stamp (a restart); counts stay."""
        for b in self._bufs.values():
            b.clear()
        self.last_taken = None


@dataclass(frozen=True)
class PoseLookup:
    """What :func:`pose_at` found: the pose, or why there is none.

    ``reason`` is ``"exact"``, ``"interpolated"``, ``"held"`` (the newest pose, younger than
    the tolerance), ``"wait"`` (the stamp is newer than every pose: ask again later),
    ``"too_old"`` (older than every pose kept) or ``"gap"`` (the poses around it are too far
    apart in time to interpolate).
    """

    pose: Pose2D | None
    reason: str


def pose_jump(before: Pose2D | None, pose: Pose2D, max_jump_m: float) -> float | None:
    """The planar distance (m) from ``before`` to ``pose`` when it is above ``max_jump_m``
    (a teleport, an odometry reset: mapping clears its maps, the planner restarts its
    search), else None (also without ``before``)."""
    if before is None:
        return None
    d = math.dist(pose[:2], before[:2])
    return d if d > max_jump_m else None


def interpolate(a: Pose2D, b: Pose2D, f: float) -> Pose2D:
    """``a`` + ``f`` (b - a), yaw along the shorter arc, wrapped to (-pi, pi]."""
    dyaw = math.remainder(b[2] - a[2], math.tau)
    yaw = math.remainder(a[2] + f * dyaw, math.tau)
    return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), yaw)


def pose_at(poses: StampBuffer[Pose2D], stamp: int, tolerance: int,
            max_gap: int) -> PoseLookup:
    """The pose at ``stamp`` from a buffer of stamped poses.

    :param poses: poses by stamp.
    :param stamp: when the pose is wanted (e.g. a depth frame's stamp).
    :param tolerance: a pose this close in time is used as it is (exact-enough), and the
        newest pose is held this long past its stamp.
    :param max_gap: interpolate only between poses at most this far apart in time.
    """
    stamps = poses.stamps()
    if not stamps:
        return PoseLookup(None, "wait")
    if stamp in poses:
        return PoseLookup(poses.get(stamp), "exact")
    if stamp > stamps[-1]:
        if stamp - stamps[-1] <= tolerance:
            return PoseLookup(poses.get(stamps[-1]), "held")
        return PoseLookup(None, "wait")
    if stamp < stamps[0]:
        if stamps[0] - stamp <= tolerance:
            return PoseLookup(poses.get(stamps[0]), "held")
        return PoseLookup(None, "too_old")
    after = next(s for s in stamps if s > stamp)
    before = max(s for s in stamps if s < stamp)
    if after - before > max_gap:
        near = before if stamp - before <= after - stamp else after
        if abs(near - stamp) <= tolerance:
            return PoseLookup(poses.get(near), "held")
        return PoseLookup(None, "gap")
    a, b = poses.get(before), poses.get(after)
    assert a is not None and b is not None
    return PoseLookup(interpolate(a, b, (stamp - before) / (after - before)), "interpolated")


class ClockWatch:
    """Notices the clock of several streams going backwards (a simulator reset, a bag played
    in a loop), once for all of them.

    Each stream is checked against **its own** newest stamp, so streams with different
    latencies (odometry now, maps of a second ago) never look like a jump. A stamp more than
    ``tolerance`` behind its stream's newest starts a new *epoch*: :meth:`observe` says
    ``"new_epoch"`` once and the caller restarts its state. Afterwards, a message of another
    stream that is still from the old epoch (its stamp lies beyond everything seen since the
    jump, by more than ``tolerance``) is ``"old"``: the caller drops it.

    :param tolerance: how far back a stamp may be (reordering on the way) before it counts as
        the clock going backwards.
    """

    def __init__(self, tolerance: int = 0) -> None:
        self.tolerance = tolerance
        self._last: dict[str, int] = {}
        self._newest: int | None = None
        self._jumped = False  # an epoch began with a jump: other streams may lag in the old one

    def observe(self, stream: str, stamp: int) -> str:
        """Record ``stamp`` of ``stream``; return ``"ok"``, ``"new_epoch"`` or ``"old"``."""
        last = self._last.get(stream)
        if last is not None and stamp < last - self.tolerance:
            self._last, self._newest, self._jumped = {stream: stamp}, stamp, True
            return "new_epoch"
        if last is None and self._jumped and self._newest is not None and \
                stamp > self._newest + self.tolerance:
            return "old"
        self._last[stream] = stamp if last is None else max(last, stamp)
        self._newest = stamp if self._newest is None else max(self._newest, stamp)
        return "ok"

    def went_back(self, stamp: int, stream: str = "") -> bool:
        """One stream: True when ``stamp`` starts a new epoch."""
        return self.observe(stream, stamp) == "new_epoch"
