"""The ``find_object`` action server of planner_node (``esc_interfaces/action/FindObject``).

A goal names the object to find (:func:`esc.goals.parse_goal`: an empty or absurd name is
refused). An accepted goal starts the search (:meth:`FindObjectHooks.start_search`), sends
feedback every :data:`FEEDBACK_PERIOD_S` of wall time (phase, path so far, steps, current
target, Nav2's distance remaining) and returns the result when the search ends
(:meth:`FindObjectServer.finish`: success when the robot stopped at the goal). A cancel is
always accepted: the robot stops (:meth:`FindObjectHooks.cancel_search`) and the result says
``cancelled``. The node implements :class:`FindObjectHooks`.
"""

from __future__ import annotations

from typing import Any, Protocol

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future

from esc.goals import GoalError, parse_goal
from esc.planner.outcome import StopReason
from esc.planner.search import Progress
from esc.ros import convert
from esc_interfaces import action as esc_action

FEEDBACK_PERIOD_S = 0.2  # wall time between two feedback messages


class FindObjectHooks(Protocol):
    """What :class:`FindObjectServer` asks of the node."""

    def start_search(self, name: str) -> None:
        """Start the search for ``name`` (a parsed goal)."""

    def cancel_search(self) -> None:
        """The client cancelled: end the search and stop the robot."""

    def search_progress(self) -> Progress:
        """Where the search stands now."""

    def refuse_goal(self, line: str) -> None:
        """A goal was refused for the reason in ``line``: say it."""


class FindObjectServer:
    """The action server, created on ``node`` under the name ``find_object``.

    :param node: the node that serves it.
    :param hooks: the node's side.
    :param frame_id: the frame of the feedback's target (``map_frame``).
    """

    def __init__(self, node: Node, hooks: FindObjectHooks, frame_id: str) -> None:
        self._node = node
        self._hooks = hooks
        self._frame_id = frame_id
        self._result: Future | None = None
        self._server = ActionServer(node, esc_action.FindObject, "find_object", self._execute,
                                    goal_callback=self._accept, cancel_callback=self._cancel)

    def finish(self, reason: str) -> None:
        """The search ended for ``reason``: the running goal, if any, gets its result."""
        if self._result is not None and not self._result.done():
            self._result.set_result(reason)

    def destroy(self) -> None:
        """Remove the action server."""
        self._server.destroy()

    def _accept(self, request: Any) -> GoalResponse:
        try:
            parse_goal(request.object_name)
        except GoalError as exc:
            self._hooks.refuse_goal(f"find_object refused: {exc}")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _cancel(self, _handle: Any) -> CancelResponse:
        return CancelResponse.ACCEPT

    async def _execute(self, handle: Any) -> Any:
        self._hooks.start_search(parse_goal(handle.request.object_name))
        self._result = Future()
        while not self._result.done():
            p = self._hooks.search_progress()
            if handle.is_cancel_requested:
                self._hooks.cancel_search()
                handle.canceled()
                return convert.find_object_result(False, StopReason.CANCELLED,
                                                  p.path_length_m, p.steps)
            handle.publish_feedback(convert.find_object_feedback(
                p.phase, p.path_length_m, p.steps, p.target_xy, p.distance_remaining_m,
                self._frame_id))
            await sleep(self._node, FEEDBACK_PERIOD_S)
        reason: str = self._result.result()
        handle.succeed()
        p = self._hooks.search_progress()
        return convert.find_object_result(reason == StopReason.AT_GOAL, reason,
                                          p.path_length_m, p.steps, p.goal_xy)


async def sleep(node: Node, seconds: float) -> None:
    """Yield to the executor for ``seconds`` of wall time inside a coroutine callback (a
    steady timer: simulated time stands still in lockstep once the robot has stopped)."""
    fut: Future = Future()
    timer = node.create_timer(seconds, lambda: fut.done() or fut.set_result(True),
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
    try:
        await fut
    finally:
        node.destroy_timer(timer)
