"""Prior tables: normalisation, the cache, the table and embedding backends, the service, the
quality harness and ``esc prior``."""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import esc_cli

from esc.eval.prior_quality import evaluate, goal_sets, hm3d_top1, load_weights, roc_auc, words
from esc.perception.prompts import MP3D_OBJECTS, ROOMS
from esc.reasoning.backend import PriorError, linear_normalise
from esc.reasoning.cache import PriorCache
from esc.reasoning.config import ReasoningConfig
from esc.reasoning.embedding import PHRASINGS, EmbeddingBackend
from esc.reasoning.service import PriorService, check_goal, non_english
from esc.reasoning.table import TableBackend


def test_linear_normalisation() -> None:
    assert linear_normalise([-3.0, 1.0, -1.0]).tolist() == [0.0, 1.0, 0.5]
    assert linear_normalise([]).size == 0
    assert linear_normalise([0.2]).tolist() == [0.5]
    with pytest.raises(PriorError, match="non-finite"):
        linear_normalise([0.0, float("nan")])


def test_cache_round_trip_and_keys(tmp_path: Path) -> None:
    c = PriorCache(tmp_path)
    key = ("embedding", "m", "v1", "toilet", "room", ["bathroom", "kitchen"])
    assert c.get(*key) is None
    c.put(*key, [1.0, 0.25])
    assert c.get(*key) == [1.0, 0.25]
    for other in (("embedding", "m", "v2", "toilet", "room", ["bathroom", "kitchen"]),
                  ("embedding", "m", "v1", "toilet", "object", ["bathroom", "kitchen"]),
                  ("embedding", "m", "v1", "toilet", "room", ["kitchen", "bathroom"]),
                  ("deberta", "m", "v1", "toilet", "room", ["bathroom", "kitchen"])):
        assert c.get(*other) is None, other
    p = c.path(*key)
    p.write_text("{not json")  # corrupt: ignored, then rewritten
    assert c.get(*key) is None
    c.put(*key, [0.5, 0.5])
    record = json.loads(p.read_text())
    record["goal"] = "sink"  # a file that is not this key's
    p.write_text(json.dumps(record))
    assert c.get(*key) is None


def test_table_backend_yaml_and_csv(tmp_path: Path) -> None:
    y = tmp_path / "p.yaml"
    y.write_text("Toilet:\n  room: {bathroom: 1.0, living_room: 0.1}\n"
                 "  object: {sink: 0.9, chest of drawers: 0.2}\n")
    b = TableBackend(y)
    assert b.score("toilet", ["living room", "bathroom"], "room").tolist() == [0.1, 1.0]
    assert b.score("toilet", ["chest_of_drawers", "sink"], "object").tolist() == [0.2, 0.9]
    with pytest.raises(PriorError, match="no room scores for 'toilet' and kitchen"):
        b.score("toilet", ["kitchen"], "room")
    with pytest.raises(PriorError, match="not in"):
        b.score("bed", ["kitchen"], "room")
    c = tmp_path / "p.csv"
    c.write_text("goal,kind,candidate,score\ntoilet,room,bathroom,0.9\n")
    assert TableBackend(c).score("toilet", ["bathroom"], "room").tolist() == [0.9]
    for text, why in (("toilet:\n  room: {bathroom: 1.5}\n", "outside"),
                      ("toilet:\n  attic: {bathroom: 1}\n", "kind"),
                      ("toilet:\n  room: {bathroom: high}\n", "not a number"),
                      ("- a\n- b\n", "expected"), ("{a: [", "YAML")):
        y.write_text(text)
        with pytest.raises(PriorError, match=why):
            TableBackend(y)
    with pytest.raises(PriorError, match="does not exist"):
        TableBackend(tmp_path / "none.yaml")
    c.write_text("goal,room,score\n")
    with pytest.raises(PriorError, match="header"):
        TableBackend(c)


@pytest.fixture(scope="module")
def embedding() -> EmbeddingBackend:
    return EmbeddingBackend()


def test_embedding_scores_are_normalised_and_ordered(embedding: EmbeddingBackend) -> None:
    rooms = list(ROOMS)
    s = embedding.score("toilet", rooms, "room")
    assert s.shape == (9,) and s.min() == 0.0 and s.max() == 1.0
    assert rooms[int(np.argmax(s))] == "bathroom"
    perm = rooms[::-1]
    assert np.allclose(embedding.score("toilet", perm, "room"), s[::-1])
    objs = embedding.score("couch", ["sofa", "toilet", "cushion"], "object")
    assert objs[0] == 1.0  # a synonym scores highest
    assert embedding.score("bed", [], "room").size == 0
    with pytest.raises(PriorError, match="kind"):
        embedding.score("bed", rooms, "attic")


def test_every_phrasing_scores_both_kinds(embedding: EmbeddingBackend) -> None:
    for name in PHRASINGS:  # raw similarities (centring is covered by the default above)
        for centred in (False,):
            b = EmbeddingBackend(name, name, centred)
            for kind in ("object", "room"):
                s = b.score("bed", ["bedroom", "kitchen", "pillow"], kind)
                assert s.shape == (3,) and s.min() >= 0.0 and s.max() <= 1.0
    with pytest.raises(PriorError, match="unknown phrasing"):
        EmbeddingBackend("poetry")


def test_goal_checks() -> None:
    assert check_goal("  Washing   Machine ") == "washing machine"
    for bad, why in (("", "empty"), ("   ", "empty"), ("x" * 101, "characters"),
                     ("1234 !!", "no letters")):
        with pytest.raises(PriorError, match=why):
            check_goal(bad)
    assert check_goal("Toilette") == "toilette"  # other languages are scored, not refused
    assert non_english(["toilet", "salle de bain", "Küche", "浴室"]) == ["Küche", "浴室"]


def test_service_caches_and_serves_without_loading(tmp_path: Path) -> None:
    config = dataclasses.replace(ReasoningConfig(), cache_dir=str(tmp_path))
    first = PriorService(config)
    a = first.table("Toilet", [*MP3D_OBJECTS, "toilet"], "object")
    assert not a.cached and "toilet" not in a.candidates  # the goal is not its own candidate
    assert a.goal == "toilet" and len(a.scores) == len(MP3D_OBJECTS) - 1
    second = PriorService(config)  # a new process would start like this
    b = second.table("toilet", list(MP3D_OBJECTS), "object")
    assert b.cached and b.scores == a.scores
    assert second._backend is None  # served without building (loading) the backend
    off = PriorService(dataclasses.replace(config, use_cache=False))
    assert not off.table("toilet", list(MP3D_OBJECTS), "object").cached


def test_service_errors_are_prior_errors(tmp_path: Path) -> None:
    for changes, why in (({"backend": "deberta"}, "needs the model"),
                         ({"backend": "deberta", "model": str(tmp_path / "missing")},
                          "does not exist"),
                         ({"backend": "table"}, "needs the model"),
                         ({"backend": "chat"}, "needs the model")):
        service = PriorService(dataclasses.replace(ReasoningConfig(), cache_dir=str(tmp_path),
                                                   **changes))
        with pytest.raises(PriorError, match=why):
            service.table("toilet", ["bathroom"], "room")
    uniform = PriorService(dataclasses.replace(ReasoningConfig(), backend="uniform"))
    assert uniform.table("toilet", ["bathroom", "gym"], "room").scores == [0.5, 0.5]


def test_quality_harness_on_known_scorers() -> None:
    assert words("HousePlant") == "house plant" and words("TVStand") == "tv stand"
    assert roc_auc([0.9, 0.1, 0.5], [True, False, False]) == 1.0
    assert np.isnan(roc_auc([0.1], [True]))
    room_types, weights = load_weights()
    sets = goal_sets(weights)
    assert {"toilet", "bed", "chest_of_drawers"} <= {g for g, _ in sets["prompt"]}
    assert not {g for g, _ in sets["prompt"]} & {g for g, _ in sets["selection"]}
    truth = {g: ts for g, ts in sets["prompt"]}

    def oracle(goal: str, cands: list[str], kind: str) -> np.ndarray:
        """Scores straight from the annotations: a perfect room ranker."""
        if kind == "object":
            return np.zeros(len(cands))
        return np.array([max(weights[t].get(c, 0) for t in truth[goal]) / 2 for c in cands])

    q = evaluate(oracle, sets["prompt"], room_types, weights)
    assert q.room_auc == 1.0 and q.room_auc_per_goal == 1.0 and q.object_auc == 0.5
    flat = evaluate(lambda g, c, k: np.full(len(c), 0.5), sets["prompt"], room_types, weights)
    assert flat.room_auc == 0.5
    top = hm3d_top1(lambda g, c, k: np.array([1.0 if r == "bathroom" else 0.0 for r in c]))
    assert top["toilet"] == ("bathroom", True) and top["bed"] == ("bathroom", False)
    assert hm3d_top1(lambda g, c, k: np.full(len(c), 0.5))["bed"] == ("tie", False)


def test_esc_prior_cli(tmp_path: Path) -> None:
    args = ("prior", "--goal", "toilet", "--kind", "room", "--cache-dir", str(tmp_path))
    out = esc_cli(*args, "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert set(result["scores"]) == set(ROOMS) and not result["cached"]
    assert max(result["scores"], key=result["scores"].get) == "bathroom"
    lines = out.stdout.splitlines()
    assert lines[1].split()[0] == "bathroom"  # sorted, best first
    t0 = time.monotonic()
    again = json.loads(esc_cli(*args, "--json").stdout.strip().splitlines()[-1])
    assert again["cached"] and again["scores"] == result["scores"]
    assert time.monotonic() - t0 < 60
    picked = esc_cli("prior", "--goal", "bed", "--candidates", "bedroom,kitchen",
                     "--kind", "room", "--no-cache", "--json")
    assert set(json.loads(picked.stdout.strip().splitlines()[-1])["scores"]) == {
        "bedroom", "kitchen"}
    bad = esc_cli("prior", "--goal", "", "--kind", "room")
    assert bad.returncode != 0 and "empty goal" in bad.stderr
    table = tmp_path / "t.yaml"
    table.write_text("toilet:\n  room: {bathroom: 0.9}\n")
    missing = esc_cli("prior", "--goal", "toilet", "--kind", "room", "--backend", "table",
                      "--model", str(table))
    assert missing.returncode != 0 and "no room scores" in missing.stderr
