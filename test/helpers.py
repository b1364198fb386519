"""Helpers shared by the tests (import as ``helpers``)."""

from __future__ import annotations

import contextlib
import itertools
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TypeVar

ROOT = Path(__file__).resolve().parents[1]
_counter = itertools.count()


# Lines that say why a node ended badly: its stack from faulthandler, a traceback, the bound's
# overrun line. A failing test's message ends with them, after the log, so that a CI log
# truncated in the middle still shows them.
TELLING = ("clean-up did not finish", "clean-up took", "Traceback", "fatal",
           "exited with status", "Timeout (", "Thread 0x", "Current thread", "  File ")


def telling_lines(log: str, limit: int = 150) -> str:
    """The lines of ``log`` that say why a node ended badly (see :data:`TELLING`), in order."""
    lines = [line for line in log.splitlines() if any(t in line for t in TELLING)]
    return "\n".join(lines[:limit])


def next_domain_id() -> int:
    """A ROS domain id no other test of this run uses (1..200, offset by the pid)."""
    return 1 + (os.getpid() * 13 + next(_counter)) % 200


def spin_until(executor: object, predicate: Callable[[], bool], timeout_s: float) -> bool:
    """Spin ``executor`` until ``predicate()`` holds or the timeout passes."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        executor.spin_once(timeout_sec=0.05)  # type: ignore[attr-defined]
    return predicate()


T = TypeVar("T")


def wait_until(predicate: Callable[[], T], timeout_s: float, period_s: float = 0.05) -> T:
    """Poll ``predicate`` (something else spins the nodes, or another process works) until it
    returns something true or the timeout passes; return its last value."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(period_s)
    return predicate()


def esc_cli(*args: str, env: dict[str, str] | None = None, timeout: float = 120.0,
            **kwargs: object) -> subprocess.CompletedProcess[str]:
    """Run the real ``esc`` command line in a subprocess."""
    return subprocess.run([sys.executable, "-m", "esc.cli", *args], env=env, text=True,
                          capture_output=True, timeout=timeout, check=False, **kwargs)  # type: ignore[call-overload]


class Lines:
    """The output of a process, read line by line on a thread, so a test can wait for a line
    while the process runs (and still get all of it after)."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        import threading

        self.proc = proc
        self.lines: list[str] = []
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with self._lock:
                self.lines.append(line)

    def wait_for(self, predicate: Callable[[str], bool], timeout_s: float) -> bool:
        """Whether the output has a line with ``predicate`` within ``timeout_s``."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if any(predicate(ln) for ln in self.text().splitlines()):
                return True
            if self.proc.poll() is not None and not self._thread.is_alive():
                break
            time.sleep(0.02)
        return any(predicate(ln) for ln in self.text().splitlines())

    def text(self) -> str:
        with self._lock:
            return "".join(self.lines)

    def finish(self, timeout_s: float = 30.0) -> str:
        """Wait for the process to end; all of its output."""
        self.proc.wait(timeout=timeout_s)
        self._thread.join(timeout=5.0)
        return self.text()


@contextlib.contextmanager
def spinning(context: object, *nodes: object) -> Iterator[object]:
    """An executor spinning ``nodes`` in ``context``; shuts down and destroys them after."""
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=context)  # type: ignore[arg-type]
    for n in nodes:
        ex.add_node(n)  # type: ignore[arg-type]
    try:
        yield ex
    finally:
        ex.shutdown()
        for n in reversed(nodes):
            n.destroy_node()  # type: ignore[attr-defined]


def small_params(tmp_path: Path, width: int = 160, height: int = 120) -> Path:
    """The graph's parameter file with small camera images (fast graph tests)."""
    import yaml

    params = yaml.safe_load((ROOT / "src/esc_bringup/params/esc.yaml").read_text())
    params["sim_bridge_node"]["ros__parameters"].update(image_width=width, image_height=height)
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    return path


def decode_with_stored_definitions(bag_dir: Path) -> dict[str, int]:
    """Decode every message of an MCAP bag with ``rosbags`` from an *empty* typestore that
    knows only the definitions stored in the bag's schemas (as a reader on another machine,
    without our packages, would): messages decoded per topic. Raises on any failure."""
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    counts: dict[str, int] = {}
    for path in sorted(bag_dir.glob("*.mcap")):
        with path.open("rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            assert summary is not None, path
            for schema in summary.schemas.values():
                assert schema.encoding == "ros2msg", schema.name
                store.register(get_types_from_msg(schema.data.decode(), schema.name))
            for schema, channel, message in reader.iter_messages():
                assert schema is not None
                store.deserialize_cdr(message.data, schema.name)
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts
