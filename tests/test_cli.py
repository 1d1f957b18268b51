"""The ``rolltrack`` command in-process: exit codes, output, and one-line errors on bad input."""

from __future__ import annotations

import json

import pytest

from protocol.groundtruth import rolling_loops
from protocol.topology import Topology
from sim.cli import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_topologies_lists_the_front_back_configurations(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "topologies", "--modules", "6", "--ports", "F,B")
    assert code == 0 and len(out.splitlines()) == 45


def test_topologies_counts_by_burnside(capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "topologies", "-n", "2", "--count")[1] == "21\n"
    _code, out, _ = run(capsys, "topologies", "-n", "4", "--count", "--format", "json")
    assert json.loads(out)["count"] == 12_328_935


def test_loops_only_and_trees_filter_the_stream(capsys: pytest.CaptureFixture[str]) -> None:
    _, out, _ = run(capsys, "topologies", "-n", "6", "--ports", "F,B", "--loops-only")
    (line,) = out.splitlines()
    assert [lp.size for lp in rolling_loops(Topology.parse(line))] == [6]
    _, out, _ = run(capsys, "topologies", "-n", "6", "--ports", "F,B", "--trees", "--count")
    assert out == "36\n"


def test_json_and_jsonl_formats_are_valid_and_limited(capsys: pytest.CaptureFixture[str]) -> None:
    _, out, _ = run(capsys, "topologies", "-n", "3", "--format", "json", "--limit", "5")
    data = json.loads(out)
    assert len(data) == 5 and {"text", "modules", "links"} <= set(data[0])
    _, out, _ = run(capsys, "topologies", "-n", "3", "--format", "jsonl", "--limit", "3")
    assert [json.loads(line)["modules"] for line in out.splitlines()] == [3, 3, 3]


def test_topology_show_prints_the_ground_truth_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "topology", "show", "0.B-1.F 1.B-2.F 2.B-0.F 2.L-3.F")
    assert code == 0
    assert "rolling-track loops: [0 1 2] size 3" in out and "3       FT" in out


def test_topology_show_json(capsys: pytest.CaptureFixture[str]) -> None:
    _, out, _ = run(
        capsys, "topology", "show", "0.B-1.F 1.B-2.B 2.F-3.B 3.F-0.F", "--format", "json"
    )
    data = json.loads(out)
    assert data["rolling_loops"] == [] and data["misoriented_loops"][0]["size"] == 4


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["topology", "show", "0.X-1.F"], "unknown port 'X'"),
        (["topology", "show", "0.B-1.F 0.B-2.F"], "port 0.B is used by two links"),
        (["topology", "show", "0.B-0.F"], "joins module 0 to itself"),
        (["topology", "show", "zero-one"], "malformed link 'zero-one'"),
        (["topologies", "--modules", "0"], "--modules must be at least 1"),
        (["topologies", "--modules", "3", "--ports", "F,Q"], "unknown port 'Q'"),
        (["topologies", "--modules", "three"], "invalid int value: 'three'"),
        (["topologies"], "the following arguments are required: --modules"),
        (["no-such-command"], "invalid choice: 'no-such-command'"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], needle: str
) -> None:
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("rolltrack: error: ") and needle in err


def test_loops_among_trees_are_none_at_once(capsys: pytest.CaptureFixture[str]) -> None:
    # found by the CLI fuzz suite: the listing examined every tree of 6 modules (minutes, with
    # no line to show for it) before printing nothing; a tree has no cycle, so no loop
    code, out, _ = run(capsys, "topologies", "-n", "6", "--loops-only", "--trees")
    assert code == 0 and out == ""


def test_a_filtered_listing_stops_at_its_budget() -> None:
    from protocol.enumerate import configurations
    from protocol.guard import BudgetError, Guard, guarded

    with guarded(Guard(max_seconds=0.0)), pytest.raises(BudgetError):
        next(configurations(6, loops_only=True), None)  # nothing passes for many assignments
