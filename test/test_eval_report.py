"""The evaluation report: statistics, summary, markdown, chart, pictures and result files."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from esc.eval.bootstrap import bootstrap_ci, paired_bootstrap_ratio
from esc.eval.charts import bar_chart
from esc.eval.pictures import episode_picture, render_episode, topdown_transform
from esc.eval.report import write_results
from esc.eval.summary import method_order, summarise
from esc.eval.tables import markdown_table
from esc.sim.generate import generate_house
from esc.sim.house import House
from esc.sim.topdown import draw_house

GOALS = ("bed", "toilet")


def record(method: str, i: int, success: bool, spl: float, softspl: float,
           failure: str = "none", goal: str = "bed", seed: int = 100,
           frontier_distances: tuple[float, ...] = (2.0, 4.0)) -> dict[str, Any]:
    """A synthetic episode record; the trajectory runs 2 m east from the first room's centre."""
    return {
        "episode_id": f"ep{i:03d}", "split": "val", "method": method, "house_seed": seed,
        "goal": goal, "success": success, "spl": spl, "softspl": softspl, "d0_m": 3.0,
        "distance_to_goal_m": 0.0 if success else 2.5, "path_length_m": 4.0 + i % 2,
        "steps": 40 + i % 2 * 10, "stopped": success, "goal_ever_in_view": failure != "exploration",
        "stuck": failure == "planning", "frontier_distances_m": list(frontier_distances),
        "frontier_object_distances_m": [d + 1.0 for d in frontier_distances],
        "failure": "none" if success else failure,
        "trajectory": [[1.0 + 0.25 * k, 1.0, 0.0] for k in range(9)],
        "chosen_frontiers": [
            {"step": 3, "x": 1.5, "y": 1.5, "loss": 0.25, "rules": {"object_pos": 0.1}},
            {"step": 6, "x": 2.5, "y": 1.2, "loss": 0.75, "rules": {"object_pos": 0.4}},
        ],
        "goal_target_xy": [2.8, 1.0] if success else None,
        "wall_s": 1.5,
    }


def method_records(method: str, n_success: int, spl: float, failures: list[str],
                   n: int = 10) -> list[dict[str, Any]]:
    """``n`` episodes: the first ``n_success`` succeed with ``spl`` and SoftSPL ``spl + 0.1``;
    the others fail with the given failure types (SPL 0, SoftSPL 0.2)."""
    out = []
    for i in range(n):
        ok = i < n_success
        out.append(record(method, i, ok, spl if ok else 0.0, spl + 0.1 if ok else 0.2,
                          failure="none" if ok else failures[(i - n_success) % len(failures)],
                          goal=GOALS[i % 2]))
    return out


@pytest.fixture(scope="module")
def records() -> list[dict[str, Any]]:
    # gow: SR 0.4, SPL 0.4*0.5 = 0.2; esc: SR 0.6, SPL 0.6*0.5 = 0.3 (+50% SR, +50% SPL)
    return (method_records("esc", 6, 0.5, ["detection", "exploration"])
            + method_records("gow", 4, 0.5, ["detection", "planning", "exploration"]))


@pytest.fixture(scope="module")
def house() -> House:
    return generate_house(100)


def test_bootstrap_ci_contains_mean_and_shrinks() -> None:
    rng = np.random.default_rng(1)
    small = rng.random(20)
    large = rng.random(2000)
    lo_s, hi_s = bootstrap_ci(small)
    lo_l, hi_l = bootstrap_ci(large)
    assert lo_s <= small.mean() <= hi_s
    assert lo_l <= large.mean() <= hi_l
    assert hi_l - lo_l < (hi_s - lo_s) / 3
    assert bootstrap_ci([0.3] * 5) == (pytest.approx(0.3), pytest.approx(0.3))
    assert all(math.isnan(v) for v in bootstrap_ci([]))
    assert bootstrap_ci(small, seed=3) == bootstrap_ci(small, seed=3)
    # a 50% interval lies inside the 95% one
    lo50, hi50 = bootstrap_ci(small, alpha=0.5)
    assert lo_s <= lo50 <= hi50 <= hi_s


def test_paired_ratio() -> None:
    x = [1.0, 0.0, 1.0, 1.0, 0.0, 0.5]
    same = paired_bootstrap_ratio(x, x)
    assert same.estimate == 0.0 and same.low <= 0.0 <= same.high and same.n == 6
    better = paired_bootstrap_ratio([2 * v for v in x], x)
    assert better.estimate == pytest.approx(1.0)
    assert better.low == pytest.approx(1.0) and better.high == pytest.approx(1.0)
    zero = paired_bootstrap_ratio([1.0, 0.0], [0.0, 0.0])
    assert math.isnan(zero.estimate) and "0" in zero.note
    assert zero.as_dict()["estimate"] is None
    with pytest.raises(ValueError, match="length"):
        paired_bootstrap_ratio([1.0], [1.0, 2.0])
    # some resamples draw only the zero episode of b: dropped and counted
    sparse = paired_bootstrap_ratio([1.0, 1.0], [1.0, 0.0])
    assert sparse.estimate == pytest.approx(1.0) and "dropped" in sparse.note


def test_summary_values(records: list[dict[str, Any]]) -> None:
    s = summarise(records)
    assert s["order"] == ["gow", "esc"] and s["episodes"] == 20 and s["splits"] == ["val"]
    esc, gow = s["methods"]["esc"], s["methods"]["gow"]
    assert esc["episodes"] == 10 and gow["episodes"] == 10
    assert esc["sr"] == pytest.approx(0.6) and gow["sr"] == pytest.approx(0.4)
    assert esc["spl"] == pytest.approx(0.3) and gow["spl"] == pytest.approx(0.2)
    assert esc["softspl"] == pytest.approx(0.6 * 0.6 + 0.4 * 0.2)
    for m in (esc, gow):
        for k in ("sr", "spl", "softspl"):
            lo, hi = m[f"{k}_ci"]
            assert 0.0 <= lo <= m[k] <= hi <= 1.0
    assert esc["frontier_dist_m"] == pytest.approx(3.0) and esc["frontiers"] == 20
    # error split, as fractions of all episodes
    assert esc["error_detection"] == pytest.approx(0.2)
    assert esc["error_exploration"] == pytest.approx(0.2)
    assert esc["error_planning"] == 0.0
    assert gow["error_detection"] == pytest.approx(0.2)
    assert gow["error_planning"] == pytest.approx(0.2)
    assert gow["error_exploration"] == pytest.approx(0.2)
    assert esc["failure_counts"] == {"detection": 2, "exploration": 2, "none": 6}
    # goals alternate bed/toilet: esc successes are episodes 0..5 (bed 0,2,4; toilet 1,3,5)
    assert esc["sr_by_goal"] == {"bed": {"episodes": 5, "sr": pytest.approx(0.6)},
                                 "toilet": {"episodes": 5, "sr": pytest.approx(0.6)}}
    assert gow["sr_by_goal"]["bed"]["sr"] == pytest.approx(0.4)
    assert esc["path_length_m"] == pytest.approx(4.5) and esc["steps"] == pytest.approx(45)
    rel = s["relative"]["esc_vs_gow"]
    assert rel["episodes"] == 10
    assert rel["sr"]["estimate"] == pytest.approx(0.5)
    assert rel["spl"]["estimate"] == pytest.approx(0.5)
    lo, hi = rel["sr"]["ci"]
    assert lo <= 0.5 <= hi
    json.dumps(s, allow_nan=False)  # strict JSON


def test_summary_without_pairs_and_order() -> None:
    recs = method_records("esc-room", 3, 1.0, ["planning"]) + \
        method_records("random-frontier", 0, 0.0, ["exploration"], n=4)
    s = summarise(recs)
    assert s["order"] == ["random-frontier", "esc-room"] and "relative" not in s
    rf = s["methods"]["random-frontier"]
    assert rf["sr"] == 0.0 and rf["error_exploration"] == 1.0
    assert method_order(["esc", "esc-object", "gow", "zzz", "random-frontier", "esc-room"]) == \
        ["gow", "random-frontier", "esc-object", "esc-room", "esc", "zzz"]
    empty = summarise([])
    assert empty["order"] == [] and empty["methods"] == {}
    assert "ObjectNav" in markdown_table(empty)


def test_markdown(records: list[dict[str, Any]]) -> None:
    md = markdown_table(summarise(records))
    assert "| method | SR | SPL | SoftSPL |" in md
    assert ("| method | FrontierDist (m) | to view points (m) | Exploration (%) | Detection (%) "
            "| Planning (%) |") in md
    lines = md.splitlines()
    gow_row = next(row for row in lines if row.startswith("| gow | 40.0 ["))
    assert "| 20.0 [" in gow_row
    esc_row = next(row for row in lines if row.startswith("| esc | 60.0 ["))
    assert "| 30.0 [" in esc_row and "| 44.0 [" in esc_row
    assert "| esc | 4.00 | 3.00 | 20.0 | 20.0 | 0.0 |" in md
    assert "| gow | 4.00 | 3.00 | 20.0 | 20.0 | 20.0 |" in md
    assert "| goal | gow | esc |" in md
    assert "| bed | 40.0 (5) | 60.0 (5) |" in md
    assert "on the 10 episodes both ran" in md
    assert "- SR: +50.0% [" in md and "- SPL: +50.0% [" in md
    # gow before esc everywhere
    assert md.index("| gow | 40.0") < md.index("| esc | 60.0")


def test_bar_chart(records: list[dict[str, Any]], tmp_path: Path) -> None:
    p = bar_chart(summarise(records), tmp_path / "chart" / "methods.png")
    img = cv2.imread(str(p))
    assert img is not None and img.shape == (500, 900, 3)
    assert (img != 255).any(axis=2).mean() > 0.03  # something was drawn
    empty = cv2.imread(str(bar_chart(summarise([]), tmp_path / "empty.png")))
    assert empty is not None


def test_transform_matches_draw_house(house: House) -> None:
    img = draw_house(house)
    px = topdown_transform(house)
    hits = 0
    for wb in house.walls:
        c, r = px(wb.center[0], wb.center[1])
        hits += tuple(int(v) for v in img[r, c]) == (40, 40, 40)
    assert hits >= 0.8 * len(house.walls)
    room = house.rooms[0]
    x0, y0, _, _ = room.rect
    c, r = px(x0 + 0.02, y0 + 0.02)  # corner of the floor, next to the walls
    assert img[r, c].tolist() in ([int(255 * v) for v in room.floor_rgb], [40, 40, 40])


def test_episode_picture(house: House, tmp_path: Path) -> None:
    goal = house.categories()[0]
    room = house.rooms[0]
    x0, y0, x1, y1 = room.rect
    rec = record("esc", 7, True, 0.42, 0.5, goal=goal)
    rec["trajectory"] = [[x0 + 0.5 + (x1 - x0 - 1.0) * t / 10, (y0 + y1) / 2, 0.0]
                         for t in range(11)]
    rec["chosen_frontiers"][0].update(x=(x0 + x1) / 2, y=y0 + 0.6)
    p = episode_picture(rec, house, tmp_path / "pics" / "esc" / "ep007.png")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = cv2.imread(str(p))
    assert img is not None
    w, _ = house.size_m
    assert img.shape[1] >= int((w + 1) * 50) and 300 <= img.shape[0] <= 2000
    # the trajectory's blue (RGB 0, 90, 255) is there
    rgb = render_episode(rec, house)
    assert ((rgb[:, :, 0] == 0) & (rgb[:, :, 1] == 90) & (rgb[:, :, 2] == 255)).sum() > 50
    # a failure without a trajectory or frontiers still draws
    bare = dict(rec, success=False, failure="detection", trajectory=[], chosen_frontiers=[],
                goal_target_xy=None)
    assert render_episode(bare, house).ndim == 3


def test_write_results(records: list[dict[str, Any]], tmp_path: Path) -> None:
    calls: list[int] = []

    def houses(seed: int, profile: str = "small") -> House:
        calls.append(seed)
        return generate_house(seed, profile=profile)

    picked = [r for r in records if r["episode_id"] in ("ep000", "ep001", "ep006")]
    s = write_results(picked, tmp_path / "out", houses=houses)
    out = tmp_path / "out"
    assert calls == [100]  # each house generated once
    for r in picked:
        rec_path = out / "episodes" / r["method"] / f"{r['episode_id']}.json"
        assert json.loads(rec_path.read_text()) == r
        pic = out / "pictures" / r["method"] / f"{r['episode_id']}.png"
        assert cv2.imread(str(pic)) is not None
    for name in ("summary.json", "results.md", "methods.png", "episodes.csv"):
        assert (out / name).is_file(), name
    assert json.loads((out / "summary.json").read_text()) == json.loads(json.dumps(s))
    assert (out / "results.md").read_text() == markdown_table(s)
    with (out / "episodes.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(picked)
    assert rows[0]["episode_id"] == "ep000" and rows[0]["method"] == "esc"
    assert float(rows[0]["spl"]) == pytest.approx(0.5) and rows[0]["success"] == "True"
    assert rows[0]["n_trajectory"] == "9" and rows[0]["n_chosen_frontiers"] == "2"
    assert rows[0]["goal_target_x"] == "2.8" and rows[-1]["goal_target_x"] == ""
    # the full set, without pictures
    s2 = write_results(records, tmp_path / "all", pictures=False)
    assert not (tmp_path / "all" / "pictures").exists()
    assert s2["methods"]["esc"]["sr"] == pytest.approx(0.6)
    with (tmp_path / "all" / "episodes.csv").open(newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 20
