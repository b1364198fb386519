"""The home profile (houses arranged like real homes) and the calibrated oracle measured on it.

Every guarantee is checked on a fixed set of seeds outside every split; the figures in the
assertions are the generator's documented rules (docs/sim.md), not measured results.
"""

from __future__ import annotations

import numpy as np
import pytest

from esc.sim.cooccurrence import ORACLE_SEEDS, calibrated, estimate, table_from_counts
from esc.sim.episodes import SPLITS
from esc.sim.generate import generate_house
from esc.sim.house import House, ObjectInstance
from esc.sim.navgrid import NavGrid

SEEDS = list(range(60_000, 60_024))
HOUSES = {s: generate_house(s, profile="home") for s in SEEDS}


def _gap(a: ObjectInstance, b: ObjectInstance) -> float:
    """Distance between two footprints (0 when they touch), metres."""
    (ax0, ay0, _), (ax1, ay1, _) = a.bounds
    (bx0, by0, _), (bx1, by1, _) = b.bounds
    return float(np.hypot(max(0.0, max(ax0, bx0) - min(ax1, bx1)),
                          max(0.0, max(ay0, by0) - min(ay1, by1))))


def _in(h: House, room: str, category: str) -> list[ObjectInstance]:
    return [o for o in h.objects if o.room == room and o.category == category]


def test_seed_sets_are_disjoint() -> None:
    used = {s for spec in SPLITS.values() if spec.profile == "home" for s in spec.seeds}
    assert not used & set(ORACLE_SEEDS) and not used & set(SEEDS)
    assert not set(SEEDS) & set(ORACLE_SEEDS)


def test_same_seed_same_home_and_profiles_differ() -> None:
    assert generate_house(60_000, profile="home").to_json() == HOUSES[60_000].to_json()
    assert generate_house(60_000).digest() != HOUSES[60_000].digest()
    assert '"profile":"home"' in HOUSES[60_000].to_json()
    with pytest.raises(ValueError, match="unknown house profile"):
        generate_house(1, profile="castle")


@pytest.mark.parametrize("seed", SEEDS)
def test_functional_groups(seed: int) -> None:
    h = HOUSES[seed]
    rooms = {r.name: r for r in h.rooms}
    for r in h.rooms:
        if r.type == "bathroom":  # toilet and sink together, within 0.5 m
            toilets, sinks = _in(h, r.name, "toilet"), _in(h, r.name, "sink")
            assert toilets and sinks, r.name
            assert min(_gap(toilets[0], s) for s in sinks) <= 0.5
        if r.type == "bedroom" and not r.name.endswith("_l"):  # a nightstand by the bed
            beds = _in(h, r.name, "bed")
            assert beds, r.name
            assert any(_gap(beds[0], t) <= 0.2 for t in _in(h, r.name, "table"))
        if r.type == "kitchen":  # stools at the counter
            counters, stools = _in(h, r.name, "counter"), _in(h, r.name, "stool")
            assert counters and stools
            assert any(_gap(counters[0], s) <= 0.6 for s in stools)
        if r.type == "dining room":
            assert _in(h, r.name, "table")
    assert set(rooms)  # every house has rooms


def test_tv_faces_the_sofa_in_most_living_rooms() -> None:
    """ProcTHOR's television-sofa group: the sofa 1.99-2.23 m from the TV stand."""
    hits = 0
    for h in HOUSES.values():
        living = next(r for r in h.rooms if r.type == "living room")
        tvs, sofas = _in(h, living.name, "tv_monitor"), _in(h, living.name, "sofa")
        hits += any(1.4 <= float(np.hypot(t.center[0] - s.center[0], t.center[1] - s.center[1]))
                    <= 2.7 for t in tvs for s in sofas)
    assert hits >= 0.7 * len(HOUSES)


@pytest.mark.parametrize("seed", SEEDS)
def test_adjacency_grammar(seed: int) -> None:
    h = HOUSES[seed]
    types = {r.name: r.type for r in h.rooms}
    links = [set(d.rooms) for d in h.doors]
    hall = next(r for r in h.rooms if r.type == "hallway")
    for r in h.rooms:
        mine = [d for d in h.doors if r.name in d.rooms]
        if r.type == "bathroom":  # one door, into a hallway or a bedroom
            assert len(mine) == 1
            other = next(n for n in mine[0].rooms if n != r.name)
            assert types[other] in ("hallway", "bedroom")
        if r.type in ("living room", "kitchen", "dining room"):  # public rooms: the west block
            assert r.rect[2] <= hall.rect[0] + 1e-6
        if r.type == "bedroom":  # private rooms: off the hallway, deeper in
            assert r.rect[0] >= hall.rect[0] - 1e-6
    kitchen = next(r.name for r in h.rooms if r.type == "kitchen")
    dining = next(r.name for r in h.rooms if r.type == "dining room")
    assert {kitchen, dining} in links  # the kitchen is next to the dining room
    living = next(r.name for r in h.rooms if r.type == "living room")
    assert {living, hall.name} in links  # the spine starts at the public rooms
    assert NavGrid.from_house(h).rooms_connected()


def test_open_plan_and_l_shapes_occur() -> None:
    open_plan = l_shaped = 0
    for h in HOUSES.values():
        rooms = {r.name: r for r in h.rooms}
        for d in h.doors:
            a, b = (rooms[n] for n in d.rooms)
            full = d.width_m >= 2.5
            open_plan += full and {a.type, b.type} == {"dining room", "living room"}
        l_shaped += any(r.name.endswith("_l") for r in h.rooms)
    assert open_plan >= 4 and l_shaped >= 4


def test_size_is_hm3d_like() -> None:
    floor = [float(NavGrid.from_house(h).navigable.sum()) * 0.05 ** 2 for h in HOUSES.values()]
    rooms = [h.room_count() for h in HOUSES.values()]
    assert 90 <= np.mean(floor) <= 130, np.mean(floor)
    assert 10 <= np.mean(rooms) <= 14 and min(rooms) >= 8


# -- the calibrated oracle ----------------------------------------------------------------
def _independent(house: House, nav: NavGrid, rng: np.random.Generator
                 ) -> list[tuple[str, float, float, str]]:
    """25 'markers' per house at uniformly random navigable points: independent of all."""
    ii, jj = np.nonzero(nav.navigable)
    pick = rng.choice(ii.size, size=25, replace=False)
    xs, ys = nav.to_world(ii[pick], jj[pick])
    out = []
    for x, y in zip(xs.tolist(), ys.tolist(), strict=True):
        room = house.room_at(x, y)
        out.append(("marker", x, y, room.name if room else "none"))
    return out


@pytest.fixture(scope="module")
def oracle_counts():  # type: ignore[no-untyped-def]
    return estimate(SEEDS, profile="home", extra=_independent)


def test_calibrated_oracle_is_neutral_for_an_independent_object(oracle_counts) -> None:  # type: ignore[no-untyped-def]
    table = table_from_counts(oracle_counts)
    for goal in ("toilet", "bed", "sofa", "sink", "table"):
        assert table[goal]["object"]["marker"] == pytest.approx(0.5, abs=0.12), goal


def test_calibrated_oracle_favours_functional_partners(oracle_counts) -> None:  # type: ignore[no-untyped-def]
    table = table_from_counts(oracle_counts)
    assert table["toilet"]["object"]["sink"] > 0.7
    assert table["sink"]["object"]["toilet"] > 0.6
    assert table["bed"]["object"]["table"] > 0.6  # the nightstand
    assert table["stool"]["object"]["counter"] > 0.7
    assert table["toilet"]["object"]["sofa"] < 0.45  # never in one room (n small: shrunk)
    assert table["toilet"]["room"]["bathroom"] > 0.7 > 0.3 > table["toilet"]["room"]["kitchen"]


def test_calibrated_score_construction() -> None:
    assert calibrated(5, 50, 100, 1000) == 0.5  # p = p0
    assert calibrated(0, 10_000, 100, 1000) < 0.01  # never near it
    assert 0.5 < calibrated(2, 4, 1, 10) < calibrated(200, 400, 1, 10) < 1


def test_packaged_oracle_table_and_backends() -> None:
    from esc.reasoning.backend import PRIORS
    from esc.reasoning.config import ReasoningConfig
    from esc.reasoning.oracle import load_oracle_table

    doc = load_oracle_table()
    assert doc["profile"] == "home" and doc["houses"] == 600
    assert doc["seeds"] == [ORACLE_SEEDS.start, ORACLE_SEEDS.stop - 1]
    oracle = PRIORS.get("oracle").from_config(ReasoningConfig())
    s = oracle.score("toilet", ["sink", "sofa", "spaceship"], "object")
    assert s[0] > 0.5 > s[1] and s[2] == 0.5  # an unknown label says nothing
    assert oracle.score("toilet", ["bathroom", "kitchen"], "room")[0] > 0.7
    weights = PRIORS.get("oracle-weights").from_config(ReasoningConfig())
    assert weights.score("toilet", ["sink"], "object")[0] == 1.0


def test_every_split_house_fits_its_profiles_map_window() -> None:
    """The evaluators' 40 m map window per profile (MAP_ORIGIN_M) holds every house of every
    split: nothing of a house lies off the map (home: 2 m to spare; the small profile's
    houses reach 19.4 m, within the default window's 20)."""
    from esc.sim.episodes import load_split
    from esc.sim.generate import generate_house
    from esc.sim.house import MAP_ORIGIN_M, MAP_SIZE_M
    for name, spec in SPLITS.items():
        ox, oy = MAP_ORIGIN_M[spec.profile]
        margin = 2.0 if spec.profile == "home" else 0.5
        for seed in sorted({e.house_seed for e in load_split(name)}):
            w, h = generate_house(seed, profile=spec.profile).size_m
            assert ox + margin <= 0 and oy + margin <= 0, name
            assert w + margin <= ox + MAP_SIZE_M and h + margin <= oy + MAP_SIZE_M, (name, seed)
