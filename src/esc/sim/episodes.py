"""The versioned ObjectNav episode dataset of the simulated houses.

An episode: house profile and seed (and the house's digest, so a dataset made by another
generator version is refused), start pose on navigable space, a goal category present in the
house, and d0, the geodesic distance from the start to the nearest view point of any goal
instance. Splits live in ``data/episodes/<split>.json`` and are regenerated deterministically
by ``esc episodes --split NAME --regenerate``.

Two dataset versions, one per house profile (:data:`esc.sim.house.PROFILES`):

* **v2, ``home`` houses** (``val``, ``test``, ``calib``): starts drawn as Habitat's ObjectNav
  generator draws them (habitat-lab ``pointnav_generator.is_compatible_episode``, the rule its
  ObjectNav generators reuse): a uniformly random navigable start whose geodesic distance d0
  to the goal's nearest view point is 1-30 m and whose ratio of d0 to the Euclidean distance
  to the nearest goal instance is at least 1.05, so straight-line episodes are out (Habitat
  keeps those below its threshold with a probability of at most 10%; here none). Nothing else
  is asked of what the start sees: a start may see a goal across the room, as in Habitat.
* **v1, ``small`` houses** (``smoke``, and the first benchmark's splits, now ``small-val``,
  ``small-test`` and ``small-calib``): d0 of 1-30 m, nothing more. Kept so that old results
  stay reproducible.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from esc.sim.generate import generate_house
from esc.sim.house import PROFILES, House
from esc.sim.metrics import GoalField
from esc.sim.navgrid import NavGrid

DATASET_VERSIONS = {"small": 1, "home": 2}
DATASET_VERSION = DATASET_VERSIONS["home"]
MIN_D0_M = 1.0
MAX_D0_M = 30.0
MIN_GEO_EUCLID_RATIO = 1.05  # home profile: geodesic d0 / Euclidean distance to the goal


@dataclass(frozen=True)
class SplitSpec:
    """A split: house profile, house seeds, episodes per house."""

    profile: str
    seeds: tuple[int, ...]
    per_house: int


SPLITS: dict[str, SplitSpec] = {
    # val, test and calib never share a house; the oracle's Monte Carlo houses
    # (esc.sim.cooccurrence.ORACLE_SEEDS) are outside all of them.
    "smoke": SplitSpec("small", (900, 901), 2),
    "val": SplitSpec("home", tuple(range(1000, 1040)), 5),
    "test": SplitSpec("home", tuple(range(2000, 2060)), 5),
    # calibration of the detector's noise levels (esc calibrate): houses of neither val nor test
    "calib": SplitSpec("home", tuple(range(3000, 3015)), 2),
    # the first benchmark (small houses), kept for old results
    "small-val": SplitSpec("small", tuple(range(100, 120)), 10),
    "small-test": SplitSpec("small", tuple(range(200, 230)), 10),
    "small-calib": SplitSpec("small", tuple(range(300, 315)), 2),
}


@dataclass(frozen=True)
class Episode:
    """One ObjectNav episode (world frame, metres and radians)."""

    episode_id: str
    house_seed: int
    house_digest: str
    start: tuple[float, float, float]
    goal: str
    d0_m: float
    house_profile: str = "small"

    def house(self) -> House:
        """The episode's house, generated (check it with :func:`check_episode`)."""
        return generate_house(self.house_seed, profile=self.house_profile)


class EpisodeError(ValueError):
    """An episode that cannot be run, with the reason."""


def make_episodes(seed: int, n: int, house: House | None = None, profile: str = "small"
                  ) -> list[Episode]:
    """``n`` episodes in the house of ``seed``: distinct goals while there are enough.

    ``profile`` decides the house and the start rule (this module's docstring)."""
    house = house or generate_house(seed, profile=profile)
    nav = NavGrid.from_house(house)
    rng = np.random.default_rng([DATASET_VERSIONS[profile], seed])
    fields: dict[str, GoalField] = {}
    for cat in house.categories():
        try:
            fields[cat] = GoalField(house, nav, cat)
        except ValueError:
            continue
    goals = sorted(fields)
    order = [goals[i] for i in rng.permutation(len(goals))]
    while len(order) < n:
        order += [goals[i] for i in rng.permutation(len(goals))]
    out: list[Episode] = []
    for k, goal in enumerate(order[:n]):
        d = fields[goal].distance
        ok = np.isfinite(d) & (d >= MIN_D0_M) & (d <= MAX_D0_M) & nav.navigable
        if profile != "small":
            ok &= geo_euclid_ratio(fields[goal], nav) >= MIN_GEO_EUCLID_RATIO
        ii, jj = np.nonzero(ok)
        if ii.size == 0:
            continue
        c = int(rng.integers(ii.size))
        x, y = nav.to_world(ii[c], jj[c])
        yaw = math.radians(30 * int(rng.integers(12)))
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        out.append(Episode(f"{seed}-{k}", seed, house.digest(), (round(float(x), 3),
                           round(float(y), 3), round(yaw, 6)), goal,
                           round(fields[goal].at(float(x), float(y)), 4), profile))
    return out


def geo_euclid_ratio(field: GoalField, nav: NavGrid) -> np.ndarray:
    """Per cell: geodesic d0 over the Euclidean distance to the nearest goal instance's
    centre (``inf`` where that distance is 0, NaN off the reachable space)."""
    ii, jj = np.indices(nav.navigable.shape)
    xs, ys = nav.to_world(ii, jj)
    euclid = np.full(nav.navigable.shape, np.inf)
    for cx, cy in field.centers:
        euclid = np.minimum(euclid, np.hypot(xs - cx, ys - cy))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.isfinite(field.distance), field.distance / euclid, np.nan)


def generate_split(name: str, progress: Callable[[int, int], None] | None = None
                   ) -> dict[str, Any]:
    """The dataset of a split, as the JSON-able dict stored in ``data/episodes``."""
    if name not in SPLITS:
        raise EpisodeError(f"unknown split {name!r}; known: {', '.join(SPLITS)}")
    spec = SPLITS[name]
    episodes: list[Episode] = []
    for i, seed in enumerate(spec.seeds):
        episodes += make_episodes(seed, spec.per_house, profile=spec.profile)
        if progress is not None:
            progress(i + 1, len(spec.seeds))
    rows = [asdict(e) for e in episodes]
    if spec.profile == "small":  # v1 files: no profile field (it is the default)
        for r in rows:
            del r["house_profile"]
    head: dict[str, Any] = {"version": DATASET_VERSIONS[spec.profile],
                            "generator_version": PROFILES[spec.profile], "split": name}
    if spec.profile != "small":
        head["profile"] = spec.profile
    return {**head, "episodes": rows}


def _split_path(name: str) -> Path:
    """The file of split ``name``; a name that is not a plain word is an EpisodeError."""
    if not re.fullmatch(r"[A-Za-z0-9_-]{1,40}", name):
        raise EpisodeError(f"split name {name[:50]!r} is not a word of letters, digits, _ "
                           "and - (at most 40)")
    return Path(str(resources.files("esc.sim").joinpath(f"data/episodes/{name}.json")))


def save_split(data: dict[str, Any], path: Path | None = None) -> Path:
    """Write a split (canonical JSON, one episode per line)."""
    path = path or _split_path(data["split"])
    path.parent.mkdir(parents=True, exist_ok=True)
    head = {k: v for k, v in data.items() if k != "episodes"}
    lines = [json.dumps(e, sort_keys=True) for e in data["episodes"]]
    body = ",\n".join(lines)
    text = json.dumps(head, sort_keys=True)[:-1] + ', "episodes": [\n' + body + "\n]}\n"
    path.write_text(text)
    return path


def load_split(name: str, path: Path | None = None) -> list[Episode]:
    """Episodes of a split, checked against this generator.

    :raises EpisodeError: unknown split, missing file, or another dataset/generator version.
    """
    path = path or _split_path(name)
    if not path.is_file():
        raise EpisodeError(f"no episode file for split {name!r} ({path}); run "
                           f"'esc episodes --split {name} --regenerate'")
    data = json.loads(path.read_text())
    profile = data.get("profile", "small")
    want = (DATASET_VERSIONS.get(profile), PROFILES.get(profile))
    if (data.get("version"), data.get("generator_version")) != want:
        raise EpisodeError(f"{path} was made by dataset v{data.get('version')} / {profile} "
                           f"generator v{data.get('generator_version')}; this is "
                           f"v{want[0]} / v{want[1]}: regenerate it")
    return [Episode(e["episode_id"], e["house_seed"], e["house_digest"], tuple(e["start"]),
                    e["goal"], e["d0_m"], e.get("house_profile", profile))
            for e in data["episodes"]]


def find_episode(name: str) -> tuple[str, Episode]:
    """The episode ``SPLIT/ID`` (e.g. ``val/1000-0``) and its split's name.

    :raises EpisodeError: for a malformed name, an unknown split or an unknown episode.
    """
    split, sep, episode_id = name.partition("/")
    if not sep or not split or not episode_id:
        raise EpisodeError("expected SPLIT/ID, e.g. val/1000-0")
    ep = next((e for e in load_split(split) if e.episode_id == episode_id), None)
    if ep is None:
        raise EpisodeError(f"split {split!r} has no episode {episode_id!r} (esc episodes "
                           f"--split {split} --list)")
    return split, ep


def with_goal(ep: Episode, goal: str, house: House, nav: NavGrid) -> Episode:
    """Episode ``ep`` with another goal: the same house and start, id ``<id>:<goal>``, d0 the
    geodesic distance (m) from the start to that goal's nearest view point.

    :raises EpisodeError: the house has no reachable ``goal``.
    """
    goal = goal.strip().lower()
    try:
        field = GoalField(house, nav, goal)
    except ValueError as exc:
        raise EpisodeError(f"episode {ep.episode_id} with goal {goal!r}: {exc}") from None
    i, j = nav.to_cell(ep.start[0], ep.start[1])
    d0 = float(field.distance[int(i), int(j)])
    if not math.isfinite(d0):
        raise EpisodeError(f"episode {ep.episode_id}: no {goal} can be reached from its start")
    return dataclasses.replace(ep, episode_id=f"{ep.episode_id}:{goal}", goal=goal,
                               d0_m=round(d0, 4))


def check_episode(ep: Episode, house: House, nav: NavGrid) -> GoalField:
    """Refuse an episode this house cannot run; return its goal field.

    :raises EpisodeError: another house, unknown goal, start off the navigable space.
    """
    if house.seed != ep.house_seed or house.profile != ep.house_profile or \
            house.digest() != ep.house_digest:
        raise EpisodeError(f"episode {ep.episode_id}: house {ep.house_seed} differs from the "
                           "one the episode was made in (regenerate the split)")
    try:
        field = GoalField(house, nav, ep.goal)
    except ValueError as exc:
        raise EpisodeError(f"episode {ep.episode_id}: {exc}") from None
    if not nav.is_navigable(ep.start[0], ep.start[1]):
        raise EpisodeError(f"episode {ep.episode_id}: start {ep.start[:2]} is not navigable")
    return field


def summary(episodes: Iterable[Episode], houses: bool = False) -> dict[str, Any]:
    """Counts per goal and the d0 distribution of a list of episodes; with ``houses``, also
    the houses' mean navigable floor (``floor_m2_mean``, m²) and room count (``rooms_mean``)."""
    eps = list(episodes)
    d0 = np.array([e.d0_m for e in eps]) if eps else np.zeros(0)
    goals: dict[str, int] = {}
    for e in eps:
        goals[e.goal] = goals.get(e.goal, 0) + 1
    out: dict[str, Any] = {
        "episodes": len(eps), "houses": len({e.house_seed for e in eps}),
        "profiles": sorted({e.house_profile for e in eps}),
        "goals": dict(sorted(goals.items())),
        "d0_m": {"min": float(d0.min()) if d0.size else None,
                 "median": float(np.median(d0)) if d0.size else None,
                 "max": float(d0.max()) if d0.size else None}}
    if houses:
        floor, rooms = [], []
        for seed, profile in sorted({(e.house_seed, e.house_profile) for e in eps}):
            h = generate_house(seed, profile=profile)
            nav = NavGrid.from_house(h)
            floor.append(float(nav.navigable.sum()) * nav.resolution ** 2)
            rooms.append(h.room_count())
        out["floor_m2_mean"] = round(float(np.mean(floor)), 1) if floor else None
        out["rooms_mean"] = round(float(np.mean(rooms)), 2) if rooms else None
    return out
