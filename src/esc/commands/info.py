"""``esc info``: versions, installed executables, reference tables."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from esc import __version__
from esc.commands import emit_json


def cmd_info(args: argparse.Namespace) -> int:
    from esc import ament, launch, topics

    if args.topics:
        print(topics.markdown_table())
        return 0
    if args.params:
        from esc.docs import parameters_markdown

        print(parameters_markdown())
        return 0
    info: dict[str, Any] = {"version": __version__, "python": sys.version.split()[0],
                            "executables": {}}
    for name in ("rclpy", "pybullet", "rosbags", "mcap", "numpy", "cv2", "torch"):
        try:
            mod = __import__(name)
            info[name] = str(getattr(mod, "__version__", "present"))
        except ImportError:
            info[name] = None
    for spec in launch.GRAPH:
        try:
            info["executables"][f"{spec.package}/{spec.executable}"] = str(
                ament.executable(spec.package, spec.executable))
        except ament.NotInstalledError:
            info["executables"][f"{spec.package}/{spec.executable}"] = None
    info["ros_domain_id"] = os.environ.get("ROS_DOMAIN_ID", "0")
    info["rmw"] = os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    info["fastdds_profile"] = os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE")
    info["topics"] = len(topics.TOPICS)
    for key, value in info.items():
        if key == "executables":
            print("executables:")
            for exe, path in value.items():
                print(f"  {exe:<36} {path or 'NOT INSTALLED (make build)'}")
        else:
            print(f"{key + ':':<17}{value}")
    if args.json:
        emit_json(info)
    return 0
