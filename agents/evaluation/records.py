"""Per-episode records as JSON Lines, appended (and flushed) as episodes finish, so an
interrupted run loses nothing already written and can resume.

Line 1 is a header ``{"type": "run", "settings": ..., "controllers": ...}``; every other line one
episode record (a resume that adds controllers appends an updated header). On resume the file must
start with a header matching the new run's settings and controller specs (else the records would
mix two experiments); a truncated line (the process died mid-write) is ignored, and a later record
of an episode supersedes an earlier one (failed episodes are run again).
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np

from agents.evaluation.schema import EpisodeRecord, RunHeader


def _default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _clean(value: Any) -> Any:
    # JSON has no inf/NaN; store them as None (metrics use None for "undefined" already).
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def dumps(record: Mapping[str, Any]) -> str:
    return json.dumps(_clean(record), default=_default, sort_keys=True)


#: Keys (and types) every episode record has; a line without them is not a record.
_RECORD_KEYS = (("controller", str), ("scenario", str), ("episode", int), ("status", str))


def _is_record(obj: Any) -> TypeGuard[EpisodeRecord]:
    return obj.get("type") == "episode" and all(
        isinstance(obj.get(k), t) and not isinstance(obj.get(k), bool) for k, t in _RECORD_KEYS
    )


def _is_header(obj: Any) -> TypeGuard[RunHeader]:
    return (
        isinstance(obj, dict) and obj.get("type") == "run" and isinstance(obj.get("settings"), dict)
    )


def read_records(path: str | Path) -> tuple[RunHeader | None, list[EpisodeRecord]]:
    """(last header or None, episode records) of a JSONL file, in file order.

    Unparsable lines (cut short by an interruption) are skipped silently; a line that is valid
    JSON but neither a header nor an episode record is skipped with a warning naming its line.
    """
    header: RunHeader | None = None
    records: list[EpisodeRecord] = []
    p = Path(path)
    if not p.exists():
        return None, []
    with p.open(encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            line = line.strip()
            if not line:
                continue
            try:
                obj = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by an interruption
            if _is_header(obj):
                header = obj
            elif isinstance(obj, dict) and _is_record(obj):
                records.append(obj)
            else:
                warnings.warn(
                    f"{p}:{lineno}: not an episode record or run header, skipped: {line[:80]}",
                    stacklevel=2,
                )
    return header, records


def first_line(path: Path) -> Any:
    """The first non-empty line of ``path`` parsed as JSON (``None`` for an empty file,
    ``...`` for a line that is not JSON)."""
    with path.open(encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.strip():
                try:
                    return json.loads(line)
                except json.JSONDecodeError:
                    return ...
    return None


def _controller_conflicts(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    return [
        f"controller {label!r} was run as {old[label]}, this run has {spec}"
        for label, spec in new.items()
        if label in old and old[label] != spec
    ]


class RecordWriter:
    """Appends records to ``path``.

    The header holds the run ``settings`` and the ``controllers`` ``{label: {name, kwargs}}``.
    ``resume`` keeps the existing records: the file must start with a header whose settings equal
    this run's and whose controllers agree on every shared label (new labels are added with a
    fresh header line). ``overwrite`` (without ``resume``) truncates an existing file; the file is
    only touched once the writer is built, i.e. after the run was validated.
    """

    def __init__(
        self,
        path: str | Path,
        settings: dict[str, Any],
        *,
        resume: bool,
        overwrite: bool = False,
        controllers: dict[str, Any] | None = None,
    ) -> None:
        self.path = Path(path)
        ctrls = json.loads(dumps(controllers or {}))
        header: RunHeader = {
            "type": "run",
            "settings": json.loads(dumps(settings)),
            "controllers": ctrls,
        }
        self.existing: list[EpisodeRecord] = []
        existing = self.path.exists() and first_line(self.path) is not None
        if existing and not (resume or overwrite):
            raise ValueError(
                f"records file {self.path} exists: pass resume=True (--resume) to continue "
                "it, overwrite=True (--overwrite) to start it afresh, or choose another path"
            )
        if existing and resume:
            first = first_line(self.path)
            if not _is_header(first):
                raise ValueError(
                    f"cannot resume {self.path}: its first line is not a run header "
                    '{"type": "run", "settings": {...}}, so the settings its records were made '
                    "with are unknown; start a new records file (--overwrite or another path)"
                )
            old, self.existing = read_records(self.path)
            assert old is not None
            if old.get("settings") != header["settings"]:
                raise ValueError(
                    f"cannot resume {self.path}: it was written with settings {old['settings']}, "
                    f"this run has {header['settings']}"
                )
            old_ctrls = old.get("controllers")
            if not isinstance(old_ctrls, dict):
                raise ValueError(
                    f"cannot resume {self.path}: its header names no controller specs (written "
                    "by an older version); start a new records file"
                )
            conflicts = _controller_conflicts(old_ctrls, ctrls)
            if conflicts:
                raise ValueError(f"cannot resume {self.path}: " + "; ".join(conflicts))
            self._fh = self.path.open("a", encoding="utf-8")
            self._ensure_newline()
            if any(label not in old_ctrls for label in ctrls):
                self._write({**header, "controllers": {**old_ctrls, **ctrls}})
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = self.path.open("w", encoding="utf-8")
            self._write(header)

    def _ensure_newline(self) -> None:
        # After a crash mid-line, start the next record on a fresh line.
        with self.path.open("rb") as fh:
            fh.seek(0, os.SEEK_END)
            if fh.tell() == 0:
                return
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) != b"\n":
                self._fh.write("\n")

    def _write(self, obj: Mapping[str, Any]) -> None:
        self._fh.write(dumps(obj) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def append(self, record: EpisodeRecord) -> None:
        self._write(record)

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> RecordWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
