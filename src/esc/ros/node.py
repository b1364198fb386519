"""The Jazzy ``main()`` pattern, shared by every esc node executable."""

from __future__ import annotations

import contextlib
import faulthandler
import re
import signal
import sys
import time
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

CLEANUP_DUMP_S = 4.0  # s: a clean-up longer than this prints the threads' stacks (launch
# escalates to SIGTERM after 5 s)
SIGNAL_SETTLE_S = 0.3  # s: how long a stray RuntimeError waits for a signal's shutdown


def run(node_factory: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Init rclpy, build the node, spin until Ctrl-C or shutdown, then clean up.

    A node whose constructor fails (bad parameter, missing model) logs one line and exits 1.

    :param node_factory: builds the node after ``rclpy.init``.
    :param args: command line (``sys.argv`` when None), ``--ros-args`` included.
    :return: process exit status.
    """
    # `kill -USR1 <pid>` prints every thread's Python stack to stderr (a node that hangs).
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=list(args) if args is not None else sys.argv)
    node: Node | None = None
    status = 0
    try:
        try:
            node = node_factory()
            rclpy.spin(node)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except (ValueError, RuntimeError) as exc:
            if rclpy.ok() and isinstance(exc, RuntimeError):
                # A SIGINT that lands while rclpy converts a message in C++ surfaces as a
                # pybind11 RuntimeError ("Unable to convert call argument ...") before the
                # signal handler has shut the context down (seen once at the end of a 150 s
                # live run): give the handler a moment, then decide.
                time.sleep(SIGNAL_SETTLE_S)
            if not rclpy.ok():
                # A signal shut the context down inside spin, or while the constructor was
                # still publishing (RCLError: context invalid): a normal stop.
                pass
            else:  # configuration errors: one clear line
                name = node.get_name() if node is not None else _node_name(node_factory)
                print(f"[{name}] fatal: {exc}", file=sys.stderr)
                status = 1
    except KeyboardInterrupt:  # the signal's KeyboardInterrupt, raised while handling the above
        pass
    finally:
        _quiet_signals()
        # A clean-up that hangs (seen rarely under load: a node that ignored SIGINT and SIGTERM
        # until launch killed it) prints every thread's stack once, to say where.
        faulthandler.dump_traceback_later(CLEANUP_DUMP_S, exit=False)
        if node is not None:
            node.destroy_node()
        _shutdown()
        # Re-armed, not cancelled: the interpreter's exit that follows is covered too.
        faulthandler.dump_traceback_later(CLEANUP_DUMP_S, exit=False)
    return status


def _node_name(factory: Callable[[], Node]) -> str:
    """``mapping_node`` for ``MappingNode``: the name a node whose constructor failed had."""
    cls = getattr(factory, "__name__", "")
    return re.sub(r"(?<!^)(?=[A-Z])", "_", cls).lower() or "esc node"


def _quiet_signals() -> None:
    """Signals during clean-up: rclpy's handlers (and their deferred-handler thread) are
    removed so nothing races the node's destruction; a second SIGINT (under `ros2 launch`
    Ctrl-C reaches a node twice, from the terminal and from the launcher) is ignored; SIGTERM,
    which a launcher sends when the clean-up takes too long, ends the process at once."""
    # A SIGINT that lands while the handlers change hands (uninstalling restores Python's
    # handler for a moment) raises KeyboardInterrupt here: that is the second Ctrl-C, and the
    # switch is simply done again.
    for _ in range(5):
        try:
            with contextlib.suppress(Exception):  # nothing installed (init failed)
                rclpy.signals.uninstall_signal_handlers()
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            return
        except KeyboardInterrupt:
            continue


def _shutdown() -> None:
    """``rclpy.try_shutdown()``, tolerating the SIGINT handler shutting the context down
    between its ok() check and its shutdown (seen as an intermittent exit 1 with 'rcl_shutdown
    already called' on Ctrl-C)."""
    try:
        rclpy.try_shutdown()
    except RuntimeError as exc:  # rclpy's RCLError derives from RuntimeError
        if "already called" not in str(exc):
            raise
