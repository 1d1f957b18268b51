"""One run at a time appends to an output folder: a second is refused in one line, exit 2,
naming the folder and the holder; a holder that dies holds nothing."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from sim.cli import main
from sweep.errors import SweepError
from sweep.lock import LOCK, FolderLock
from sweep.runner import run_sweep
from sweep.store import RESULTS, read_rows
from sweep.sweepfile import parse

TWO_CELLS = 'study = "calibrate"\n[grid]\nbusy = 0\nindex = "0..1"\n'

ROOT = Path(__file__).resolve().parents[2]


def _run(sweep: Path, out: Path) -> list[str]:
    return ["sweep", "run", str(sweep), "--out", str(out), "--workers", "0"]


def _refusal(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rolltrack: error: "), err
    return err[0]


def test_a_second_run_on_a_held_folder_is_refused_naming_folder_and_holder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep, out = tmp_path / "two.toml", tmp_path / "out"
    sweep.write_text(TWO_CELLS)
    out.mkdir()
    held = FolderLock.take(out)  # the run already writing there is this process
    try:
        assert main(_run(sweep, out)) == 2
        line = _refusal(capsys)
        assert f"--out {out}: another sweep run is writing there" in line, line
        assert f"pid {os.getpid()} on " in line, line
        assert not (out / RESULTS).exists()  # refused before touching the results
    finally:
        held.release()
    assert not (out / LOCK).exists()
    assert main(_run(sweep, out)) == 0
    assert len(read_rows(out)) == 2
    assert not (out / LOCK).exists()  # a run that ended lets go


def test_the_lock_is_held_while_cells_are_appended(tmp_path: Path) -> None:
    out = tmp_path / "out"
    refused: list[str] = []

    def meanwhile(row: dict[str, Any]) -> None:
        with pytest.raises(SweepError) as second:
            FolderLock.take(out)
        refused.append(str(second.value))

    run_sweep(parse(TWO_CELLS), out, workers=0, on_result=meanwhile)
    assert len(refused) == 2 and all(f"pid {os.getpid()}" in r for r in refused), refused
    FolderLock.take(out).release()  # free once the run ended


def test_a_holder_that_died_leaves_a_stale_file_that_blocks_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep, out = tmp_path / "two.toml", tmp_path / "out"
    sweep.write_text(TWO_CELLS)
    out.mkdir()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from pathlib import Path; from sweep.lock import FolderLock; "
            f"lock = FolderLock.take(Path({str(out)!r})); print('held', flush=True); "
            "sys.stdin.read()",
        ],
        cwd=ROOT,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        assert main(_run(sweep, out)) == 2
        assert f"pid {holder.pid} on " in _refusal(capsys)
    finally:
        holder.kill()
        holder.wait(timeout=30)
    assert (out / LOCK).exists()  # killed: it never removed its file
    assert main(_run(sweep, out)) == 0
    assert len(read_rows(out)) == 2
