"""Fixtures: an isolated ROS domain and rclpy context per test."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
from helpers import next_domain_id

# The ROS blocker of the core pass (see test/no_ros): never collected, never imported here.
collect_ignore = ["no_ros"]


@pytest.fixture
def domain_id() -> int:
    """A fresh ROS domain id for this test."""
    return next_domain_id()


@pytest.fixture
def ros_env(domain_id: int) -> dict[str, str]:
    """Environment for child processes of this test: its own domain, this host only."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture
def ros_context(domain_id: int) -> Iterator[object]:
    """An rclpy context of its own in the test's domain, shut down afterwards."""
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    yield ctx
    ctx.try_shutdown()


@pytest.fixture(autouse=True, scope="session")
def _prior_cache_in_tmp(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Tests (and the processes they start) never touch the user's prior cache."""
    old = os.environ.get("ESC_CACHE_DIR")
    os.environ["ESC_CACHE_DIR"] = str(tmp_path_factory.mktemp("prior-cache"))
    yield
    if old is None:
        os.environ.pop("ESC_CACHE_DIR", None)
    else:
        os.environ["ESC_CACHE_DIR"] = old


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark what a test needs from its fixtures, so ``-m "not graph"`` (no node processes) and
    ``-m "not ros"`` select meaningfully: ``ros_context`` → ``ros`` (rclpy in this process);
    ``ros_env`` → ``ros`` and ``graph`` (child processes on their own ROS domain)."""
    for item in items:
        names = set(getattr(item, "fixturenames", ()))
        if "ros_context" in names or "ros_env" in names:
            item.add_marker(pytest.mark.ros)
        if "ros_env" in names:
            item.add_marker(pytest.mark.graph)


@pytest.fixture
def room() -> Iterator[object]:
    """A bare 6 m x 4 m room at 160x120 (inner wall faces at x = 0.05 and 5.95, y = 0.05 and
    3.95), closed after the test (test_sim_world, test_actions)."""
    from test_navgrid import one_room_house

    from esc.sim.config import SimConfig
    from esc.sim.world import World

    w = World(SimConfig(image_width=160, image_height=120), one_room_house())
    yield w
    w.close()
