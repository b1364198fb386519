"""A SIGINT never lands inside rclpy's own code (issue 31).

Python raises ``KeyboardInterrupt`` at whatever line the main thread is on. Inside
``rclpy.task.Future.__init__``, before its second line, that leaves a half-built ``Task``
whose ``__del__`` prints ``AttributeError: 'Task' object has no attribute '_exception'`` when
it is collected: the traceback a node printed at exit under ``ros2 launch``.
:func:`esc.ros.entry._interrupt_once` (every node's SIGINT handler once rclpy is up) raises
only outside rclpy. The signal is delivered here by a trace function at the exact line,
so the test does not depend on timing."""

from __future__ import annotations

import gc
import signal
import sys
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

import pytest

from esc.ros import entry

pytestmark = pytest.mark.ros


@pytest.fixture
def fresh_entry(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setattr(entry, "_interrupted", False)
    monkeypatch.setattr(entry, "_deferred", False)
    yield


def _build_task_with_a_signal_at_init(handler: Callable[[int, FrameType | None], Any]
                                      ) -> tuple[Any, list[Any]]:
    """Build an rclpy Task, calling ``handler`` as the SIGINT handler at the first line of
    ``Future.__init__``; what it built (or the exception) and what was unraisable."""
    import rclpy.task

    target = rclpy.task.Future.__init__.__code__
    fired: list[int] = []

    def local(frame: FrameType, event: str, _arg: Any) -> Any:
        if event == "line" and not fired:
            fired.append(frame.f_lineno)
            handler(signal.SIGINT, frame)
        return local

    def tracer(frame: FrameType, event: str, _arg: Any) -> Any:
        return local if event == "call" and frame.f_code is target else None

    unraisable: list[Any] = []
    old_hook = sys.unraisablehook
    sys.unraisablehook = unraisable.append
    sys.settrace(tracer)
    try:
        built: Any = rclpy.task.Task(lambda: None)
    except KeyboardInterrupt:
        built = KeyboardInterrupt  # not the exception: its traceback holds the half-built Task
    finally:
        sys.settrace(None)
    gc.collect()  # the half-built Task, if any, goes now
    sys.unraisablehook = old_hook
    assert fired, "the trace never reached Future.__init__"
    return built, unraisable


def test_pythons_own_handler_inside_future_init_leaves_the_traceback_seen_at_exit() -> None:
    built, unraisable = _build_task_with_a_signal_at_init(signal.default_int_handler)
    assert built is KeyboardInterrupt
    assert [type(u.exc_value) for u in unraisable] == [AttributeError]
    assert "'Task' object has no attribute '_exception'" in str(unraisable[0].exc_value)


def test_the_nodes_handler_defers_a_sigint_inside_rclpy(fresh_entry: None) -> None:
    import rclpy.task

    built, unraisable = _build_task_with_a_signal_at_init(entry._interrupt_once)
    assert isinstance(built, rclpy.task.Task) and built._exception is None
    assert unraisable == []
    assert entry.stop_deferred()  # the start-up code learns of the stop


def test_the_nodes_handler_raises_once_outside_rclpy(fresh_entry: None) -> None:
    with pytest.raises(KeyboardInterrupt):
        entry._interrupt_once(signal.SIGINT, sys._getframe())
    entry._interrupt_once(signal.SIGINT, sys._getframe())  # the second Ctrl-C: nothing
    assert not entry.stop_deferred()
