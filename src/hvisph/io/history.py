"""Run history: a CSV file with one row per history output (time, step, dt, energies, momentum, ...).

The column names are fixed when the writer is made and carry their unit (``time_s``, ``dt_s``,
``kinetic_j``, ...). Each row is written and flushed at once, so a run that is killed keeps every row it
wrote (a process kill loses nothing that was flushed to the operating system). Floats are written with
``repr``, the shortest text that reads back to the same double, so the history loses no precision.
A row that cannot be written (disk full, ...) raises :class:`~hvisph.io.runfolder.RunFolderWriteError`
naming the file; the rows before it stay.
"""

from __future__ import annotations

import csv
import io
import numbers
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from hvisph.io.runfolder import atomic_write_text, writing


def _format(column: str, value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    raise TypeError(f"history column {column!r}: value must be a real number, got {value!r}")


class HistoryWriter:
    """Append rows to ``path_csv`` with the given ``columns``.

    A new (or empty) file gets the header row. An existing file is appended to, so a resumed run continues
    its history; its header must equal ``columns`` (else :class:`ValueError` naming the file and both lists).
    Use as a context manager or call :meth:`close`.
    """

    def __init__(self, path_csv: str | os.PathLike, columns: Sequence[str]):
        self.path = Path(path_csv)
        self.columns = tuple(columns)
        if not self.columns:
            raise ValueError("history columns must not be empty")
        bad = [c for c in self.columns if not isinstance(c, str) or not c or any(ch in c for ch in ',"\r\n')]
        if bad or len(set(self.columns)) != len(self.columns):
            raise ValueError(
                f"history columns must be distinct non-empty names without commas, quotes or newlines, "
                f"got {list(self.columns)}"
            )
        existing = _read_header(self.path)
        if existing is not None and existing != self.columns:
            raise ValueError(
                f"{str(self.path)!r} has columns {list(existing)}, but the writer was given {list(self.columns)}"
            )
        with writing(self.path):
            if existing is not None:
                _drop_partial_last_line(self.path)
            self._file = open(self.path, "a", encoding="utf-8", newline="")
        if existing is None:
            self._write_line(self.columns)

    def append(self, row: Mapping[str, float] | None = None, **values: float) -> None:
        """Write one row, given as a mapping and/or keywords; every column must be given, no other."""
        data = {**(row or {}), **values}
        missing = [c for c in self.columns if c not in data]
        unknown = [k for k in data if k not in self.columns]
        if missing or unknown:
            raise ValueError(
                f"history row for {str(self.path)!r}: missing columns {missing}, unknown columns {unknown}"
            )
        self._write_line([_format(c, data[c]) for c in self.columns])

    def discard_after(self, step: int) -> None:
        """Drop rows with ``step`` greater than ``step`` (rows a killed run wrote after its last checkpoint),
        so that a run resumed from that checkpoint does not repeat them. Needs a ``step`` column."""
        if "step" not in self.columns:
            raise ValueError(
                f"{str(self.path)!r}: discard_after needs a 'step' column, columns are {list(self.columns)}"
            )
        self._file.close()
        table = read_history(self.path)
        keep = table["step"] <= step
        lines = [self.columns] + [[_format(c, table[c][i]) for c in self.columns] for i in np.flatnonzero(keep)]
        atomic_write_text(self.path, "".join(",".join(fields) + "\n" for fields in lines))
        with writing(self.path):
            self._file = open(self.path, "a", encoding="utf-8", newline="")

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "HistoryWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _write_line(self, fields: Sequence[str]) -> None:
        with writing(self.path):
            self._file.write(",".join(fields) + "\n")
            self._file.flush()


def _drop_partial_last_line(path: Path) -> None:
    """Cut a last line left without its newline by a kill mid-write, so appended rows start on a new line."""
    with open(path, "rb+") as f:
        data = f.read()
        if not data.endswith(b"\n"):
            f.truncate(data.rfind(b"\n") + 1)


def _read_header(path: Path) -> tuple[str, ...] | None:
    if not path.is_file() or path.stat().st_size == 0:
        return None
    with open(path, encoding="utf-8", newline="") as f:
        return tuple(next(csv.reader(f)))


def read_history(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a history CSV into ``{column: array}``.

    Columns whose every value is an integer literal (``step``) come back as int64, the others as float64.
    A row counts once its newline is written: a last line cut short by a kill mid-write is ignored.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    text = text[: text.rfind("\n") + 1]
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise ValueError(f"{str(path)!r} holds no complete history header line")
    header, body = rows[0], rows[1:]
    for lineno, r in enumerate(body, start=2):
        if len(r) != len(header):
            raise ValueError(f"{str(path)!r} line {lineno}: {len(r)} fields, the header has {len(header)}")
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        texts = [r[j] for r in body]
        if texts and all(_is_int_literal(t) for t in texts):
            out[name] = np.array([int(t) for t in texts], dtype=np.int64)
        else:
            out[name] = np.array([float(t) for t in texts], dtype=np.float64)
    return out


def _is_int_literal(text: str) -> bool:
    body = text[1:] if text[:1] in "+-" else text
    return body.isdigit()

