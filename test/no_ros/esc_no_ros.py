"""pytest plugin for the core pass of ``make test``: ``-p esc_no_ros -m "not ros"``.

With ``sitecustomize`` here hiding ROS, a module that imports ROS at module level cannot be
collected. This plugin skips collecting those that say so (``pytestmark = pytest.mark.ros``;
their tests run in the ROS pass, ``-m ros``) and the ROS adapters' own package (``esc.ros``),
and fails on any other that needs ROS, so that no test falls between the two passes.
"""

from __future__ import annotations

import re
from pathlib import Path

MARKED = re.compile(r"^pytestmark = \[?pytest\.mark\.ros\b", re.M)


def pytest_ignore_collect(collection_path: Path) -> bool | None:
    """Skip ``esc.ros`` and the test modules marked ``ros`` as a whole."""
    if "/src/esc/ros/" in collection_path.as_posix() + "/":
        return True
    if collection_path.suffix == ".py" and collection_path.name.startswith("test_") \
            and MARKED.search(collection_path.read_text(encoding="utf-8")):
        return True
    return None
