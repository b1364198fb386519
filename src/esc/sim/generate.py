"""Drawing a house of a generator profile (:data:`~esc.sim.house.PROFILES`) from its seed."""

from __future__ import annotations

import numpy as np

from esc.sim import small
from esc.sim.catalog import Catalog, load_catalog
from esc.sim.house import GENERATOR_VERSION, PROFILES, House, build_walls, check_profile
from esc.sim.navgrid import NavGrid


def generate_house(seed: int, catalog: Catalog | None = None, max_attempts: int = 20,
                   profile: str = "small") -> House:
    """Generate the house of ``seed`` with the generator ``profile`` (:data:`PROFILES`).

    A candidate whose free space does not connect every room (furniture in the way) is
    discarded and the next candidate of the same seed's stream is drawn, so the result still
    depends on ``seed`` and ``profile`` alone.

    :raises ValueError: for a negative seed or an unknown profile.
    :raises RuntimeError: when no connected candidate was found (never seen in practice).
    """
    if seed < 0:
        raise ValueError(f"house seed must be >= 0, got {seed}")
    check_profile(profile)

    cat = catalog or load_catalog()
    if profile == "home":
        from esc.sim.home import layout_and_furnish

        rng = np.random.default_rng([PROFILES["home"], seed, 7])
        for attempt in range(1, max_attempts + 1):
            rooms, doors, objects, w, h = layout_and_furnish(rng, cat)
            house = House(seed, rooms, doors, build_walls(rooms, doors), objects, (w, h),
                          version=PROFILES["home"], attempts=attempt, profile="home")
            if NavGrid.from_house(house).rooms_connected():
                return house
        raise RuntimeError(f"no connected home for seed {seed} in {max_attempts} attempts")
    rng = np.random.default_rng([GENERATOR_VERSION, seed])
    for attempt in range(1, max_attempts + 1):
        types = small.room_types(rng, cat)
        rooms, doors, w, h = small.layout(rng, cat, types)
        walls = build_walls(rooms, doors)
        objects = small.furnish(rng, cat, rooms, doors)
        house = House(seed, rooms, doors, walls, objects, (w, h), attempts=attempt)
        if NavGrid.from_house(house).rooms_connected():
            return house
    raise RuntimeError(f"no connected house for seed {seed} in {max_attempts} attempts")
