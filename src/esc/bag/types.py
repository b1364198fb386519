"""Message definitions for bags: the Jazzy standard set plus any installed package's ``.msg``.

``rosbags`` ships the definitions of the standard Jazzy messages; the project's own
(``esc_interfaces``) and any other installed package's definitions are read from
``<prefix>/share/<pkg>/msg/*.msg`` through the ament index, so the recorder writes the real
schema of every type it meets.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from esc import ament
from esc.bag.errors import BagError

_SOURCE_MSGS = Path(__file__).resolve().parents[2] / "esc_interfaces" / "msg"


def _msg_dir(package: str) -> Path | None:
    try:
        d = ament.share_dir(package) / "msg"
    except ament.NotInstalledError:
        d = _SOURCE_MSGS if package == "esc_interfaces" else Path("/nonexistent")
    return d if d.is_dir() else None


def _register_package(store: Typestore, package: str) -> bool:
    d = _msg_dir(package)
    if d is None:
        return False
    defs: dict[str, Any] = {}
    for f in sorted(d.glob("*.msg")):
        defs.update(get_types_from_msg(f.read_text(), f"{package}/msg/{f.stem}"))
    store.register(defs)
    return True


def typestore(extra_packages: tuple[str, ...] = ("esc_interfaces",)) -> Typestore:
    """A typestore with the Jazzy standard messages and ``extra_packages``' definitions."""
    store = get_typestore(Stores.ROS2_JAZZY)
    for pkg in extra_packages:
        _register_package(store, pkg)
    return store


def recorded_typestore(definitions: Iterable[tuple[str, str]]) -> Typestore:
    """A typestore for reading a recorded bag: the Jazzy standard messages, then each
    ``(msgtype, definition)`` the bag stored (``ros2msg`` text, nested types included), so a
    bag recorded before a message of ours gained a field still decodes as it was written.
    A stored definition that disagrees with a standard message's is left out (the standard
    one decodes it); types with no stored definition come from the ament index on demand
    (:func:`ensure_type`)."""
    from rosbags.typesys.base import TypesysError

    store = get_typestore(Stores.ROS2_JAZZY)
    for msgtype, text in definitions:
        if not text or msgtype in store.fielddefs:
            continue
        types = get_types_from_msg(text, msgtype)
        for name, desc in types.items():
            try:
                store.register({name: desc})
            except TypesysError:
                continue  # a standard type defined otherwise: keep the standard one
    return store


def ensure_type(store: Typestore, msgtype: str) -> None:
    """Register ``msgtype``'s package from the ament index when the store lacks it.

    :param msgtype: ``pkg/msg/Name``.
    :raises BagError: when no definition can be found.
    """
    if msgtype in store.fielddefs:
        return
    pkg = msgtype.split("/", 1)[0]
    if not _register_package(store, pkg) or msgtype not in store.fielddefs:
        raise BagError(f"no message definition for type {msgtype!r} (is {pkg} installed?)")
