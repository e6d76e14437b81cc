"""Per-episode records as JSON Lines, appended (and flushed) as episodes finish, so an
interrupted run loses nothing already written and can resume.

Line 1 is a header ``{"type": "run", "settings": ...}``; every other line one episode record. On
resume the header must match the new run's settings (else the records would mix two experiments),
and a truncated last line (the process died mid-write) is ignored.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np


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


def dumps(record: dict[str, Any]) -> str:
    return json.dumps(_clean(record), default=_default, sort_keys=True)


def read_records(path: str | Path) -> tuple[dict[str, Any] | None, list[dict[str, Any]]]:
    """(header or None, episode records) of a JSONL file; unparsable lines are skipped."""
    header, records = None, []
    p = Path(path)
    if not p.exists():
        return None, []
    with p.open(encoding="utf-8") as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                obj = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by an interruption
            if obj.get("type") == "run":
                header = obj
            elif obj.get("type") == "episode":
                records.append(obj)
    return header, records


class RecordWriter:
    """Appends records to ``path``; ``resume`` keeps the existing ones (settings must match)."""

    def __init__(self, path: str | Path, settings: dict[str, Any], *, resume: bool) -> None:
        self.path = Path(path)
        header = {"type": "run", "settings": json.loads(dumps(settings))}
        self.existing: list[dict[str, Any]] = []
        if self.path.exists() and self.path.stat().st_size > 0:
            if not resume:
                raise ValueError(
                    f"records file {self.path} exists: pass resume=True (--resume) to continue "
                    "it, or choose another path"
                )
            old, self.existing = read_records(self.path)
            if old is not None and old.get("settings") != header["settings"]:
                raise ValueError(
                    f"cannot resume {self.path}: it was written with settings {old['settings']}, "
                    f"this run has {header['settings']}"
                )
            self._fh = self.path.open("a", encoding="utf-8")
            self._ensure_newline()
            if old is None:
                self._write(header)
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

    def _write(self, obj: dict[str, Any]) -> None:
        self._fh.write(dumps(obj) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def append(self, record: dict[str, Any]) -> None:
        self._write(record)

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> RecordWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
