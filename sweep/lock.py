"""One writer per output folder: an OS lock on ``OUT/sweep.lock`` while a run appends there.

Two ``rolltrack sweep run`` on the same ``--out`` would both append to ``results.csv`` (and
the second would cut what it takes for the first's unfinished last line): the second is
refused, naming the folder and the holder. The lock is ``fcntl.flock`` on the file, so the
kernel releases it when the holding process dies however it dies (a crashed or killed run
blocks nothing: its stale file is taken over). The file holds the holder's pid, host and start
time, for the refusal; a clean release removes it. Between opening and locking, the file may
have been released and removed by its holder: the lock is taken again on the file now at the
path, so two runs never hold two different files.

A lock on a network file system is only as good as its ``flock``: a cluster sharing ``--out``
over NFS should give each run its own folder.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import socket
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import IO

from sweep.errors import SweepError

__all__ = ["LOCK", "FolderLock"]

LOCK = "sweep.lock"


@dataclass
class FolderLock:
    """The lock of one output folder, held from `take` until `release` (or the process dies)."""

    path: Path
    _file: IO[str] | None = None

    @classmethod
    def take(cls, folder: Path) -> FolderLock:
        """Lock ``folder`` (which exists) for this process, or refuse in one line naming the
        folder and the run holding it."""
        path = folder / LOCK
        while True:
            try:
                file = path.open("a+")
            except OSError as err:
                raise SweepError(
                    f"--out {folder}: cannot write there ({err.strerror or err})"
                ) from None
            try:
                fcntl.flock(file, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                file.seek(0)
                holder = file.read(200).strip() or "a run starting now"
                file.close()
                raise SweepError(
                    f"--out {folder}: another sweep run is writing there ({holder}): wait for "
                    "it to end or give another folder"
                ) from None
            if _same_file(file, path):
                break
            file.close()  # released and removed meanwhile: lock the file now at the path
        when = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
        file.seek(0)
        file.truncate()
        file.write(f"pid {os.getpid()} on {socket.gethostname()} since {when}\n")
        file.flush()
        return cls(path, file)

    def release(self) -> None:
        """Remove the lock file and unlock (again: nothing)."""
        if self._file is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()
        self._file.close()  # closing the last descriptor releases the flock
        self._file = None


def _same_file(file: IO[str], path: Path) -> bool:
    try:
        here = path.stat()
    except FileNotFoundError:
        return False
    mine = os.fstat(file.fileno())
    return (here.st_dev, here.st_ino) == (mine.st_dev, mine.st_ino)
