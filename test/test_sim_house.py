"""The house generator's guarantees, on many seeds."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from helpers import ROOT

from esc.sim.catalog import load_catalog
from esc.sim.generate import generate_house
from esc.sim.house import WALL_HEIGHT_M
from esc.sim.navgrid import NavGrid

SEEDS = list(range(30))
HOUSES = {s: generate_house(s) for s in SEEDS}


@pytest.mark.parametrize("seed", SEEDS)
def test_rooms_doors_walls(seed: int) -> None:
    h = HOUSES[seed]
    cat = load_catalog()
    typed = [r for r in h.rooms if r.type != "hallway"]
    assert 4 <= len(typed) <= 9
    assert all(r.type in cat.room_types for r in typed)
    for r in typed:
        x0, y0, x1, y1 = r.rect
        assert 2.0 <= x1 - x0 <= 9.0 and 2.0 <= y1 - y0 <= 7.0, r  # realistic sides
    assert all(d.width_m >= 0.9 for d in h.doors)
    assert all(abs(w.half[2] * 2 - WALL_HEIGHT_M) < 1e-9 for w in h.walls)
    assert 15 <= len(h.objects) <= 40
    assert len({o.id for o in h.objects}) == len(h.objects)


@pytest.mark.parametrize("seed", SEEDS)
def test_every_room_is_reachable_and_no_doorway_is_blocked(seed: int) -> None:
    h = HOUSES[seed]
    nav = NavGrid.from_house(h)
    assert nav.rooms_connected()
    lab = nav.components()
    main = None
    for d in h.doors:
        x, y = d.center
        i, j = nav.to_cell(x, y)
        assert nav.navigable[i, j], f"doorway {d.rooms} at {d.center} is blocked"
        main = main or lab[i, j]
        assert lab[i, j] == main, "doorways in different components"


@pytest.mark.parametrize("seed", SEEDS)
def test_objects_stand_in_their_rooms(seed: int) -> None:
    h = HOUSES[seed]
    for o in h.objects:
        x, y, _ = o.center
        room = h.room_at(x, y)
        assert room is not None and room.name == o.room, (o.category, o.center)
    cat = load_catalog()
    for r in h.rooms:
        for spec in cat.objects.values():
            if r.type in spec.required:
                assert any(o.room == r.name and o.category == spec.category
                           for o in h.objects), (r.name, spec.category)


def test_goal_categories_cover_the_papers_list() -> None:
    mp3d = {"chair", "table", "picture", "cabinet", "cushion", "sofa", "bed",
            "chest_of_drawers", "plant", "sink", "toilet", "stool", "towel", "tv_monitor",
            "shower", "bathtub", "counter", "fireplace", "gym_equipment", "seating", "clothes"}
    seen = {o.category for h in HOUSES.values() for o in h.objects}
    assert mp3d <= seen, mp3d - seen


def test_same_seed_same_bytes_across_processes() -> None:
    a = generate_house(7).to_json()
    assert a == generate_house(7).to_json()
    code = ("import sys; sys.path.insert(0, {!r}); from esc.sim.generate import generate_house; "
            "sys.stdout.write(generate_house(7).to_json())".format(str(ROOT / "src")))
    b = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                       env={"PYTHONHASHSEED": "123", "PATH": "/usr/bin:/bin"}).stdout
    assert a == b
    assert generate_house(8).to_json() != a
    assert json.loads(a)["seed"] == 7


def test_negative_seed_is_refused() -> None:
    with pytest.raises(ValueError, match="seed"):
        generate_house(-1)


def test_placement_weights_follow_procthor_where_not_overridden() -> None:
    from esc.eval.prior_quality import default_data_path

    ref = json.loads(default_data_path().read_text())["weights"]
    for name, spec in load_catalog().objects.items():
        if not spec.procthor:
            continue
        for room in ("kitchen", "living room", "bedroom", "bathroom"):
            if room in spec.overrides:
                continue
            want = max(ref[t][room] for t in spec.procthor if t in ref)
            assert spec.weights[room] == want, (name, room)
