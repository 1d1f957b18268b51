"""Every row of issue 17's table, as a regression test: each input gets a clear answer.

Exit codes are those of `sim.errors.EXIT_CODES`: 2 with one line for bad input, 3 for a run a
limit stopped (with a partial report), 130 for Ctrl-C; never a traceback.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import ClassVar

import pytest

from protocol.enumerate import connected_graphs
from sim.cli import main

ROOT = Path(__file__).resolve().parents[1]


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def refused(capsys: pytest.CaptureFixture[str], *argv: str, says: str = "") -> str:
    """Run ``argv``: it must be refused at once in one line saying ``says``."""
    start = time.perf_counter()
    code, out, err = run(capsys, *argv)
    assert code == 2, (code, err)
    assert err.count("\n") == 1 and err.startswith("rolltrack: error: "), err
    assert says in err and "Traceback" not in err
    assert time.perf_counter() - start < 10
    return out


# -- huge sizes: refused before any work, with the largest value that works ---------------------
@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["topologies", "--modules", "2000", "--count"], "--modules must be at most 8"),
        (["topologies", "-n", "1000000000"], "--modules must be at most 8"),
        (["topologies", "-n", "11", "--ports", "F,B,L", "--count"], "at most 10"),
        (["topologies", "-n", "201", "--ports", "F,B", "--count"], "at most 200"),
        (["sim", "roll", "--seconds", "inf"], "--seconds must be positive and at most 3600"),
        (["sim", "roll", "--modules", "1000000000"], "--modules must be at most 40"),
        (["sim", "roll", "--modules", "100000"], "--modules must be at most 40"),
        (["check", "loop", "--modules", "100"], "--modules must be at most 12"),
        (["check", "election", "--modules", "7"], "--modules must be at most 6"),
        (["topology", "show", "0.B-99999999999999.F"], "at most 10,000 modules"),
        (["topology", "show", "n=1000000000 0.B-1.F"], "at most 10,000 modules"),
        (["kinematics", "polygon", "-n", "1000000000"], "--modules must be at most 10,000"),
        (["check", "token-ring", "-n", "1000000000"], "--modules must be at most 100"),
        (["sim", "roll", "-n", "1000"], "--modules must be at most 40"),
    ],
)
def test_a_size_too_large_is_refused_at_once_with_the_limit(
    capsys: pytest.CaptureFixture[str], argv: list[str], says: str
) -> None:
    refused(capsys, *argv, says=says)


def test_graphs_are_grown_without_recursion_on_the_size() -> None:
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(120)
    try:
        assert len(connected_graphs(9, 3)) == 531
    finally:
        sys.setrecursionlimit(limit)


def test_listing_streams_its_first_line_without_counting_first(
    capsys: pytest.CaptureFixture[str],
) -> None:
    start = time.perf_counter()
    code, out, _ = run(capsys, "topologies", "--modules", "8", "--limit", "3")
    assert code == 0 and len(out.splitlines()) == 3
    assert time.perf_counter() - start < 10  # counting first took 38 s


# -- outputs: validated before the run, one policy for folders ----------------------------------
@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["sim", "roll", "--csv", ""], "needs a file or folder name"),
        (["demo", "--out", "existing-file"], "is a file, not a folder"),
        (["demo", "--out", "/dev/full"], "is a file, not a folder"),
        (["check", "mutex", "--variant", "naive", "--trace", ""], "needs a file or folder name"),
        (["check", "mutex", "--variant", "naive", "--trace", "."], "--trace needs a file name"),
        (["check", "mutex", "--variant", "naive", "--trace", "folder"], "is a folder"),
        (["sim", "roll", "--record", "same.gif", "--csv", "same.gif"], "both write same.gif"),
        (["sim", "roll", "--csv", "x.csv", "--summary", "x.messages.csv"], "both write"),
        (["sim", "roll", "--record", "no/such/dir/x.gif"], "there is no folder no/such/dir"),
        (["check", "mutex", "--variant", "naive", "--trace", "no/such/x.svg"], "no folder"),
    ],
)
def test_an_output_that_cannot_be_written_is_refused_before_the_run_and_nothing_is_written(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    argv: list[str],
    says: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "existing-file").write_text("x")
    (tmp_path / "folder").mkdir()
    out = refused(capsys, *argv, says=says)
    assert out == ""
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["existing-file", "folder"]


def test_an_output_that_fails_while_written_is_one_line_not_a_traceback(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, _, err = run(capsys, "check", "mutex", "--variant", "naive", "--trace", "/dev/full")
    assert code == 2 and err.count("\n") <= 2 and "No space left on device" in err
    assert "Traceback" not in err


def test_demo_creates_its_output_folder_with_its_parents(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    target = tmp_path / "a" / "b"
    code, out, err = run(capsys, "demo", "--out", str(target), "--only", "topologies")
    assert code == 0 and (target / "topology_counts.json").exists()
    assert "demo: step 1/1: topologies" in err and str(target) in out


# -- memory: a budget stops the search with a partial report ------------------------------------
def test_the_memory_budget_stops_a_check_with_a_partial_report_and_exit_3(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from protocol.guard import memory_mb

    budget = f"{memory_mb() + 15:.0f}"
    code, out, err = run(capsys, "check", "election", "-n", "5", "--max-memory", budget)
    assert code == 3 and "INCOMPLETE: max_memory" in out and "unknown" in out
    assert "incomplete (max_memory)" in err


def test_running_out_of_memory_anyway_is_exit_3_in_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def exhausted(*args: object, **kwargs: object) -> None:
        raise MemoryError

    monkeypatch.setattr("specs.run.check", exhausted)
    code, _, err = run(capsys, "check", "mutex")
    assert code == 3 and err.count("\n") == 1 and "ran out of memory" in err


@pytest.mark.slow
def test_an_address_space_limit_stops_the_search_before_a_memory_error() -> None:
    # The run: under `ulimit -v` the search died with a MemoryError traceback.
    script = (  # the limit is set once the libraries are loaded: 100 MB of room for the search
        "import resource, sys; from sim.cli import main; import specs.loop_models; "
        "from protocol.guard import _address_space_mb; "
        "room = int((_address_space_mb() + 100) * 2**20); "
        "resource.setrlimit(resource.RLIMIT_AS, (room, room)); "
        "sys.exit(main(['check', 'loop', '-n', '11', '--format', 'json']))"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        check=False,
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert done.returncode == 3, done.stderr[-500:]
    assert json.loads(done.stdout)["stopped"] == "max_memory"
    assert "Traceback" not in done.stderr


# -- flags: every model honours or refuses every flag -------------------------------------------
@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["check", "token-ring", "--topology", "0.B-1.F"], "it takes no --topology"),
        (["check", "mutex", "--modules", "3"], "the mutex is two modules"),
        (["check", "coins", "--topology", "0.B-1.F"], "it takes no --topology"),
        (["check", "token-ring", "--network", "unordered"], "it does not take --network"),
        (["check", "coins", "--delay", "2"], "it does not take --delay 2"),
        (["topologies", "-n", "3", "--count", "--limit", "2"], "--count and --limit"),
        (["topologies", "-n", "3", "--count", "--check", "loop"], "--count and --check"),
        (["topologies", "-n", "3", "--delay", "2"], "--delay needs --check"),
        (["topologies", "-n", "3", "--param", "timeout=3"], "--param needs --check"),
        (["check", "loop", "--protocol", "fixed", "--variant", "no-number"], "no --protocol"),
        (["check", "token-ring", "--network", "fifo,unordered"], "both fifo and unordered"),
        (["check", "token-ring", "--network", ""], "empty network spec"),
        (["analyze", "ringsize", "-n", "3", "--ids", "2", "--seed", "5"], "--seed needs --sample"),
        (["analyze", "election", "-n", "3", "--max-states", "0"], "--max-states must be at least"),
    ],
)
def test_a_flag_the_model_ignores_or_a_conflict_is_refused_with_the_reason(
    capsys: pytest.CaptureFixture[str], argv: list[str], says: str
) -> None:
    refused(capsys, *argv, says=says)


# -- messages: worded for what the user typed ---------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["topology", "show", "0.B-1.F 1.F-0.B"], "link 0.B-1.F is given twice"),
        (["topology", "show", "0.B-1.F 0.F-1.B"], "(--multi allows more)"),
        (["sim", "roll", "--seed", "-1"], "--seed must be at least 0"),
        (["sim", "roll", "-n", "16"], "at most 14 at the default θ"),
        (
            ["topologies", "-n", "3", "--ports", "F,B", "--check", "loop", "--param", "protocol=x"],
            "--param protocol takes paper, fixed",
        ),
        (["check", "token-ring", "-n", "1"], "--modules must be at least 2"),
    ],
)
def test_messages_name_the_flag_and_the_reason(
    capsys: pytest.CaptureFixture[str], argv: list[str], says: str
) -> None:
    refused(capsys, *argv, says=says)


def test_a_long_input_is_not_echoed_back_whole(capsys: pytest.CaptureFixture[str]) -> None:
    for text in ("0.B-1.Q" + "x" * 100_000, "0.B-1.F " * 20_000 + "x", "x" * 100_000):
        code, _, err = run(capsys, "topology", "show", text)
        assert code == 2 and err.count("\n") == 1 and len(err) < 300


# -- --version, stdin -----------------------------------------------------------------------------
def test_version_is_printed(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.startswith("rolltrack ")


def test_a_dash_reads_the_topology_from_stdin(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("0.B-1.F 1.B-2.F 2.B-0.F\n"))
    code, out, _ = run(capsys, "topology", "show", "-")
    assert code == 0 and "rolling-track loops: [0 1 2] size 3" in out
    monkeypatch.setattr("sys.stdin", io.StringIO("0.B-1.F 1.B-2.F 2.B-0.F"))
    code, out, _ = run(capsys, "check", "token-ring", "-n", "3", "--topology", "-")
    assert code == 0  # the very ring the token ring runs on: honoured


def test_gui_without_a_display_is_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    refused(capsys, "sim", "roll", "--gui", says="--gui needs a display")


# -- progress on stderr for every long command ----------------------------------------------------
class _Recorder:
    units: ClassVar[set[str]] = set()

    def __init__(self) -> None:
        pass

    def __call__(self, unit: str, done: float, total: float | None) -> None:
        _Recorder.units.add(unit)

    def close(self) -> None:
        pass


@pytest.mark.parametrize(
    ("argv", "unit"),
    [
        (["analyze", "election", "-n", "4", "--ids", "2"], "states"),
        (["topologies", "-n", "6", "--count"], "graphs"),
        (["topologies", "-n", "3", "--ports", "F,B"], "configurations"),
        (["check", "mutex"], "states"),
        (["sim", "roll", "--seconds", "0.1"], "simulated s"),
    ],
)
def test_long_commands_report_progress(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    argv: list[str],
    unit: str,
) -> None:
    monkeypatch.setattr("sim.cli.Bars", _Recorder)
    _Recorder.units = set()
    code, _, _ = run(capsys, *argv)
    assert code in (0, 1) and unit in _Recorder.units


def test_progress_bars_fall_back_to_ascii_where_the_terminal_cannot_draw_blocks() -> None:
    import io

    from protocol.commands.progress import Bars

    class AsciiTerminal(io.StringIO):
        encoding = "ascii"

        def isatty(self) -> bool:
            return True

    screen = AsciiTerminal()
    bars = Bars(screen, delay=0.0)
    for done in range(0, 101, 10):
        bars("states", done, 100)
    bars.close()
    assert screen.getvalue() and screen.getvalue().isascii()


# -- encoding and Ctrl-C: the real process --------------------------------------------------------
def _rolltrack(*argv: str, env: dict[str, str] | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "sim.cli", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env={**os.environ, **(env or {})},
        # A worker that ignores Ctrl-C would pass that on; the child must see it.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # noqa: PLW1509
    )


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.slow
def test_a_terminal_that_cannot_print_theta_gets_it_spelled_out() -> None:
    proc = _rolltrack("sim", "roll", "--seconds", "0.1", env={"PYTHONIOENCODING": "ascii"})
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-500:]
    assert "theta = 90 deg" in out and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.parametrize("gap", [None, 0.0005, 0.02])
def test_ctrl_c_once_or_twice_leaves_the_partial_table_and_exit_130(gap: float | None) -> None:
    proc = _rolltrack("check", "loop", "-n", "9")
    while _cpu_seconds(proc.pid) < 3:  # imports done, the search under way (whatever the load)
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    if gap is not None:
        time.sleep(gap)
        proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 130 and "Traceback" not in err
    assert "INCOMPLETE: interrupted" in out and "interrupted: the table above is partial" in err


def test_the_readme_documents_every_exit_code() -> None:
    from sim.errors import EXIT_CODES

    text = (ROOT / "README.md").read_text()
    assert all(f"\n| {code} | " in text for code in EXIT_CODES)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["check", "recovery", "--retransmit", "3"], "give --reading fixed"),
        (["check", "recovery", "--settle", "2"], "never reads it"),
        (["check", "recovery", "--advance", "return", "--period", "2"], "never reads it"),
        (["check", "modes", "--command-budget", "2"], "--command-budget needs --commands"),
        (["check", "modes", "--steps", "1000000000"], "--steps must be at most 9"),
        (["check", "loop", "--numbers", "1000000000"], "--numbers must be at most 64"),
        (["check", "loop", "--delay", "1000000000"], "--delay must be at most 64"),
        (["check", "recovery", "-n", "1"], "--modules must be at least 2"),
    ],
)
def test_the_new_models_honour_or_refuse_their_flags_too(
    capsys: pytest.CaptureFixture[str], argv: list[str], says: str
) -> None:
    refused(capsys, *argv, says=says)
