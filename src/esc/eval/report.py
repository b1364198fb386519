"""The results folder of an evaluation (:func:`write_results`): each record as JSON, the CSV,
the summary, the markdown report, the chart and the episode pictures.

The pieces live in their own modules: :mod:`esc.eval.bootstrap` (confidence intervals),
:mod:`esc.eval.summary` (per-row metrics), :mod:`esc.eval.tables` (markdown),
:mod:`esc.eval.charts` (the bar chart) and :mod:`esc.eval.pictures` (top-down pictures).
"""

from __future__ import annotations

import csv
import json
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from esc.eval.charts import bar_chart
from esc.eval.pictures import episode_picture
from esc.eval.summary import Record, summarise
from esc.eval.tables import markdown_table
from esc.sim.house import House

# Scalar fields of a record, in the order the CSV gives them.
_CSV_FIELDS = ("episode_id", "split", "method", "house_seed", "goal", "success", "spl",
               "softspl", "d0_m", "distance_to_goal_m", "path_length_m", "steps", "stopped",
               "goal_ever_in_view", "stuck", "failure", "wall_s")


def safe_name(s: object) -> str:
    """A file name for an id: characters other than letters, digits, ``.``, ``_`` and ``-``
    become ``_``."""
    name = re.sub(r"[^A-Za-z0-9._-]", "_", str(s))
    return name if name.strip(".") else "_"


def json_default(o: object) -> object:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON-able: {type(o).__name__}")


def _csv_cell(v: object) -> object:
    if v is None:
        return ""
    if isinstance(v, np.generic):
        return v.item()
    return v


def _csv_row(r: Record) -> dict[str, object]:
    row: dict[str, object] = {}
    for k, v in r.items():
        if isinstance(v, (list, tuple, np.ndarray)):
            if k == "goal_target_xy":
                continue
            row[f"n_{k}"] = len(v)
        elif isinstance(v, Mapping):
            row[f"n_{k}"] = len(v)
        else:
            row[k] = _csv_cell(v)
    target = r.get("goal_target_xy")
    row["goal_target_x"] = "" if target is None else float(target[0])
    row["goal_target_y"] = "" if target is None else float(target[1])
    return row


def write_csv(records: Sequence[Record], path: str | Path) -> Path:
    """One row per record: its scalar fields, ``n_<field>`` for list fields (their lengths),
    and ``goal_target_x``/``goal_target_y`` (empty without a target)."""
    rows = [_csv_row(r) for r in records]
    keys = {k for row in rows for k in row}
    head = [k for k in _CSV_FIELDS if k in keys]
    rest = sorted(keys - set(head) - {"goal_target_x", "goal_target_y"})
    fields = head + [k for k in rest if not k.startswith("n_")] + \
        [k for k in rest if k.startswith("n_")] + ["goal_target_x", "goal_target_y"]
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, restval="")
        w.writeheader()
        w.writerows(rows)
    return p


def write_results(records: Sequence[Record], folder: str | Path,
                  houses: Callable[..., House] | None = None, pictures: bool = True,
                  n_resamples: int = 2000, seed: int = 0) -> dict[str, Any]:
    """Write an evaluation's results into ``folder``.

    - ``episodes/<method>/<episode_id>.json``: each record;
    - ``episodes.csv``: one row per record (:func:`write_csv`);
    - ``summary.json``: :func:`summarise`; ``results.md``: :func:`markdown_table`;
    - ``methods.png``: :func:`bar_chart`;
    - ``pictures/<method>/<episode_id>.png``: :func:`episode_picture`, when ``pictures`` and
      ``houses`` (``(house_seed, profile=...) -> House``, e.g.
      :func:`esc.sim.house.generate_house`; each house
      is generated once) are given.

    :returns: the summary.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    for r in records:
        p = out / "episodes" / safe_name(r["method"]) / f"{safe_name(r['episode_id'])}.json"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(dict(r), indent=1, default=json_default) + "\n")
    write_csv(records, out / "episodes.csv")
    summary = summarise(records, n_resamples=n_resamples, seed=seed)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    (out / "results.md").write_text(markdown_table(summary))
    bar_chart(summary, out / "methods.png")
    if pictures and houses is not None:
        cache: dict[tuple[int, str], House] = {}
        for r in records:
            key = (int(r["house_seed"]), str(r.get("house_profile", "small")))
            if key not in cache:
                cache[key] = houses(key[0], profile=key[1])
            episode_picture(r, cache[key], out / "pictures" / safe_name(r["method"])
                            / f"{safe_name(r['episode_id'])}.png")
    return summary
