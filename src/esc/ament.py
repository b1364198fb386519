"""Find installed ROS packages and executables through the ament resource index.

This is what ``ros2 run PKG EXE`` does, without ros2cli: a package is installed under a prefix
of ``AMENT_PREFIX_PATH`` when ``<prefix>/share/ament_index/resource_index/packages/<pkg>``
exists, and its executables live in ``<prefix>/lib/<pkg>/``.
"""

from __future__ import annotations

import os
from pathlib import Path


class NotInstalledError(LookupError):
    """A package or executable that is not in the ament index."""


def prefixes(env: dict[str, str] | None = None) -> list[Path]:
    """The ament prefixes, in search order (first wins)."""
    value = (env if env is not None else os.environ).get("AMENT_PREFIX_PATH", "")
    return [Path(p) for p in value.split(os.pathsep) if p]


def package_prefix(package: str, env: dict[str, str] | None = None) -> Path:
    """Prefix under which ``package`` is installed.

    :raises NotInstalledError: when no prefix has the package's marker.
    """
    for prefix in prefixes(env):
        if (prefix / "share" / "ament_index" / "resource_index" / "packages" / package).is_file():
            return prefix
    raise NotInstalledError(
        f"package {package!r} is not in the ament index (AMENT_PREFIX_PATH="
        f"{os.pathsep.join(map(str, prefixes(env))) or '<unset>'}); build with 'make build' and "
        "source scripts/env.sh"
    )


def executable(package: str, name: str, env: dict[str, str] | None = None) -> Path:
    """Path of ``ros2 run``'s executable ``name`` of ``package``.

    :raises NotInstalledError: when the package or the executable is missing.
    """
    path = package_prefix(package, env) / "lib" / package / name
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise NotInstalledError(f"package {package!r} has no executable {name!r} ({path})")
    return path


def share_dir(package: str, env: dict[str, str] | None = None) -> Path:
    """``share/<package>`` of an installed package."""
    return package_prefix(package, env) / "share" / package
