"""The results of a sweep: ``OUT/results.csv``, one row per finished cell, appended as it lands.

CSV, not Parquet: a row is appended and flushed the moment a cell finishes, so a killed or
interrupted run leaves a complete file of the cells it finished (a Parquet file is unreadable
until its footer is written on close), a re-run appends to the same file, and nothing beyond
the standard library is needed (pyarrow alone is over 100 MB installed). The sweep's study and
its text are kept beside it (``OUT/sweep.json``, ``OUT/sweep.toml``) for ``sweep report``.
One run at a time writes a folder: `Store.open` takes its lock (`sweep.lock`), `Store.close`
lets it go.

Columns: ``key`` (the cell's configuration as canonical JSON), ``status`` (``ok``; ``stopped``
by a per-cell limit; ``error``: the run raised; ``killed``: it killed its worker every time it
was tried), the configuration fields, the study's figures, then ``states``, ``seconds`` (of the
run, on the worker, wall clock), ``cpu_seconds`` (the worker process's CPU time in the run: what
a cell costs on a machine shared with other work), ``peak_mb`` (the worker's peak resident
memory during the cell), ``worker``, ``limits``, ``error`` and ``finished`` (UTC). A cell is
done when its latest row is ``ok``, or ``stopped`` under the same limits; others run again.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import signal
import threading
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sweep.errors import SweepError
from sweep.lock import FolderLock
from sweep.studies import Study, get
from sweep.sweepfile import Cell, Sweep

__all__ = ["RESULTS", "Store", "decode", "encode", "read_rows", "study_of"]

RESULTS = "results.csv"
META = "sweep.json"
TEXT = "sweep.toml"
TAIL = ("states", "seconds", "cpu_seconds", "peak_mb", "worker", "limits", "error", "finished")


def columns(study: Study) -> tuple[str, ...]:
    """Every column of a study's results file, in order."""
    return ("key", "status", *study.columns, *study.figures, *TAIL)


def encode(value: object) -> str:
    """A value as CSV text (None is empty; floats keep every digit)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def decode(text: str) -> Any:
    """The value `encode` wrote (numbers and booleans come back typed)."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


@contextmanager
def _no_interrupt() -> Iterator[None]:
    """Hold off SIGINT while a row is written, so Ctrl-C never leaves half a row."""
    main = threading.current_thread() is threading.main_thread()
    if main:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        if main:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@dataclass
class Store:
    """An output folder's results file, open for appending."""

    folder: Path
    study: Study
    rows: dict[str, dict[str, Any]]
    """The latest row of every cell in the file, by key."""
    created: bool = False
    """Whether `open` created the folder (`discard` removes it again)."""
    lock: FolderLock | None = None
    """This run's lock on the folder: no other run appends while it is held (`close`)."""

    @property
    def path(self) -> Path:
        return self.folder / RESULTS

    @classmethod
    def open(cls, folder: Path, sweep: Sweep) -> Store:
        """Open (or create) ``folder`` for ``sweep``; refuse a folder holding another study."""
        if folder.exists() and not folder.is_dir():
            raise SweepError(f"--out {folder}: is a file, not a folder")
        meta = folder / META
        if meta.exists():
            found = study_of(folder)
            if found.name != sweep.study.name:
                raise SweepError(
                    f"--out {folder}: holds a sweep of study {found.name}, not "
                    f"{sweep.study.name}: give another folder"
                )
        created = not folder.exists()
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise SweepError(
                f"--out {folder}: cannot write there ({err.strerror or err})"
            ) from None
        lock = FolderLock.take(folder)
        store = cls(folder, sweep.study, {}, created, lock)
        try:
            meta.write_text(json.dumps({"study": sweep.study.name, "sweep": sweep.name}) + "\n")
            (folder / TEXT).write_text(sweep.text)
            store._prepare()
        except OSError as err:
            store.close()
            raise SweepError(
                f"--out {folder}: cannot write there ({err.strerror or err})"
            ) from None
        except BaseException:
            store.close()
            raise
        return store

    def close(self) -> None:
        """Let another run write here (`sweep.lock.FolderLock.release`; again: nothing)."""
        if self.lock is not None:
            self.lock.release()
            self.lock = None

    def discard(self) -> None:
        """Remove the folder `open` created, when no cell was written (a run that could not
        start leaves nothing behind); the store is closed."""
        self.close()
        if self.created and not self.rows:
            for name in (RESULTS, META, TEXT):
                (self.folder / name).unlink(missing_ok=True)
            with contextlib.suppress(OSError):
                self.folder.rmdir()

    def _prepare(self) -> None:
        header = list(columns(self.study))
        if not self.path.exists() or self.path.stat().st_size == 0:
            self._write_line(header)
            return
        _repair_tail(self.path)
        with self.path.open(newline="") as f:
            reader = csv.reader(f)
            found = next(reader, None)
            if found != header:
                raise SweepError(
                    f"--out {self.folder}: {RESULTS} has other columns than study "
                    f"{self.study.name} writes: give another folder"
                )
        self.rows = {row["key"]: row for row in read_rows(self.folder)}

    def done(self, cell: Cell, limits: str) -> bool:
        """Whether ``cell`` has an answer in the file (stopped counts under the same limits)."""
        row = self.rows.get(cell.key)
        if row is None:
            return False
        return bool(
            row["status"] == "ok" or (row["status"] == "stopped" and row["limits"] == limits)
        )

    def status(self, cell: Cell) -> str | None:
        """The status of ``cell``'s latest row (None: not in the file)."""
        row = self.rows.get(cell.key)
        return None if row is None else str(row["status"])

    def append(self, cell: Cell, result: Mapping[str, Any]) -> dict[str, Any]:
        """Write one finished cell (flushed before returning); the row written."""
        row: dict[str, Any] = {"key": cell.key, **cell.config, **result}
        self._write_line([encode(row.get(c)) for c in columns(self.study)])
        self.rows[cell.key] = row
        return row

    def _write_line(self, values: list[str]) -> None:
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(values)
        with _no_interrupt(), self.path.open("a", newline="") as f:
            f.write(buffer.getvalue())
            f.flush()  # to the OS: a killed rolltrack loses nothing (an fsync a row costs ms)


def _repair_tail(path: Path) -> None:
    """Cut a last line left unfinished (a machine that died mid-write) before appending."""
    with path.open("rb+") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        if size == 0:
            return
        f.seek(size - 1)
        if f.read(1) == b"\n":
            return
        f.seek(0)
        data = f.read()
        f.truncate(data.rfind(b"\n") + 1)


def study_of(folder: Path) -> Study:
    """The study whose results ``folder`` holds."""
    meta = folder / META
    try:
        name = json.loads(meta.read_text())["study"]
    except FileNotFoundError:
        raise SweepError(f"{folder}: no sweep results here (no {META})") from None
    except (OSError, ValueError, KeyError, TypeError):
        raise SweepError(f"{meta}: unreadable, not written by rolltrack sweep") from None
    return get(name)


def read_rows(folder: Path) -> list[dict[str, Any]]:
    """The latest row of every cell in ``folder``'s results, typed, in file order."""
    path = folder / RESULTS
    try:
        with path.open(newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header is None:
                return []
            latest: dict[str, dict[str, Any]] = {}
            for values in reader:
                if len(values) != len(header):
                    continue  # an unfinished last line
                row = {
                    c: decode(v) if c not in ("key", "status") else v
                    for c, v in zip(header, values, strict=True)
                }
                latest.pop(row["key"], None)
                latest[row["key"]] = row
    except FileNotFoundError:
        raise SweepError(f"{folder}: no {RESULTS}: run the sweep first") from None
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise SweepError(f"{path}: unreadable ({err})") from None
    return list(latest.values())
