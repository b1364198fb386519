"""The episode dataset: sizes, validity, reproducibility, refusal of bad episodes."""

from __future__ import annotations

import dataclasses
import json

import pytest
from helpers import esc_cli

from esc.sim.episodes import (
    EpisodeError,
    check_episode,
    load_split,
    make_episodes,
    summary,
)
from esc.sim.house import generate_house
from esc.sim.navgrid import NavGrid


def test_split_sizes() -> None:
    val = summary(load_split("val"))
    assert val["episodes"] >= 200 and val["houses"] >= 20
    assert len(val["goals"]) >= 15
    smoke = summary(load_split("smoke"))
    assert 1 <= smoke["episodes"] <= 10
    val_houses = {e.house_seed for e in load_split("val")}
    assert not val_houses & {e.house_seed for e in load_split("test")}


def test_smoke_episodes_are_valid_and_reproducible() -> None:
    eps = load_split("smoke")
    for seed in sorted({e.house_seed for e in eps}):
        house = generate_house(seed)
        nav = NavGrid.from_house(house)
        mine = [e for e in eps if e.house_seed == seed]
        assert make_episodes(seed, len(mine), house) == mine  # regenerates identically
        for e in mine:
            field = check_episode(e, house, nav)
            assert field.at(*e.start[:2]) == pytest.approx(e.d0_m, abs=1e-3)
            assert 1.0 <= e.d0_m <= 30.0


def test_val_episodes_are_valid_on_a_sample_of_houses() -> None:
    eps = load_split("val")
    for seed in sorted({e.house_seed for e in eps})[::7]:
        house = generate_house(seed)
        nav = NavGrid.from_house(house)
        mine = [e for e in eps if e.house_seed == seed]
        # Regenerates identically. House 100 has a goal whose view points are an island
        # (GoalField refuses it); a geodesic change once let it in and shifted the split.
        assert make_episodes(seed, len(mine), house) == mine
        for e in mine:
            assert check_episode(e, house, nav).at(*e.start[:2]) == pytest.approx(e.d0_m,
                                                                                 abs=1e-3)


def test_bad_episodes_are_refused_clearly() -> None:
    ep = load_split("smoke")[0]
    house = generate_house(ep.house_seed)
    nav = NavGrid.from_house(house)
    with pytest.raises(EpisodeError, match="is not in house"):
        check_episode(dataclasses.replace(ep, goal="spaceship"), house, nav)
    with pytest.raises(EpisodeError, match="differs"):
        check_episode(dataclasses.replace(ep, house_digest="0" * 16), house, nav)
    with pytest.raises(EpisodeError, match="not navigable"):
        check_episode(dataclasses.replace(ep, start=(-3.0, -3.0, 0.0)), house, nav)
    with pytest.raises(EpisodeError, match=r"unknown split|no episode file"):
        load_split("nope")


def test_episodes_command_json() -> None:
    proc = esc_cli("episodes", "--split", "val", "--json")
    assert proc.returncode == 0, proc.stderr
    obj = json.loads(proc.stdout.strip().splitlines()[-1])
    assert obj["episodes"] >= 200 and obj["houses"] >= 20
    bad = esc_cli("episodes", "--split", "nope")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_sim_command_writes_a_picture(tmp_path: object) -> None:
    from pathlib import Path

    out = Path(str(tmp_path)) / "h.png"
    proc = esc_cli("sim", "--seed", "3", "--split", "val", "--out", str(out), "--json")
    assert proc.returncode == 0, proc.stderr
    assert out.is_file() and out.stat().st_size > 10_000
    obj = json.loads(proc.stdout.strip().splitlines()[-1])
    assert obj["seed"] == 3 and 15 <= obj["objects"] <= 40
