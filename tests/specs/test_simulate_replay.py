"""rolltrack simulate and replay: seeded walks judged by the model's properties, traces as
structured JSON that replay on the model that produced them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sim.cli import main

BUGGY = ["simulate", "election", "-n", "3", "--variant", "no-clash-bit", "--runs", "20"]


def test_a_walk_finds_the_known_bug_and_its_saved_trace_replays(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    saved, chart = tmp_path / "walk.json", tmp_path / "walk.svg"
    assert main([*BUGGY, "--save", str(saved), "--trace", str(chart)]) == 1
    out = capsys.readouterr().out
    assert "at most one leader" in out and "violated in" in out
    assert chart.read_text().startswith("<svg")
    data = json.loads(saved.read_text())
    assert data["command"][:2] == ["simulate", "election"]
    trace = data["traces"]["at most one leader"]
    assert trace["verdict"] == "violated"
    first = trace["steps"][0]["state"]
    # structured states: each module's local state as data, not rendered text
    assert isinstance(first["modules"][0], dict) and "status" in first["modules"][0]
    assert all("to" in m and "message" in m for m in first["in_flight"])
    assert main(["replay", str(saved)]) == 0
    assert "at most one leader: violated" in capsys.readouterr().out


def test_walks_are_the_same_for_a_seed(capsys: pytest.CaptureFixture[str]) -> None:
    outputs = []
    for _ in range(2):
        main([*BUGGY, "--seed", "5", "--format", "json"])
        outputs.append(json.loads(capsys.readouterr().out))
    assert outputs[0] == outputs[1]


def test_a_correct_model_holds_on_every_walk(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "election", "-n", "6", "--runs", "4", "--length", "300"]) == 0
    out = capsys.readouterr().out
    assert "at most one leader" in out and "held on every walk" in out
    assert "not judged" in out  # the deadlock property needs the exhaustive check


def test_a_check_violation_in_json_replays(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(["check", "election", "-n", "3", "--variant", "no-clash-bit", "--format", "json"]) == 1
    )
    data = json.loads(capsys.readouterr().out)
    assert data["format"] == "rolltrack/traces" and data["command"][0] == "check"
    path = tmp_path / "check.json"
    path.write_text(json.dumps(data))
    assert main(["replay", str(path)]) == 0
    assert "replayed: reproduced" in capsys.readouterr().out


def _tampered(tmp_path: Path, change: str) -> Path:
    path = tmp_path / "walk.json"
    main([*BUGGY, "--save", str(path)])
    data = json.loads(path.read_text())
    steps = data["traces"]["at most one leader"]["steps"]
    if change == "branch":
        steps[0]["branch"] = 10_000
    elif change == "action":
        steps[1]["action"]["a"] = 99
    else:
        steps[-1]["state"]["text"] = "somewhere else"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    ("change", "message"),
    [("branch", "out of range"), ("action", "not enabled"), ("state", "another state")],
)
def test_a_trace_the_model_does_not_take_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: str, message: str
) -> None:
    path = _tampered(tmp_path, change)
    capsys.readouterr()
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["simulate", "election", "-n", "3", "--runs", "0"], "--runs must be at least 1"),
        (
            ["simulate", "election", "-n", "3", "--runs", "100000", "--length", "1000"],
            "--runs x --length must be at most",
        ),
        (["simulate", "election", "-n", "3", "--save", "."], "--save needs a file name"),
        (["replay", "/no/such/file.json"], "No such file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_a_liveness_lasso_replays_and_a_broken_lasso_is_not_reproduced(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["check", "loop", "-n", "3", "--format", "json"]) == 1
    data = json.loads(capsys.readouterr().out)
    name = "no false loop once settled"
    assert data["traces"][name]["kind"] == "stabilises"
    path = tmp_path / "lasso.json"
    path.write_text(json.dumps(data))
    assert main(["replay", str(path)]) == 0
    assert f"{name}: violated in 24 steps, replayed: reproduced" in capsys.readouterr().out
    data["traces"] = {name: data["traces"][name]}
    data["traces"][name]["loop_start"] = 0  # the last state does not return to the first
    path.write_text(json.dumps(data))
    assert main(["replay", str(path)]) == 1
    assert "NOT reproduced" in capsys.readouterr().out


def test_the_walks_are_a_typed_configuration_the_same_from_python_and_the_cli(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``simulate``'s flags are `specs.walks.WalkConfig`'s; its JSON records the walks, and
    Python's `walk` finds the same violation in the same steps for the same seed."""
    from protocol.config import ConfigError
    from specs.election import ElectionConfig
    from specs.registry import build
    from specs.walks import WalkConfig, walk

    assert main([*BUGGY, "--seed", "5", "--format", "json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["walks"] == {"runs": 20, "length": 500, "seed": 5, "environment": 0.05}
    built = build("election", ElectionConfig(modules=3, variant="no-clash-bit"))
    found = walk(built, WalkConfig.from_mapping(data["walks"])).violations["at most one leader"]
    assert len(found) == len(data["traces"]["at most one leader"]["steps"]) - 1
    with pytest.raises(ConfigError, match=r"^`runs` x `length` must be at most 50,000,000"):
        WalkConfig(runs=1_000, length=100_000)
    assert main(["simulate", "election", "--runs", "1000", "--length", "100000"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rolltrack: error: --runs x --length must be at most 50,000,000")
