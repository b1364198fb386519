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
from rclpy.executors import (
    ExternalShutdownException,
    MultiThreadedExecutor,
    SingleThreadedExecutor,
)
from rclpy.node import Node

from esc.ros import entry

SIGNAL_SETTLE_S = 0.3  # s: how long a stray RuntimeError waits for a signal's shutdown


def run(node_factory: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Init rclpy, build the node, spin until Ctrl-C or shutdown, then clean up.

    A node whose constructor fails (bad parameter, missing model) logs one line and exits 1.

    :param node_factory: builds the node after ``rclpy.init``.
    :param args: command line (``sys.argv`` when None), ``--ros-args`` included.
    :return: process exit status.
    """
    return run_many([node_factory], args)


def run_many(node_factories: Sequence[Callable[[], Node]],
             args: Sequence[str] | None = None) -> int:
    """:func:`run` for several nodes in one process (``esc launch --one-process``): one rclpy
    context, a ``MultiThreadedExecutor`` with a thread per node (each node's callbacks stay
    in its own mutually exclusive group, as in its own process), one clean-up for all.

    :param node_factories: build the nodes after ``rclpy.init``, in this order.
    :param args: command line, ``--ros-args`` included: its parameter files and remaps apply
        to every node (the files' sections are keyed by node name).
    :return: process exit status (1 when a constructor failed: the others are destroyed).
    """
    # `kill -USR1 <pid>` prints every thread's Python stack to stderr (a node that hangs).
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    entry.started()  # the start phase's quiet stop ends; rclpy's handlers take over
    try:
        rclpy.init(args=list(args) if args is not None else sys.argv)
    except KeyboardInterrupt:  # Ctrl-C in the instant between the two
        return 0
    if entry.stop_deferred():  # Ctrl-C inside rclpy.init, maybe before its handlers were in
        _shutdown()
        return 0
    nodes: list[Node] = []
    executor: SingleThreadedExecutor | MultiThreadedExecutor | None = None
    status = 0
    building: Callable[[], Node] | None = None
    try:
        try:
            for building in node_factories:
                nodes.append(building())
            building = None
            # Executors of our own, not rclpy.spin's global one: shut down below, they let go
            # of the context, so the context (and the DDS participant with its shared-memory
            # segments) can be destroyed before the process exits.
            # A node that waits in one callback for what another takes asks for threads.
            threads = sum(int(getattr(n, "executor_threads", 1)) for n in nodes)
            executor = (SingleThreadedExecutor() if threads == 1
                        else MultiThreadedExecutor(num_threads=threads + 1))
            for node in nodes:
                executor.add_node(node)
            if not entry.stop_deferred():  # a stop while the nodes were built: no spin
                executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except (ValueError, RuntimeError) as exc:
            if rclpy.ok() and isinstance(exc, RuntimeError) and not entry.interrupted():
                # A SIGINT that lands while rclpy converts a message in C++ surfaces as a
                # pybind11 RuntimeError ("Unable to convert call argument ...") before the
                # signal handler has shut the context down (seen once at the end of a 150 s
                # live run): give the handler a moment, then decide.
                time.sleep(SIGNAL_SETTLE_S)
            if not rclpy.ok() or entry.interrupted():
                # A signal shut the context down inside spin, or while a constructor was
                # still publishing (RCLError: context invalid), or our SIGINT handler has
                # run and rclpy's deferred shutdown thread has not yet shut the context
                # down (it may take longer than the settle time on a loaded machine): a
                # normal stop either way.
                pass
            else:  # configuration errors: one clear line
                name = (_node_name(building) if building is not None
                        else ", ".join(n.get_name() for n in nodes))
                entry.say(f"[{name}] fatal: {exc}")
                status = 1
    except KeyboardInterrupt:  # the signal's KeyboardInterrupt, raised while handling the above
        pass
    finally:
        _quiet_signals()
        # A node executable's clean-up is bounded (esc.ros.entry.bound_cleanup): past
        # STOP_BOUND_S it says where it is in one line and exits on its own.
        names = [n.get_name() for n in nodes] or [_node_name(f) for f in node_factories[:1]]
        entry.bound_cleanup(", ".join(names))
        if executor is not None:
            entry.set_phase("shutting the executor down")
            executor.shutdown(timeout_sec=1.0)
        for node in nodes:
            entry.set_phase(f"destroying {node.get_name()}")
            node.destroy_node()
        entry.set_phase("shutting rclpy down")
        _shutdown()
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
