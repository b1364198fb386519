"""Processing statistics of one node: rate, latency and drops (ROS-free).

Each node counts what it processes (one colour frame, one depth frame, one control decision)
with the latency of each, and what it drops with the reason. Every few seconds the node
publishes a :class:`StatsSnapshot` on ``/esc/status`` (``esc_interfaces/Status`` with
``stats: true``), so ``esc launch`` and ``ros2 topic echo /esc/status`` show where a live graph
is slow. Times are seconds of a monotonic clock.
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from esc.sync import DropCounter


@dataclass(frozen=True)
class StatsSnapshot:
    """Figures over the last period.

    :param rate_hz: inputs processed per second since the previous snapshot.
    :param latency_ms_p50: median latency of the processed inputs kept (ms; NaN: none yet).
    :param latency_ms_p95: 95th percentile of the same (ms).
    :param processed: inputs processed since start.
    :param drops: inputs dropped since start, by reason.
    :param stale: inputs that are stale now (topic names), empty when none.
    """

    rate_hz: float
    latency_ms_p50: float
    latency_ms_p95: float
    processed: int
    drops: dict[str, int] = field(default_factory=dict)
    stale: tuple[str, ...] = ()

    def line(self) -> str:
        """One log line: ``'4.9 Hz, latency p50 31 ms p95 48 ms, dropped stale 3'``."""
        lat = ("no latency yet" if self.latency_ms_p50 != self.latency_ms_p50 else
               f"latency p50 {self.latency_ms_p50:.0f} ms p95 {self.latency_ms_p95:.0f} ms")
        drops = ", ".join(f"{k} {v}" for k, v in self.drops.items()) or "none"
        stale = f"; stale: {', '.join(self.stale)}" if self.stale else ""
        return f"{self.rate_hz:.1f} Hz, {lat}, dropped {drops}{stale}"


class NodeStats:
    """Rate, latency percentiles over the last ``window`` inputs, and drop counts.

    :param window: latencies kept for the percentiles.
    """

    def __init__(self, window: int = 600) -> None:
        self._latency_s: deque[float] = deque(maxlen=window)
        self.drops = DropCounter()
        self.processed = 0
        self._since = 0
        self._t_last: float | None = None

    def done(self, latency_s: float | None = None) -> None:
        """One input processed, with its latency in seconds when known."""
        self.processed += 1
        self._since += 1
        if latency_s is not None and latency_s == latency_s:
            self._latency_s.append(max(0.0, latency_s))

    def drop(self, reason: str, n: int = 1) -> None:
        """``n`` inputs dropped for ``reason``."""
        self.drops.drop(reason, n)

    def snapshot(self, now_s: float, stale: tuple[str, ...] = ()) -> StatsSnapshot:
        """Figures since the previous snapshot (the first one: since start of counting)."""
        elapsed = None if self._t_last is None else now_s - self._t_last
        rate = self._since / elapsed if elapsed and elapsed > 0 else 0.0
        self._t_last, self._since = now_s, 0
        lat = np.asarray(self._latency_s, np.float64) * 1000.0
        p50, p95 = ((float(np.percentile(lat, 50)), float(np.percentile(lat, 95)))
                    if lat.size else (float("nan"), float("nan")))
        return StatsSnapshot(rate, p50, p95, self.processed, self.drops.counts(), stale)


MAX_LINE = 1000  # characters a status or log line keeps


def safe_line(text: str, limit: int = MAX_LINE) -> str:
    r"""``text`` fit for one log line: control characters (ANSI escapes from a fuzzed frame
    id, newlines from a goal name) shown escaped rather than acted on, and at most ``limit``
    characters (a huge string in a message names itself, not the disk).

    >>> safe_line("ignored \x1b[31mred\nline")
    'ignored \\x1b[31mred\\nline'
    >>> len(safe_line("x" * 5000, 100))
    100
    """
    out = _CONTROL.sub(lambda m: m.group().encode("unicode_escape").decode("ascii"), text)
    if len(out) > limit:
        tail = f"... ({len(out)} characters)"
        out = out[:max(limit - len(tail), 0)] + tail
    return out


_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f]")


class LineLimiter:
    """At most one status line per *kind* every ``period_s``, so a flood of bad input cannot
    flood the log and the status topic (or fill a disk with a recording of them).

    A line's kind is its text with numbers blanked, so "dropped a depth frame: image size
    0x0 …" and "… 64000x1 …" are one kind. A line let through after others of its kind were
    held back says how many.

    >>> lim = LineLimiter(5.0)
    >>> lim.allow("bad image 3x4", 0.0), lim.allow("bad image 5x6", 1.0)
    ('bad image 3x4', None)
    >>> lim.allow("bad image 7x8", 6.0)
    'bad image 7x8 (1 more like it in the last 6 s)'
    """

    def __init__(self, period_s: float = 5.0, kinds_kept: int = 256) -> None:
        self.period_s = period_s
        self.kinds_kept = kinds_kept
        self._kinds: dict[str, tuple[float, int]] = {}  # kind -> (last let through, held)

    @staticmethod
    def kind(line: str) -> str:
        """The line with numbers blanked and cut to 80 characters."""
        return re.sub(r"[-+]?\d[\d.e+-]*", "#", line)[:80]

    def allow(self, line: str, now_s: float) -> str | None:
        """The line to emit now (maybe with a count of held-back ones), or None to hold it."""
        key = self.kind(line)
        last = self._kinds.get(key)
        if last is not None and now_s - last[0] < self.period_s:
            self._kinds[key] = (last[0], last[1] + 1)
            return None
        if len(self._kinds) >= self.kinds_kept and key not in self._kinds:
            oldest = min(self._kinds, key=lambda k: self._kinds[k][0])
            del self._kinds[oldest]
        self._kinds[key] = (now_s, 0)
        if last is not None and last[1]:
            return f"{line} ({last[1]} more like it in the last {now_s - last[0]:.0f} s)"
        return line
