"""Sweeps on a LocalCluster of two worker processes on loopback: the same answers as the
serial run, nothing lost when a worker dies mid-cell, resuming skips what is done, and Ctrl-C
or losing the scheduler (or the whole cluster) mid-sweep leaves a complete file of the finished
cells."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from sweep import runner
from sweep.runner import run_sweep
from sweep.store import RESULTS, read_rows
from sweep.sweepfile import parse

SMALL = parse(
    'study = "loop-verdicts"\n[grid]\nmodules = 3\ndelay = 1\nreading = "all"\n'
    'configuration = "all"\n'
)
"""24 cells: the 6 FRONT/BACK configurations of 3 modules under every reading."""

FIGURES = ("topology", "kind", "truth", "settles_to", "right", "states", "status")


def _answers(out: Path) -> dict[str, tuple[Any, ...]]:
    return {r["key"]: tuple(r[f] for f in FIGURES) for r in read_rows(out)}


def calibrate(cells: int, seconds: float) -> str:
    return f'study = "calibrate"\n[grid]\nbusy = {seconds}\nindex = "0..{cells - 1}"\n'


def test_a_small_sweep_on_two_workers_gives_the_serial_answers(client: Any, tmp_path: Path) -> None:
    serial = run_sweep(SMALL, tmp_path / "serial", workers=0)
    spread = run_sweep(SMALL, tmp_path / "dask", client=client)
    assert serial.ok == spread.ok == 24 and spread.failed == 0
    assert _answers(tmp_path / "serial") == _answers(tmp_path / "dask")
    workers = {r["worker"] for r in read_rows(tmp_path / "dask")}
    assert len(workers) == 2  # both workers took cells
    # the committed finding: the paper is right on the rolling loop only, the fix everywhere
    right = {
        reading: sum(r["right"] for r in read_rows(tmp_path / "dask") if r["reading"] == reading)
        for reading in ("paper", "fixed")
    }
    assert right == {"paper": 1, "fixed": 6}


def test_the_report_prints_the_verdict_table_and_draws_its_grid(
    client: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from sim.cli import main

    run_sweep(SMALL, tmp_path / "out", client=client)
    capsys.readouterr()
    assert main(["sweep", "report", str(tmp_path / "out")]) == 0
    table = capsys.readouterr().out
    assert "n = 3, D = 1: 6 configurations checked under some reading" in table
    assert "| paper | 1 of 6 |" in table and "| fixed | 6 of 6 |" in table
    assert (tmp_path / "out" / "plot.png").stat().st_size > 1000


def test_killing_a_worker_mid_cell_loses_only_that_cell_which_is_retried(
    client: Any, tmp_path: Path
) -> None:
    sweep = parse(calibrate(12, 0.6))
    pids: dict[str, int] = client.run(os.getpid)
    killed: list[int] = []

    def kill_one(row: dict[str, Any]) -> None:
        if killed:
            return
        for address, keys in client.processing().items():
            if keys and address in pids:  # a worker with a cell in hand
                os.kill(pids[address], signal.SIGKILL)
                killed.append(pids[address])
                return

    summary = run_sweep(sweep, tmp_path / "out", client=client, on_result=kill_one)
    rows = read_rows(tmp_path / "out")
    assert killed, "no worker was busy to be killed"
    assert summary.ok == 12 and summary.failed == 0
    assert sorted(r["index"] for r in rows) == list(range(12))
    assert all(r["status"] == "ok" and r["value"] == r["index"] ** 2 for r in rows)
    lines = (tmp_path / "out" / RESULTS).read_text().splitlines()
    assert len(lines) == 1 + 12  # every cell once: the lost one was run again, elsewhere
    client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker


def test_resuming_skips_the_cells_already_done(client: Any, tmp_path: Path) -> None:
    sweep = parse(calibrate(10, 0))
    first = run_sweep(sweep, tmp_path / "out", client=client, cells=sweep.cells()[:4])
    assert (first.ok, first.skipped) == (4, 0)
    path = tmp_path / "out" / RESULTS
    with path.open("a") as f:  # a machine that died mid-write leaves half a row
        f.write('"{""fail"":false,""index"":9')
    again = run_sweep(sweep, tmp_path / "out", client=client)
    assert (again.cells, again.skipped, again.ok) == (10, 4, 6)
    assert len(path.read_text().splitlines()) == 1 + 10
    assert run_sweep(sweep, tmp_path / "out", client=client).skipped == 10


def test_a_failing_cell_is_recorded_and_run_again_on_resume(client: Any, tmp_path: Path) -> None:
    sweep = parse('study = "calibrate"\n[grid]\nbusy = 0\nindex = [1, 2]\nfail = [false, true]\n')
    summary = run_sweep(sweep, tmp_path / "out", client=client)
    assert (summary.ok, summary.failed) == (2, 2)
    errors = [r["error"] for r in read_rows(tmp_path / "out") if r["status"] == "error"]
    assert sorted(errors) == [  # in the order they finished, on either worker
        "RuntimeError: calibrate cell 1 fails as asked",
        "RuntimeError: calibrate cell 2 fails as asked",
    ]
    assert run_sweep(sweep, tmp_path / "out", client=client).skipped == 2


def test_a_cell_over_its_time_limit_is_stopped_not_lost(tmp_path: Path) -> None:
    sweep = parse(calibrate(1, 30) + "[limits]\nmax_seconds = 0.3\n")
    summary = run_sweep(sweep, tmp_path / "out", workers=0)
    (row,) = read_rows(tmp_path / "out")
    assert summary.stopped == 1 and row["status"] == "stopped"
    assert "0.3 s" in row["error"] and row["seconds"] < 5
    assert run_sweep(sweep, tmp_path / "out", workers=0).skipped == 1  # same limits: done


@pytest.mark.slow
def test_ctrl_c_leaves_a_complete_file_of_the_finished_cells(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(calibrate(40, 0.3))
    out = tmp_path / "out"
    rolltrack = Path(sys.executable).with_name("rolltrack")
    words = [str(rolltrack), "sweep", "run", str(sweep), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(
        words,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a test run in the background of a non-interactive shell inherits SIGINT ignored,
        # and so would the sweep (as a backgrounded job should): Ctrl-C as at a terminal
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # noqa: PLW1509
    )
    results = out / RESULTS
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        if results.exists() and len(results.read_text().splitlines()) >= 4:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "rolltrack: interrupted" in stderr
    assert "run again to resume" in stdout
    text = results.read_text()
    assert text.endswith("\n")
    rows = read_rows(out)
    assert 3 <= len(rows) < 40 and len(text.splitlines()) == 1 + len(rows)
    assert all(r["status"] == "ok" for r in rows)


Cluster = tuple[str, "subprocess.Popen[bytes]", "subprocess.Popen[bytes]"]


def _spawn(words: list[str]) -> subprocess.Popen[bytes]:
    """A process of its own session (a process group to kill whole), quiet."""
    return subprocess.Popen(
        words, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )


@pytest.fixture
def remote_cluster(tmp_path: Path) -> Iterator[Cluster]:
    """A scheduler and one worker of one thread, each its own process (group) on loopback,
    as ``dask scheduler`` and ``dask worker`` start them on a cluster: (address, both)."""
    dask = str(Path(sys.executable).with_name("dask"))
    info = tmp_path / "scheduler.json"
    scheduler = _spawn(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(info)]
    )  # fmt: skip
    procs = [scheduler]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() or not info.read_text().strip():
            assert time.monotonic() < deadline and scheduler.poll() is None, "no scheduler"
            time.sleep(0.05)
        address = json.loads(info.read_text())["address"]
        worker = _spawn(
            [dask, "worker", "--scheduler-file", str(info), "--nthreads", "1", "--nworkers", "1",
             "--no-dashboard"]
        )  # fmt: skip
        procs.append(worker)
        yield address, scheduler, worker
    finally:
        for proc in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)


@pytest.mark.slow
@pytest.mark.parametrize("lose", ["scheduler", "whole cluster"])
def test_losing_the_scheduler_mid_sweep_leaves_a_complete_file_and_says_so(
    remote_cluster: Cluster,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    lose: str,
) -> None:
    from sim.cli import main

    address, scheduler, worker = remote_cluster
    monkeypatch.setattr(runner, "SCHEDULER_TIMEOUT", 2.0)  # the client's reconnection window
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(calibrate(30, 0.1))
    out = tmp_path / "out"
    results = out / RESULTS
    killed = threading.Event()

    def kill_after_three_cells() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if results.exists() and len(results.read_text().splitlines()) >= 1 + 3:
                os.killpg(scheduler.pid, signal.SIGKILL)
                if lose == "whole cluster":
                    os.killpg(worker.pid, signal.SIGKILL)
                killed.set()
                return
            time.sleep(0.02)

    watcher = threading.Thread(target=kill_after_three_cells, daemon=True)
    watcher.start()
    started = time.monotonic()
    code = main(["sweep", "run", str(sweep), "--scheduler", address, "--out", str(out)])
    watcher.join()
    captured = capsys.readouterr()
    assert killed.is_set(), "the sweep ended before three cells were in"
    assert time.monotonic() - started < 60  # not waiting for ever on tasks that never finish
    assert code == 3, captured.err
    text = results.read_text()
    rows = read_rows(out)
    assert text.endswith("\n") and len(text.splitlines()) == 1 + len(rows)  # complete rows only
    assert 3 <= len(rows) < 30 and all(r["status"] == "ok" for r in rows)
    assert "Traceback" not in captured.err
    said = [line for line in captured.err.splitlines() if line.startswith("sweep: the scheduler")]
    assert said == [
        f"sweep: the scheduler went away: {30 - len(rows)} cells not run; the {len(rows)} "
        f"finished are in {results}: run again to resume"
    ], captured.err
    # and a re-run (here one by one, without Dask) does only the cells that were lost
    again = run_sweep(parse(calibrate(30, 0.1)), out, workers=0)
    assert (again.skipped, again.ok) == (len(rows), 30 - len(rows))
    assert sorted(r["index"] for r in read_rows(out)) == list(range(30))


def test_a_worker_stops_a_cell_at_its_cpu_budget(client: Any, tmp_path: Path) -> None:
    sweep = parse(calibrate(2, 30) + "[limits]\nmax_cpu_seconds = 0.2\n")
    summary = run_sweep(sweep, tmp_path / "out", client=client)
    rows = read_rows(tmp_path / "out")
    assert summary.stopped == 2 and all(r["status"] == "stopped" for r in rows)
    assert all(r["error"] == "stopped after 0.2 CPU s (the CPU time budget)" for r in rows)
    assert all(r["seconds"] < 30 for r in rows)  # long before the cell's 30 s of spinning
