"""Object and room prompts of the paper's appendix A.1, and GLIP-style prompt strings."""

from __future__ import annotations

from collections.abc import Iterable

# MP3D goal categories, which the paper also uses as its common indoor objects for MP3D/HM3D.
MP3D_OBJECTS: tuple[str, ...] = (
    "chair", "table", "picture", "cabinet", "cushion", "sofa", "bed", "chest_of_drawers",
    "plant", "sink", "toilet", "stool", "towel", "tv_monitor", "shower", "bathtub", "counter",
    "fireplace", "gym_equipment", "seating", "clothes",
)
ROOMS: tuple[str, ...] = (
    "bedroom", "living room", "bathroom", "kitchen", "dining room", "office room", "gym",
    "lounge", "laundry room",
)
# GLIP threshold of the paper (appendix A.1), for objects and rooms.
THRESHOLD = 0.61


def normalise_phrase(phrase: str) -> str:
    """Lower-case, strip, and collapse white space; underscores stay (``tv_monitor``)."""
    return " ".join(phrase.strip().lower().split())


def with_goal(objects: Iterable[str], goal: str) -> tuple[str, ...]:
    """The object phrases with ``goal`` appended when it is not among them (open vocabulary).

    >>> with_goal(("chair", "table"), "Couch")
    ('chair', 'table', 'couch')
    >>> with_goal(("chair", "table"), "table")
    ('chair', 'table')
    """
    phrases = tuple(normalise_phrase(o) for o in objects if normalise_phrase(o))
    g = normalise_phrase(goal)
    return phrases if not g or g in phrases else (*phrases, g)


def prompt_string(phrases: Iterable[str]) -> str:
    """Phrases joined GLIP-style: ``'cabinet. chair. table.'``.

    >>> prompt_string(["cabinet", "chair", "table"])
    'cabinet. chair. table.'
    """
    return " ".join(f"{p}." for p in phrases)
