"""Managed (lifecycle) nodes: configure, activate, deactivate, clean up.

Nav2-based robots bring their nodes up through the ROS 2 lifecycle (``unconfigured →
inactive → active``, driven by a lifecycle manager or ``ros2 lifecycle set``). A
:class:`ManagedNode` is a :class:`~esc.ros.guard.GuardedNode` and an ``rclpy`` lifecycle node:

* **configure** runs the node's :meth:`~ManagedNode.setup`: it reads and checks its parameters
  (``ros2 param set`` before configure takes effect), loads models and creates its publishers,
  subscriptions, timers and services. A ``ValueError`` (a bad parameter, a missing model)
  fails the transition with that reason and leaves the node unconfigured;
* **activate** opens the gate: the subscription and timer callbacks created in ``setup`` run
  from now on; before, each subscription keeps its newest messages (as many as its history
  depth), and those are delivered first, in the order they arrived;
* **deactivate** closes it and calls :meth:`~ManagedNode.stop_acting` (the planner stops the
  robot);
* **cleanup** destroys what ``setup`` created and calls :meth:`~ManagedNode.teardown` (models
  are freed);
* **shutdown** (from any state) does what deactivate and cleanup do.

With the parameter ``autostart`` (default true: ``ros2 run`` and the tests get a working node,
as before) the node configures and activates itself in its constructor, and a failed configure
raises the ``ValueError``: the executable prints its one fatal line and exits 1.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from esc.ros.guard import GuardedNode

AUTOSTART_HELP = ("Configure and activate at start (ros2 run, tests); false: wait in "
                  "unconfigured for a lifecycle manager or `ros2 lifecycle set`.")


class ManagedNode(GuardedNode, LifecycleNode):
    """A guarded lifecycle node; subclasses implement :meth:`setup` (and may implement
    :meth:`stop_acting` and :meth:`teardown`)."""

    def __init__(self, node_name: str, **kwargs: Any) -> None:
        self.managed_active = False
        self.configure_error = ""
        self._configure_exc: ValueError | None = None  # its type too (a FrameError)
        self._recording = False
        self._configured: list[Any] = []
        self._subscriptions_gated = 0
        # Per gated subscription: (arrival number, callback, arguments) of its newest messages,
        # as many as its history depth.
        self._held: dict[int, deque[tuple[int, Callable[..., Any], tuple[Any, ...]]]] = {}
        self._arrivals = 0
        super().__init__(node_name, **kwargs)
        autostart = self.declare_parameter(
            "autostart", True, ParameterDescriptor(description=AUTOSTART_HELP)).value
        if autostart:
            self._autostarting = True
            try:
                if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                    raise self._configure_exc or ValueError(self.configure_error
                                                            or "configure failed")
                self.trigger_activate()
            finally:
                self._autostarting = False

    # -- what a node provides ----------------------------------------------------------------
    def setup(self) -> None:
        """Read the parameters, load models, create publishers, subscriptions and timers.

        :raises ValueError: a parameter or model the node cannot run with (one line).
        """
        raise NotImplementedError

    def stop_acting(self) -> None:
        """Deactivated: stop whatever the node commands (nothing by default)."""

    def teardown(self) -> None:
        """Cleaned up: drop models and state (the entities are already destroyed)."""

    # -- entities created while configuring --------------------------------------------------
    def _gate(self, fn: Callable[..., Any], depth: int = 0) -> Callable[..., Any]:
        """``fn`` while active. While inactive a subscription (``depth`` > 0) keeps its
        newest ``depth`` messages, as a transient-local publisher keeps them for a late
        subscriber, and gets them on activation: a latched goal, the two prior tables or a
        map that arrived between configure and activate are not lost. They come in the order
        they arrived (a goal before the prior tables that answer it). A timer (``depth`` 0)
        keeps nothing."""
        key = self._subscriptions_gated
        if depth:
            self._subscriptions_gated += 1

        def gated(*args: Any) -> Any:
            if self.managed_active:
                return fn(*args)
            if depth:
                self._arrivals += 1
                self._held.setdefault(key, deque(maxlen=depth)).append(
                    (self._arrivals, fn, args))
            return None

        gated.__name__ = getattr(fn, "__name__", "callback")
        return gated

    def create_publisher(self, *args: Any, **kwargs: Any) -> Any:
        """As GuardedNode's; recorded for cleanup when created by :meth:`setup`."""
        return self._record(super().create_publisher(*args, **kwargs))

    def create_subscription(self, msg_type: Any, topic: str, callback: Callable[..., Any],
                            *args: Any, **kwargs: Any) -> Any:
        """As GuardedNode's; created by :meth:`setup`, it runs only while active."""
        if self._recording:
            qos = kwargs.get("qos_profile", args[0] if args else 1)
            depth = qos if isinstance(qos, int) else int(getattr(qos, "depth", 1) or 1)
            callback = self._gate(callback, depth=max(1, depth))
        return self._record(super().create_subscription(msg_type, topic, callback, *args,
                                                        **kwargs))

    def create_timer(self, timer_period_sec: float, callback: Any, *args: Any,
                     **kwargs: Any) -> Any:
        """As GuardedNode's; created by :meth:`setup`, it runs only while active."""
        if self._recording:
            callback = self._gate(callback)
        return self._record(super().create_timer(timer_period_sec, callback, *args, **kwargs))

    def create_service(self, *args: Any, **kwargs: Any) -> Any:
        """As GuardedNode's; recorded for cleanup when created by :meth:`setup`."""
        return self._record(super().create_service(*args, **kwargs))

    def create_client(self, *args: Any, **kwargs: Any) -> Any:
        """As rclpy's; recorded for cleanup when created by :meth:`setup`."""
        return self._record(super().create_client(*args, **kwargs))

    def _record(self, entity: Any) -> Any:
        if self._recording:
            self._configured.append(entity)
        return entity

    def _destroy_configured(self) -> None:
        self._held.clear()
        self._subscriptions_gated = 0
        from rclpy.client import Client
        from rclpy.publisher import Publisher
        from rclpy.service import Service
        from rclpy.subscription import Subscription
        from rclpy.timer import Timer

        for e in reversed(self._configured):
            if isinstance(e, Timer):
                self.destroy_timer(e)
            elif isinstance(e, Subscription):
                self.destroy_subscription(e)
            elif isinstance(e, Publisher):
                self.destroy_publisher(e)
            elif isinstance(e, Service):
                self.destroy_service(e)
            elif isinstance(e, Client):
                self.destroy_client(e)
        self._configured = []

    # -- transitions -------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Run :meth:`setup`; a ``ValueError`` fails the transition with its reason."""
        self._recording = True
        try:
            self.setup()
        except ValueError as exc:
            self.configure_error, self._configure_exc = str(exc), exc
            self._recording = False
            self._destroy_configured()
            if not getattr(self, "_autostarting", False):  # autostart: the fatal line says it
                self.get_logger().error(f"configure failed: {exc}")
            return TransitionCallbackReturn.FAILURE
        finally:
            self._recording = False
        self.configure_error = ""
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Open the gate; each subscription's newest message held while inactive comes
        first, in the order those messages arrived."""
        self.managed_active = True
        held, self._held = self._held, {}
        for _arrival, fn, args in sorted((h for q in held.values() for h in q),
                                         key=lambda h: h[0]):
            fn(*args)
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Close the gate and stop acting."""
        self.managed_active = False
        self.stop_acting()
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Destroy what :meth:`setup` created; free models."""
        self._destroy_configured()
        self.teardown()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """From any state: stop acting, then clean up."""
        if self.managed_active:
            self.managed_active = False
            self.stop_acting()
        self._destroy_configured()
        self.teardown()
        return TransitionCallbackReturn.SUCCESS
