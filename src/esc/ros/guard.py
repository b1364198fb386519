"""A node whose callbacks never take its process down.

rclpy lets an exception raised in a subscription, timer or service callback escape from
``spin``: one malformed message that a conversion did not foresee (an ``OverflowError`` from a
quaternion of 1e308, found by fuzzing) ends the node, and the launcher then stops the graph.
:class:`GuardedNode` wraps every callback the node registers: an exception is counted
(``callback_error`` in the node's drops), reported as one rate-limited ERROR line on
``/esc/status`` naming the callback, and the message is dropped; the node goes on.
``KeyboardInterrupt`` and ``SystemExit`` are not caught.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rclpy.node import Node

from esc.ros.entry import say


class GuardedNode(Node):
    """``rclpy.node.Node`` with guarded subscription, timer and service callbacks.

    It also counts what it publishes per topic (:attr:`published`) and logs the counts when
    it is destroyed (``published: /topic=n, ...``): the publishers' side of a recording's
    message budget (``esc bench soak``).
    """

    published: dict[str, int]

    def create_publisher(self, msg_type: Any, topic: str, *args: Any, **kwargs: Any) -> Any:
        """As rclpy's; the publisher counts its messages in :attr:`published`."""
        pub = super().create_publisher(msg_type, topic, *args, **kwargs)
        if not hasattr(self, "published"):
            self.published = {}
        name = pub.topic_name
        self.published.setdefault(name, 0)
        publish = pub.publish

        def counted(msg: Any) -> None:
            publish(msg)
            self.published[name] += 1

        pub.publish = counted  # type: ignore[method-assign]
        return pub

    def destroy_node(self) -> None:
        """Log the publication counts, then destroy the node."""
        counts = getattr(self, "published", {})
        if counts:
            line = "published: " + ", ".join(f"{t}={n}" for t, n in sorted(counts.items()))
            if self.context.ok():
                self.get_logger().info(line)
            else:  # shut down by a signal: the logger could not reach /rosout any more
                say(f"[INFO] [{self.get_name()}]: {line}")
        super().destroy_node()

    def _guard(self, fn: Callable[..., Any], where: str, service: bool = False
               ) -> Callable[..., Any]:
        def guarded(*args: Any) -> Any:
            try:
                return fn(*args)
            except Exception as exc:  # the point: nothing a callback raises ends the node
                frames = traceback.extract_tb(exc.__traceback__)
                at = f" at {Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else ""
                line = (f"{where} raised {type(exc).__name__}{at}: {str(exc)[:200]}; dropped, "
                        "the node goes on")
                status = getattr(self, "status", None)
                if status is not None:
                    status.stats.drop("callback_error")
                    status.error(line)
                else:
                    self.get_logger().error(line)
                return args[1] if service and len(args) > 1 else None  # the empty response

        return guarded

    def create_subscription(self, msg_type: Any, topic: str, callback: Callable[..., Any],
                            *args: Any, **kwargs: Any) -> Any:
        """As rclpy's, with ``callback`` guarded."""
        return super().create_subscription(msg_type, topic,
                                           self._guard(callback, f"the {topic} callback"),
                                           *args, **kwargs)

    def create_timer(self, timer_period_sec: float, callback: Any, *args: Any,
                     **kwargs: Any) -> Any:
        """As rclpy's, with ``callback`` guarded."""
        name = getattr(callback, "__name__", "a")
        return super().create_timer(timer_period_sec, self._guard(callback, f"timer {name}"),
                                    *args, **kwargs)

    def create_service(self, srv_type: Any, srv_name: str, callback: Callable[..., Any],
                       *args: Any, **kwargs: Any) -> Any:
        """As rclpy's, with ``callback`` guarded (an exception answers the empty response)."""
        return super().create_service(srv_type, srv_name,
                                      self._guard(callback, f"service {srv_name}", True),
                                      *args, **kwargs)
