"""reasoning_node: commonsense prior tables for the current goal.

Subscribes ``/esc/goal``; on each new goal publishes an object table and a room table on
``/esc/prior`` (transient local, depth 2, so a planner that starts later gets both).

Only the ``uniform`` backend (no commonsense) exists yet; the language-model backends report an
error on ``/esc/status`` and publish nothing.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from std_msgs.msg import String

from esc.perception.prompts import normalise_phrase, with_goal
from esc.reasoning.config import ReasoningConfig
from esc.reasoning.uniform import uniform_scores
from esc.ros.node import run
from esc.ros.params import declare_config
from esc.ros.qos import pub_qos, sub_qos
from esc.ros.status import StatusReporter
from esc_interfaces.msg import PriorTable

PROMPT_VERSION = "uniform-1"


class ReasoningNode(Node):
    """Scores how likely the goal is near each object and in each room."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; ``kwargs`` go to ``rclpy.node.Node`` (context, overrides)."""
        super().__init__("reasoning_node", **kwargs)
        self.config = declare_config(self, ReasoningConfig)
        self.status = StatusReporter(self)
        self._pub = self.create_publisher(PriorTable, "/esc/prior", pub_qos("/esc/prior"))
        self.create_subscription(String, "/esc/goal", self._on_goal, sub_qos("/esc/goal"))
        self._goal = ""
        self.status.ok(f"backend {self.config.backend!r}, waiting for a goal", phase="idle")

    def _on_goal(self, msg: String) -> None:
        goal = normalise_phrase(msg.data)
        if not goal:
            self.status.error("ignored an empty goal; the last tables stay published")
            return
        if goal == self._goal:
            return
        if self.config.backend != "uniform":
            self.status.error(f"backend {self.config.backend!r} is not implemented yet; "
                              "no tables for this goal", phase="error")
            return
        self._goal = goal
        for kind, cands in ((PriorTable.KIND_OBJECT, self.config.object_candidates),
                            (PriorTable.KIND_ROOM, self.config.room_candidates)):
            labels = list(with_goal(cands, "")) if kind == PriorTable.KIND_ROOM else [
                c for c in with_goal(cands, "") if c != goal]
            table = PriorTable()
            table.header.stamp = self.get_clock().now().to_msg()
            table.goal, table.kind = goal, kind
            table.labels = labels
            table.scores = uniform_scores(labels).tolist()
            table.backend, table.model, table.prompt_version = "uniform", "", PROMPT_VERSION
            self._pub.publish(table)
        self.status.ok(f"published uniform object and room tables for {goal!r}",
                       phase="ready")


def main(args: list[str] | None = None) -> int:
    """``ros2 run esc_reasoning reasoning_node``."""
    return run(ReasoningNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
