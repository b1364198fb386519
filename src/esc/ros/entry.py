"""The first lines every node executable runs: a stop while it starts, and an orphaned node.

A node's module imports torch, scipy, PyBullet and rclpy before its ``main()`` can install
anything: for a second or more a Ctrl-C lands in an import, Python's default handler raises
``KeyboardInterrupt`` there and the process dies with a traceback and status −2 (seen in
``esc bench stop``: the graph stopped 1.6 s after ``ros2 launch`` started it). And
``ros2 launch`` answers SIGTERM by exiting at once without stopping its processes (the
behaviour its design describes and ros2/launch#666 tracks): the nodes are orphaned and go on.

:func:`start`, the console script's target, imports only the standard library. Before it
imports the node's module it

* asks the kernel for SIGINT when its parent process exits (``PR_SET_PDEATHSIG``, Linux), so a
  node whose launcher is gone stops the way Ctrl-C stops it; a node whose parent is already
  gone, or is init, is left as it is;
* turns SIGINT and SIGTERM into a quiet stop until :func:`started` is called: the import is
  abandoned, the node prints one line and exits 0.

:func:`esc.ros.node.run` calls :func:`started` just before ``rclpy.init``, whose signal
handlers take over from there.
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import importlib
import os
import signal
import sys
import threading
import time
from types import FrameType

_PR_SET_PDEATHSIG = 1
STOP_BOUND_S = 3.0  # s: a clean-up longer than this ends the process with status 3 (launchers
# escalate to SIGTERM after 5 s)
STOP_BOUND_STATUS = 3
_managed = False  # True inside start(): this process is a node executable
_phase = "stopping"  # what the clean-up is doing, for the one line of a stop that overruns
_phases: list[tuple[float, str]] = []  # (time.monotonic() s, phase) from bound_cleanup on
_cleanup_name = ""  # the node(s) whose clean-up is bounded
SLOW_STOP_S = 1.5  # s: a clean-up longer than this says how long each phase took


class StoppedWhileStarting(BaseException):
    """A stop signal arrived before the node was up (not an error)."""


_starting = False
_stopping = False


def say(line: str) -> None:
    """One line to stderr, flushed; nothing when nobody reads it any more (a launcher that
    died leaves its nodes a broken pipe: a print there must not turn a clean stop into a
    BrokenPipeError and status 1, as ``esc bench stop`` saw once)."""
    with contextlib.suppress(OSError, ValueError):
        print(line, file=sys.stderr, flush=True)


def _on_stop(signum: int, _frame: FrameType | None) -> None:
    global _stopping
    if _stopping:  # Ctrl-C under ros2 launch comes twice: from the terminal and the launcher
        return
    _stopping = True
    raise StoppedWhileStarting(signum)


def _stop_with_parent() -> bool:
    """``PR_SET_PDEATHSIG`` = SIGINT; False when the parent has already gone."""
    parent = os.getppid()
    if parent == 1 or not sys.platform.startswith("linux"):
        return True  # started by init (a service manager, a container's entry): nothing to follow
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGINT), 0, 0, 0)
    except (OSError, AttributeError):
        return True
    return os.getppid() == parent  # it died before the request: no signal will come


def start(module: str, name: str) -> int:
    """Import ``module`` and return its ``main()``; a stop before the node is up exits 0.

    :param module: the node's module, e.g. ``esc_mapping.mapping_node``.
    :param name: the node's name, for the one line a stop while starting prints.
    """
    global _starting, _managed
    _starting = True
    _managed = True
    signal.signal(signal.SIGINT, _on_stop)
    signal.signal(signal.SIGTERM, _on_stop)
    try:
        if not _stop_with_parent():
            say(f"[{name}] its launcher exited before it started; not starting")
            return 0
        main = importlib.import_module(module).main
        status = int(main() or 0)
    except StoppedWhileStarting as stop:
        return _stopped_while_starting(name, stop)
    except Exception as exc:
        # A stop that lands while a C extension initialises (rclpy's pybind11 module, torch)
        # comes back wrapped: "ImportError: initialization failed" caused by
        # StoppedWhileStarting (esc bench stop, ros2 launch SIGINT 2 s after the start).
        stop = _stop_cause(exc)
        if stop is None:
            raise
        return _stopped_while_starting(name, stop)
    except KeyboardInterrupt:
        # Only _interrupt_once raises it here (Python's own handler is replaced before the
        # node's module is imported): the one stop it asked for, landed between two of the
        # node's own handlers (after rclpy.init, before the spin's try). A stop, not an
        # error: status 0, not the -2 of an uncaught KeyboardInterrupt (esc bench stop saw
        # planner_node -2 once in 50 runs; issue 31).
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        say(f"[{name}] stopped by SIGINT")
        status = 0
    _exit_now(status)
    return status  # not reached


def _stop_cause(exc: BaseException) -> StoppedWhileStarting | None:
    """The StoppedWhileStarting behind ``exc`` (its cause or context chain), if any."""
    seen: set[int] = set()
    cur: BaseException | None = exc
    while cur is not None and id(cur) not in seen:
        if isinstance(cur, StoppedWhileStarting):
            return cur
        seen.add(id(cur))
        cur = cur.__cause__ or cur.__context__
    return None


def _stopped_while_starting(name: str, stop: StoppedWhileStarting) -> int:
    """The node stops before it was up: one line, status 0."""
    # Further stop signals change nothing now; a launcher's SIGTERM escalation still ends
    # the process.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    sig = signal.Signals(stop.args[0]).name if stop.args else "a signal"
    say(f"[{name}] stopped by {sig} while starting")
    return 0


def _exit_now(status: int) -> None:
    """End the process without Python's finalization.

    The node is destroyed and rclpy shut down by now. What remains is the interpreter's own
    teardown: clearing every module of torch, transformers, scipy and PyBullet took 2–2.5 s
    of a 2.9 s stop (gdb: ``Py_FinalizeEx`` → ``finalize_modules``), and C++ static
    destructors that have aborted a node at exit before ("terminate called without an active
    exception"). The rclpy context is destroyed first, so the DDS participant leaves the
    graph and frees its shared-memory segments, then the streams are flushed.
    """
    rclpy = sys.modules.get("rclpy")
    if rclpy is not None:
        # The destroyed node's objects hold the context until they are freed, and a node's
        # callbacks make reference cycles: one collection frees them.
        set_phase("collecting the destroyed node")
        import gc

        gc.collect()
        set_phase("destroying the rclpy context")
        try:
            rclpy.get_default_context().destroy()
        except Exception as exc:
            say(f"rclpy context not destroyed: {exc}")
    if _phases:
        set_phase("exiting")
        total = _phases[-1][0] - _phases[0][0]
        if total > SLOW_STOP_S:
            say(f"[{_cleanup_name}] clean-up took {total:.1f} s: {phase_times()}")
    import logging

    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a launcher gone: a closed pipe
            stream.flush()
    os._exit(status)


def set_phase(text: str) -> None:
    """Name what the clean-up does now (the overrun line says it, and how long each phase
    took)."""
    global _phase
    _phase = text
    if _phases:
        _phases.append((time.monotonic(), text))


def phase_times(now: float | None = None) -> str:
    """``stopping 0.02 s, destroying mapping_node 1.31 s, ...``: each clean-up phase so far
    and how long it took (the last one until ``now``, default the present)."""
    end = time.monotonic() if now is None else now
    parts = []
    for i, (t, text) in enumerate(_phases):
        until = _phases[i + 1][0] if i + 1 < len(_phases) else end
        parts.append(f"{text} {until - t:.2f} s")
    return ", ".join(parts)


def bound_cleanup(name: str) -> None:
    """Start the clock on a node's clean-up: past :data:`STOP_BOUND_S` the process prints one
    line and exits with :data:`STOP_BOUND_STATUS` on its own, instead of waiting for a
    launcher's SIGTERM and SIGKILL. A clean-up stuck in C with the GIL held is ended 1 s later
    by faulthandler's own thread, which prints every thread's stack and exits 1.

    A no-op outside :func:`start` (a node run inside a test process).
    """
    global _cleanup_name
    if not _managed:
        return
    _cleanup_name = name
    _phases[:] = [(time.monotonic(), "stopping")]

    def overrun() -> None:
        # Straight to fd 2, as faulthandler writes: a print would wait for sys.stderr's lock,
        # which the stuck main thread may hold (a print of its own into a full pipe).
        line = (f"[{name}] clean-up did not finish in {STOP_BOUND_S:g} s ({_phase}); exiting "
                f"with status {STOP_BOUND_STATUS}; so far: {phase_times()}\n")
        with contextlib.suppress(OSError):
            os.write(2, line.encode())
        faulthandler.dump_traceback(all_threads=True)
        os._exit(STOP_BOUND_STATUS)

    timer = threading.Timer(STOP_BOUND_S, overrun)
    timer.daemon = True
    timer.start()
    faulthandler.dump_traceback_later(STOP_BOUND_S + 1.0, exit=True)


def started() -> None:
    """End the start phase: Python's own SIGINT and SIGTERM handling again.

    Called by :func:`esc.ros.node.run` right before ``rclpy.init`` installs rclpy's handlers.
    A no-op outside :func:`start` (a node built in a test, ``python -m``).
    """
    global _starting
    if not _starting:
        return
    _starting = False
    # rclpy's handlers chain to the one found here. Ctrl-C under ros2 launch reaches a node
    # twice (the terminal's and the launcher's SIGINT): the second KeyboardInterrupt landed
    # inside the clean-up and ended it with status -2 (esc bench stop). Only the first raises.
    signal.signal(signal.SIGINT, _interrupt_once)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


_interrupted = False
_deferred = False  # the first SIGINT came while rclpy's own code ran: nothing was raised


def _in_rclpy(frame: FrameType | None) -> bool:
    """True when ``frame`` (the code the signal interrupted) is rclpy's own."""
    rclpy = sys.modules.get("rclpy")
    where = getattr(rclpy, "__file__", None)
    if frame is None or where is None:
        return False
    return frame.f_code.co_filename.startswith(os.path.dirname(where) + os.sep)


def _interrupt_once(signum: int, frame: FrameType | None) -> None:
    """The node's SIGINT handler, chained to by rclpy's (which has already begun shutting the
    context down, so the executor's spin ends with ``ExternalShutdownException``).

    It raises ``KeyboardInterrupt`` once, to cut short what the node itself is doing (a
    model loading in a lifecycle transition), but never inside rclpy's own code: raised in
    ``Future.__init__`` before its second line, it left a half-built ``Task`` whose
    ``__del__`` printed ``AttributeError: 'Task' object has no attribute '_exception'`` at
    exit (issue 31; ``scripts/sigint_repro.py`` shows it in 2 of 60 SIGINTs with Python's
    own handler). There the stop is left to rclpy's shutdown of the context, and
    :func:`stop_deferred` tells the start-up code that a stop was asked for.
    """
    global _interrupted, _deferred
    if _interrupted:
        return
    _interrupted = True
    if _in_rclpy(frame):
        _deferred = True
        return
    signal.default_int_handler(signum, frame)


def interrupted() -> bool:
    """True once the node's SIGINT handler has run (a stop was asked for), whether it raised
    or deferred."""
    return _interrupted


def stop_deferred() -> bool:
    """True when a SIGINT arrived inside rclpy's code and raised nothing (see
    :func:`_interrupt_once`): code that runs before rclpy's handlers are installed, or that
    does not spin, must stop on its own."""
    return _deferred
