"""What a bench needs before its first run, checked before it starts anything.

A bench that loops over launches (``esc bench stop``, ``fuzz``, ``faults``, ``soak``,
``latency``, ``graph``) used to find a missing piece only when a run reached it: ``esc bench
stop --runs 6`` under a shell without the virtualenv's ``bin`` on ``PATH`` ran two ``esc
launch`` stops, then failed with "ros2 launch runs need the ros2 command" (issue 31). These
checks refuse at once, with what to do.
"""

from __future__ import annotations

import importlib.util
import os
import shutil

from esc.commands import UserError

SETUP_HINT = "run `make setup`, then `source scripts/env.sh` in this shell"


def need_graph(env: dict[str, str] | None = None, *, manager: bool = False) -> None:
    """The graph's node executables are in the ament index (and rclpy imports), as
    ``esc launch`` will look them up.

    :param manager: also esc_bringup's ``lifecycle_manager`` (``ros2 launch`` starts it).
    :raises UserError: naming the first one missing and the fix.
    """
    from esc import ament, launch

    if importlib.util.find_spec("rclpy") is None:
        raise UserError(f"rclpy is not importable: {SETUP_HINT}")
    specs = [*launch.GRAPH, *((launch.MANAGER,) if manager else ())]
    for spec in specs:
        try:
            ament.executable(spec.package, spec.executable, env)
        except ament.NotInstalledError as exc:
            raise UserError(f"{exc}: the workspace is not built or not sourced; "
                            f"{SETUP_HINT}") from None


def need_ros2(env: dict[str, str] | None = None) -> str:
    """The ``ros2`` command on ``PATH`` (ros2cli with ``ros2 launch``); its path.

    :raises UserError: no ``ros2`` command, with the fix.
    """
    path = (env if env is not None else os.environ).get("PATH")
    ros2 = shutil.which("ros2", path=path)
    if ros2 is None:
        raise UserError("ros2 launch runs need the ros2 command (make setup builds it from "
                        f"../shared/vendor when there is no system ROS): {SETUP_HINT}; or "
                        "use --launchers esc")
    return ros2


def need_psutil(command: str) -> None:
    """psutil imports (the benches read process trees and memory with it).

    :raises UserError: it does not, with the fix.
    """
    if importlib.util.find_spec("psutil") is None:
        raise UserError(f"{command} needs psutil: {SETUP_HINT}")
