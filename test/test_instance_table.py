"""The simulated detector's instance table is checked before it replaces the latched one
(esc.decode.instance_table; issue 31): a malformed table whose arrays happened to have equal
lengths, an empty one, was accepted during ``esc bench fuzz`` and the detector found nothing
for the rest of the episode. Literal messages; no ROS needed."""

from __future__ import annotations

import random
from types import SimpleNamespace
from typing import Any

import pytest

from esc.decode import ConversionError, instance_table

# esc.ros.fuzz.STRINGS, the fuzzer's hostile strings (esc.ros is hidden from these core tests)
STRINGS = ("", "x" * 100_000, "\u202e\u0000\ufffd\U0001f6bd🚽", "/map", "base link",
           "\x1b[31m\n\t", "toilet\x00", "123", " ", "zebra-unicorn",
           "../../../../etc/passwd", "é" * 300)


def _table(ids: list[int], cats: list[str], rooms: list[str], types: list[str],
           seed: int = 7) -> Any:
    return SimpleNamespace(ids=ids, categories=cats, rooms=rooms, room_types=types,
                           house_seed=seed)


def test_a_house_table_is_read_by_instance_id() -> None:
    t = _table([2, 9, 5000], ["sofa", "bed", "floor"], ["living_1", "bedroom_1", "living_1"],
               ["living room", "bedroom", "living room"])
    cats, types, rooms = instance_table(t)
    assert cats == {2: "sofa", 9: "bed", 5000: "floor"}
    assert types[2] == "living room" and rooms[9] == "bedroom_1"


@pytest.mark.parametrize(("table", "reason"), [
    (_table([], [], [], []), "no instances"),
    (_table([1, 2], ["bed"], ["r"], ["bedroom"]), "2 ids but 1 categories"),
    (_table([1, 1], ["bed", "sofa"], ["r", "r"], ["t", "t"]), "1 repeated ids"),
    (_table([1], [""], ["r"], ["t"]), "category name ''"),
    (_table([1], [" "], ["r"], ["t"]), "category name ' '"),
    (_table([1], ["bed"], ["toilet\x00"], ["t"]), "room name"),
    (_table([1], ["bed"], ["r"], ["x" * 100_000]), "room type name"),
    (_table([1], ["\x1b[31m\n\t"], ["r"], ["t"]), "category name"),
    (_table([1], ["bed"], ["r"], ["t"], seed=-1), "house seed -1"),
    (_table([1], ["bed"], ["r"], ["t"], seed=2**63 - 1), "house seed"),
])
def test_a_malformed_table_is_refused_with_its_reason(table: Any, reason: str) -> None:
    with pytest.raises(ConversionError) as err:
        instance_table(table)
    assert reason in str(err.value)


def test_no_equal_length_table_drawn_from_the_fuzzers_strings_is_accepted() -> None:
    """What the fuzzer sends (its strings, array lengths 0, 1, 2 and 7) when all
    four arrays have one length: refused, but for tables made only of harmless names."""
    rng = random.Random(0)
    harmless = {"/map", "base link", "123", "zebra-unicorn", "é" * 300, "../../../../etc/passwd"}
    accepted = 0
    for _ in range(2000):
        n = rng.choice((0, 1, 2, 7))
        names = [[rng.choice(STRINGS) for _ in range(n)] for _ in range(3)]
        t = _table(list(range(n)), *names, seed=rng.choice((0, 7, -1, 2**31)))
        try:
            instance_table(t)
        except ConversionError:
            continue
        accepted += 1
        assert n > 0 and all(x in harmless for names_ in names for x in names_)
    assert accepted < 100  # most junk is refused; what passes is printable text
