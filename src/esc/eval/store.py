"""The records of an evaluation on disk, written one by one as episodes finish.

``esc eval --out DIR`` keeps each finished record as ``DIR/episodes/<method>/<episode>.json``
(the layout :func:`esc.eval.report.write_results` reads and writes) the moment it arrives, so
an interrupted run (Ctrl-C, a lost machine) resumes where it stopped: the same command skips the
episodes already recorded. ``DIR/run.json`` holds what makes records comparable (split, image
size, graph, prior, ...); a folder of another configuration is refused rather than mixed.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from esc.eval.report import json_default, safe_name

FORMAT = 1


class StoreError(ValueError):
    """The results folder cannot be used for this run."""


class RecordStore:
    """Records of one configuration in ``folder``.

    :param folder: the results folder.
    :param config: what the records depend on besides (method, episode); JSON-able.
    :raises StoreError: ``folder`` holds records of another configuration.
    """

    def __init__(self, folder: str | Path, config: Mapping[str, Any]) -> None:
        self.folder = Path(folder)
        self.config = _claim(self.folder, {"format": FORMAT, **dict(config)},
                             "holds records of another configuration",
                             "choose another --out, or delete it to start over")

    def path(self, method: str, episode_id: str) -> Path:
        """Where the record of ``(method, episode_id)`` lives."""
        return self.folder / "episodes" / safe_name(method) / f"{safe_name(episode_id)}.json"

    def get(self, method: str, episode_id: str) -> dict[str, Any] | None:
        """The stored record, or None (none yet, or a file cut short by a crash)."""
        p = self.path(method, episode_id)
        try:
            rec = json.loads(p.read_text())
        except (OSError, json.JSONDecodeError):
            return None
        if not isinstance(rec, dict) or rec.get("method") != method or \
                rec.get("episode_id") != episode_id:
            return None
        return rec

    def put(self, record: Mapping[str, Any]) -> None:
        """Store a finished record (written whole or not at all)."""
        p = self.path(str(record["method"]), str(record["episode_id"]))
        p.parent.mkdir(parents=True, exist_ok=True)
        _atomic_write(p, json.dumps(dict(record), indent=1, default=json_default) + "\n")


def read_records(folder: str | Path, method: str) -> list[dict[str, Any]]:
    """Every readable record of ``method`` (a row, ``METHOD[@PRIOR]``) in the results folder
    ``folder``, by episode id; files cut short by a crash are skipped."""
    out = []
    for f in sorted((Path(folder) / "episodes" / safe_name(method)).glob("*.json")):
        try:
            rec = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue
        if isinstance(rec, dict) and rec.get("method") == method:
            out.append(rec)
    return out


def _claim(folder: Path, config: Mapping[str, Any], other: str, advice: str
           ) -> dict[str, Any]:
    """``config`` as it reads back from ``folder/run.json`` (tuples become lists), written
    there when the folder is new; StoreError when the folder holds another configuration."""
    mine: dict[str, Any] = json.loads(json.dumps(dict(config), default=json_default,
                                                 sort_keys=True))
    meta = folder / "run.json"
    if not meta.exists():
        folder.mkdir(parents=True, exist_ok=True)
        _atomic_write(meta, json.dumps(mine, indent=1, sort_keys=True) + "\n")
        return mine
    try:
        old = json.loads(meta.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise StoreError(f"{meta}: unreadable ({exc})") from None
    if old != mine:
        diff = sorted(k for k in set(old) | set(mine) if old.get(k) != mine.get(k))
        raise StoreError(f"{folder} {other} (differs in {', '.join(diff)}); {advice}")
    return mine


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


# -- the ledger: compact records kept in the repository ------------------------------------
LEDGER_FORMAT = 1
# Left out of a ledger record: what pictures and replays need, not what any table reads.
BULKY = ("trajectory", "chosen_frontiers")


def compact(record: Mapping[str, Any]) -> dict[str, Any]:
    """The record without its bulky per-step fields (:data:`BULKY`); everything else exact,
    so a table from a ledger equals the table from the full records."""
    return {k: v for k, v in record.items() if k not in BULKY}


class Ledger:
    """Compact, compressed episode records of one run, meant to be committed (docs/records).

    ``folder/run.json`` is the run's configuration (as :class:`RecordStore`'s); each row's
    records are ``folder/<row>.jsonl.gz``, one JSON object per line, each appended as its own
    gzip member (a multi-member gzip file: ``zcat`` and :mod:`gzip` read it whole), so an append
    never rewrites what is there and a record cut short by a crash is only the last member. A
    run that stops on one machine continues on another from the committed ledger: ``esc eval``
    and ``esc paper`` count its records as done.

    :raises StoreError: ``folder`` holds a ledger of another configuration.
    """

    def __init__(self, folder: str | Path, config: Mapping[str, Any]) -> None:
        self.folder = Path(folder)
        self.config = _claim(self.folder, {"ledger_format": LEDGER_FORMAT, **dict(config)},
                             "is a ledger of another configuration", "choose another --ledger")

    def path(self, method: str) -> Path:
        """The file of one row."""
        return self.folder / f"{safe_name(method)}.jsonl.gz"

    def put(self, record: Mapping[str, Any]) -> None:
        """Append one finished record (compacted)."""
        import gzip

        line = json.dumps(compact(record), sort_keys=True, separators=(",", ":"),
                          default=json_default) + "\n"
        with open(self.path(str(record["method"])), "ab") as f:
            f.write(gzip.compress(line.encode(), mtime=0))

    def records(self, method: str) -> dict[str, dict[str, Any]]:
        """The row's records by episode id (a later one wins); a damaged tail is skipped."""
        return read_ledger(self.path(method), method)


def read_ledger(path: Path, method: str | None = None) -> dict[str, dict[str, Any]]:
    """Records of a ledger file by episode id; members cut short by a crash are skipped."""
    import zlib

    out: dict[str, dict[str, Any]] = {}
    if not path.is_file():
        return out
    data = path.read_bytes()
    while data:
        d = zlib.decompressobj(16 + zlib.MAX_WBITS)
        try:
            text = d.decompress(data)
        except zlib.error:
            break  # a torn last member
        if not d.eof:
            break
        data = d.unused_data
        for line in text.decode(errors="replace").splitlines():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(rec, dict) and (method is None or rec.get("method") == method):
                out[str(rec.get("episode_id"))] = rec
    return out
