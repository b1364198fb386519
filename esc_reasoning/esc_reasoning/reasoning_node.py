"""reasoning_node: commonsense prior tables for the current goal (paper section 3.2).

Subscribes ``/esc/goal``; on each new goal publishes an object table and a room table on
``/esc/prior`` (transient local, depth 2, so a planner that starts later gets both) and logs
their top entries. Tables come through the on-disk cache (a cached goal loads no model); the
backend is loaded on the first goal that misses the cache.

A goal that is empty or absurd, or a backend that fails (missing model folder, endpoint down,
unparsable answer), gives an error on ``/esc/status`` and the log; the last good tables stay
published and the node keeps running.
"""

from __future__ import annotations

from typing import Any

from std_msgs.msg import String

from esc.perception.prompts import with_goal
from esc.reasoning.backend import PriorError
from esc.reasoning.config import ReasoningConfig
from esc.reasoning.service import PriorResult, PriorService, check_goal, non_english
from esc.ros import convert
from esc.ros.lifecycle import ManagedNode
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces import msg as esc_msg

TOP_LOGGED = 3


def top_entries(result: PriorResult, n: int = TOP_LOGGED) -> str:
    """``'bathroom 1.00, bedroom 0.62, ...'``: the best ``n`` candidates."""
    pairs = sorted(zip(result.candidates, result.scores, strict=True), key=lambda p: -p[1])
    return ", ".join(f"{c} {s:.2f}" for c, s in pairs[:n])


class ReasoningNode(ManagedNode):
    """Scores how likely the goal is near each object and in each room. A lifecycle node
    (:mod:`esc.ros.lifecycle`)."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides). With
        ``autostart`` (the default) it configures and activates itself."""
        super().__init__("reasoning_node", **kwargs)

    def teardown(self) -> None:
        """Cleaned up: the model and the state go."""
        self.service = None  # type: ignore[assignment]
        self.__dict__.pop("status", None)  # its publisher is gone: errors go to the log

    def setup(self) -> None:
        """Configure: parameters, the prior backend (its model loads here), the publisher."""
        self.config = declare_config(self, ReasoningConfig)
        self.status = StatusReporter(self)
        self.service = PriorService(self.config)
        self._pub = self.create_publisher(esc_msg.PriorTable, "/esc/prior",
                                          pub_qos("/esc/prior"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        self.goal = ""  # the goal of the tables now published
        odd = non_english([*self.config.object_candidates, *self.config.room_candidates])
        loads_model = self.service.loads_model  # a language model, read from PRIORS
        if odd and loads_model:
            self.status.warn(f"candidates {', '.join(odd[:5])} are not English; the "
                             f"{self.config.backend} model reads English and will score them "
                             "poorly")
        if loads_model:
            self.service.warm_up()  # load the model while the graph starts
        self.status.ok(f"backend {self.config.backend!r}, waiting for a goal", phase="idle")

    def _on_goal(self, msg: String) -> None:
        try:
            goal = check_goal(msg.data)
        except PriorError as exc:
            self.status.error(f"ignored goal {msg.data[:40]!r}: {exc}; the last tables stay "
                              "published")
            return
        if goal == self.goal:
            return
        results = []
        try:
            for kind, cands in ((esc_msg.PriorTable.KIND_OBJECT, self.config.object_candidates),
                                (esc_msg.PriorTable.KIND_ROOM, self.config.room_candidates)):
                results.append(self.service.table(goal, list(with_goal(cands, "")), kind))
        except PriorError as exc:
            self.status.error(f"no prior for {goal!r} from {self.config.backend}: {exc}; the "
                              "last tables stay published", phase="error")
            return
        except Exception as exc:
            self.status.error(f"prior backend raised {type(exc).__name__}: {exc}",
                              phase="error")
            return
        stamp = self.get_clock().now().to_msg()
        for r in results:
            self._pub.publish(convert.prior_table_msg(r, stamp))
        self.goal = goal
        obj, room = results
        how = "from the cache" if all(r.cached for r in results) else (
            f"in {sum(r.seconds for r in results):.1f} s")
        self.status.ok(f"{goal!r} ({obj.backend}, {how}): rooms {top_entries(room)}; objects "
                       f"{top_entries(obj)}", phase="ready")


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_reasoning reasoning_node``."""
    return run(ReasoningNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
