"""Point the ROS wheels' exported CMake files at this interpreter's include directories.

The PyPI wheels of ROS 2 Jazzy were built in a manylinux container; their
``share/*/cmake/*.cmake`` exports hard-code that container's Python and numpy include paths
(``/opt/python/cp311-cp311/...``), which do not exist here, so ``rosidl_generate_interfaces``
fails in CMake. This rewrites them to ``sysconfig``'s and numpy's include directories.
Idempotent: a second run finds nothing to change.

Usage: ``python scripts/patch_ros_wheels.py [PREFIX]`` (default: ``sys.prefix``).
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy


def main() -> int:
    prefix = Path(sys.argv[1] if len(sys.argv) > 1 else sys.prefix)
    py_inc = sysconfig.get_paths()["include"]
    np_inc = numpy.get_include()
    pattern = re.compile(r"/opt/python/cp3\d+-cp3\d+/(include/python3\.\d+|lib/python3\.\d+/"
                         r"site-packages/numpy/_core/include)")

    def repl(m: re.Match[str]) -> str:
        return py_inc if m.group(1).startswith("include") else np_inc

    changed = 0
    for path in (prefix / "share").glob("*/cmake/*.cmake"):
        text = path.read_text()
        new = pattern.sub(repl, text)
        if new != text:
            path.write_text(new)
            changed += 1
    print(f"patch_ros_wheels: {changed} CMake file(s) rewritten under {prefix / 'share'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
