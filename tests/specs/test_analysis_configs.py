"""Typed configurations of the ``analyze`` and ``export`` studies (issue 16): the flags generated
from the dataclass, one refusal naming the field (from Python) or the flag (from the command
line), a study saved with --save-config and re-run with --config to the same numbers, and every
``analyze --format json`` result recording the configuration that produced it."""

from __future__ import annotations

import argparse
import json
import re
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from protocol.config import Config, ConfigError, load_mapping, options_of
from protocol.guard import Guard, current, guarded
from sim.cli import build_parser, main
from specs.analyses import analyse
from specs.analysis_config import (
    ANALYSES,
    ComposeAnalysisConfig,
    ElectionAnalysisConfig,
    PrismSleConfig,
    RecoveryAnalysisConfig,
    RingSizeAnalysisConfig,
)
from specs.commands import analyze, export
from specs.export import election, study_of
from specs.export_config import (
    EXPORTS,
    ElectionExportConfig,
    LoopExportConfig,
    RecoveryExportConfig,
    RingSizeExportConfig,
)
from specs.study_config import Limits, bounded

ROOT = Path(__file__).resolve().parents[2]
FILES = {"config", "save_config", "help"}
"""The flags of a study that are no field: the file options (and --help)."""


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _leaf(*path: str) -> argparse.ArgumentParser:
    parser = build_parser()[0]
    for name in path:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = sub.choices[name]
    return parser


STUDIES = [("analyze", name, cls, analyze.Output) for name, cls in ANALYSES.configs.items()] + [
    ("export", name, cls, export.Output) for name, cls in EXPORTS.configs.items()
]


# -- the flags are the fields ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("command", "name", "cls", "output"), STUDIES, ids=[f"{c} {n}" for c, n, _, _ in STUDIES]
)
def test_every_flag_of_a_study_is_a_field_with_its_default(
    command: str, name: str, cls: type[Config], output: type[Config]
) -> None:
    parser = _leaf(command, name)
    actions = {a.dest: a for a in parser._actions if a.dest not in FILES}
    fields = {**options_of(cls), **options_of(output)}
    assert set(actions) == set(fields)  # every field a flag, no flag without a field
    for field, (_, _, default, meta) in fields.items():
        action = actions[field]
        assert action.default == default, field
        assert action.help == meta.help, field
        assert (meta.short in action.option_strings) if meta.short else True, field
        assert not action.required, field  # a field without default is refused by the config


def test_the_command_modules_declare_no_flag_by_hand() -> None:
    for module in ("analyze", "export"):
        source = (ROOT / "specs" / "commands" / f"{module}.py").read_text()
        assert "add_argument" not in source and "default=" not in source, module


def test_both_commands_share_the_limits() -> None:
    for cls in [*ANALYSES.configs.values(), *EXPORTS.configs.values()]:
        if cls is not RecoveryAnalysisConfig:  # it explores no budgeted model
            assert issubclass(cls, Limits), cls.__name__
            assert {"max_states", "max_memory"} <= set(cls.fields())


# -- one refusal, naming the field or the flag ----------------------------------------------------
REFUSED: list[tuple[type[Config], dict[str, Any], str, list[str], str]] = [
    (
        ElectionAnalysisConfig,
        {},
        "modules needs a value",
        ["analyze", "election"],
        "rolltrack analyze election: the following arguments are required: --modules/-n",
    ),
    (
        ElectionAnalysisConfig,
        {"modules": 1},
        "modules must be at least 2, got 1",
        ["analyze", "election", "-n", "1"],
        "--modules must be at least 2, got 1",
    ),
    (
        ElectionAnalysisConfig,
        {"modules": 3, "ids": 1},
        "ids 1: with ids 1..1 every module draws the same id every round",
        ["analyze", "election", "-n", "3", "--ids", "1"],
        "--ids 1: with ids 1..1 every module draws the same id every round",
    ),
    (
        ElectionAnalysisConfig,
        {"modules": 2, "ids": 17},
        "ids 17: the exact analysis takes up to 16 ids",
        ["analyze", "election", "-n", "2", "--ids", "17"],
        "--ids 17: the exact analysis takes up to 16 ids",
    ),
    (
        ElectionAnalysisConfig,
        {"modules": 3, "links": "unordered", "rounds": "none"},
        "rounds none with `links` unordered: without round numbers",
        ["analyze", "election", "-n", "3", "--links", "unordered", "--rounds", "none"],
        "--rounds none with --links unordered: without round numbers",
    ),
    (
        ElectionAnalysisConfig,
        {"modules": 6, "ids": 6, "max_states": 10},
        "modules 6 drawing from 1..6 give 6^6 first draws, more than `max_states` 10 allows",
        ["analyze", "election", "-n", "6", "--ids", "6", "--max-states", "10"],
        "--modules 6 drawing from 1..6 give 6^6 first draws, more than --max-states 10 allows",
    ),
    (
        ElectionAnalysisConfig,
        {"modules": 3, "max_memory": 0.5},
        "max_memory must be at least 1, got 0.5",
        ["analyze", "election", "-n", "3", "--max-memory", "0.5"],
        "--max-memory must be at least 1, got 0.5",
    ),
    (
        RingSizeAnalysisConfig,
        {"modules": 3, "ids": 2, "seed": 5},
        "seed needs `sample`: it seeds the random runs of `sample`",
        ["analyze", "ringsize", "-n", "3", "--ids", "2", "--seed", "5"],
        "--seed needs --sample: it seeds the random runs of --sample",
    ),
    (
        RingSizeAnalysisConfig,
        {"modules": 4, "ids": 2, "sample": 5, "links": "unordered"},
        "sample needs fifo links",
        ["analyze", "ringsize", "-n", "4", "--ids", "2", "--sample", "5", "--links", "unordered"],
        "--sample needs fifo links",
    ),
    (
        RingSizeAnalysisConfig,
        {"modules": 4, "ids": 2, "sample": 10**7},
        "at most 1,000,000 runs may be sampled (`sample`;",
        ["analyze", "ringsize", "-n", "4", "--ids", "2", "--sample", "10000000"],
        "at most 1,000,000 runs may be sampled (--sample;",
    ),
    (
        ComposeAnalysisConfig,
        {"modules": 3, "ids": 2, "quiet": 0, "delay": 0},
        "quiet must be at least 1, got 0",
        ["analyze", "compose", "-n", "3", "--ids", "2", "--quiet", "0", "--delay", "0"],
        "--quiet must be at least 1, got 0",
    ),
    (
        ComposeAnalysisConfig,
        {"modules": 3, "ids": 2, "quiet": 1},
        "delay needs a value",
        ["analyze", "compose", "-n", "3", "--ids", "2", "--quiet", "1"],
        "the following arguments are required: --delay",
    ),
    (
        PrismSleConfig,
        {"modules": 3, "ids": 1},
        "ids 1: with ids 1..1",
        ["analyze", "prism-sle", "-n", "3", "--ids", "1"],
        "--ids 1: with ids 1..1",
    ),
    (
        RecoveryAnalysisConfig,
        {"modules": 4, "loss": 1},
        "loss must be at least 0 and below 1, got 1",
        ["analyze", "recovery", "-n", "4", "--loss", "1"],
        "--loss must be at least 0 and below 1, got 1",
    ),
    (
        RecoveryAnalysisConfig,
        {"modules": 4, "loss": "a tenth"},
        "loss needs a fraction such as 1/10 or 0.1, got 'a tenth'",
        ["analyze", "recovery", "-n", "4", "--loss", "a tenth"],
        "--loss needs a fraction such as 1/10 or 0.1, got 'a tenth'",
    ),
    (
        RecoveryAnalysisConfig,
        {"modules": 4, "tick": 0},
        "tick must be positive, got 0.0",
        ["analyze", "recovery", "-n", "4", "--tick", "0"],
        "--tick must be positive, got 0.0",
    ),
    (
        ElectionExportConfig,
        {"modules": 7, "ids": 2},
        "modules must be at most 6 (the exact chains grow as ids^N), got 7",
        ["export", "election", "-n", "7", "--ids", "2"],
        "--modules must be at most 6 (the exact chains grow as ids^N), got 7",
    ),
    (
        ElectionExportConfig,
        {"modules": 3, "ids": 2, "within": 21},
        "within must be at most 20 (one reward-bounded query a round), got 21",
        ["export", "election", "-n", "3", "--ids", "2", "--within", "21"],
        "--within must be at most 20 (one reward-bounded query a round), got 21",
    ),
    (
        RingSizeExportConfig,
        {"modules": 3},
        "ids needs a value",
        ["export", "ringsize", "-n", "3"],
        "rolltrack export ringsize: the following arguments are required: --ids",
    ),
    (
        LoopExportConfig,
        {"numbers": 9},
        "numbers must be at most 6 (the chain of 3 grows with R), got 9",
        ["export", "loop", "--numbers", "9"],
        "--numbers must be at most 6 (the chain of 3 grows with R), got 9",
    ),
    (
        RecoveryExportConfig,
        {"loss": "3/2"},
        "loss must be at least 0 and below 1, got 3/2",
        ["export", "recovery", "--loss", "3/2"],
        "--loss must be at least 0 and below 1, got 3/2",
    ),
]


@pytest.mark.parametrize("case", REFUSED, ids=[" ".join(r[3]) for r in REFUSED])
def test_a_refusal_names_the_field_in_python_and_the_flag_on_the_command_line(
    capsys: pytest.CaptureFixture[str],
    case: tuple[type[Config], dict[str, Any], str, list[str], str],
) -> None:
    cls, fields, python, argv, cli = case
    with pytest.raises(ConfigError, match=f"^{re.escape(python)}"):
        cls(**fields)
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith("rolltrack: error: ") and cli in err, err


def test_an_output_option_is_refused_by_its_flag(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "export", "election", "-n", "2", "--ids", "2", "--format", "prism")
    assert code == 2 and "--format prism writes several files: give --out BASE" in err


# -- saved, shared and re-run ---------------------------------------------------------------------
ROUND_TRIPS = [
    ["election", "-n", "2", "--ids", "2", "--links", "unordered"],
    ["ringsize", "-n", "3", "--ids", "2"],
    ["ringsize", "-n", "4", "--ids", "2", "--sample", "40", "--seed", "3"],
    ["compose", "-n", "2", "--ids", "2", "--quiet", "1", "--delay", "1"],
    ["prism-sle", "-n", "3", "--ids", "2"],
    ["recovery", "-n", "3", "--steps", "2", "--reading", "fixed", "--loss", "1/10"],
]


def _numbers(data: dict[str, Any]) -> dict[str, Any]:
    """A result without its timings."""
    return {k: v for k, v in data.items() if k not in ("seconds", "config")}


@pytest.mark.parametrize("argv", ROUND_TRIPS, ids=[a[0] for a in ROUND_TRIPS])
def test_a_saved_analysis_reruns_to_the_same_numbers(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str]
) -> None:
    saved = tmp_path / "study.toml"
    code, out, err = run(capsys, "analyze", *argv, "--format", "json", "--save-config", str(saved))
    assert code == 0 and f"configuration written to {saved}" in err
    first = json.loads(out)
    assert load_mapping(saved) == first["config"]  # the file is the record the result holds
    assert first["config"]["analysis"] == argv[0]
    code, out, _ = run(capsys, "analyze", argv[0], "--config", str(saved), "--format", "json")
    again = json.loads(out)
    assert code == 0 and _numbers(again) == _numbers(first) and again["config"] == first["config"]


@pytest.mark.parametrize("argv", ROUND_TRIPS, ids=[a[0] for a in ROUND_TRIPS])
def test_every_json_result_records_the_configuration_that_produced_it(
    capsys: pytest.CaptureFixture[str], argv: list[str]
) -> None:
    code, out, _ = run(capsys, "analyze", *argv, "--format", "json")
    data = json.loads(out)
    config = ANALYSES.read(data["config"])
    assert code == 0 and ANALYSES.record(config) == data["config"]
    assert config.modules == int(argv[2])  # what was typed, and the defaults beside it
    if argv[0] == "election":  # from Python, the same configuration gives the same numbers
        ours = analyse(config).summary()  # type: ignore[union-attr]
        assert _numbers(ours) == _numbers(data)


def test_typed_flags_win_over_the_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    saved = tmp_path / "study.toml"
    saved.write_text('analysis = "prism-sle"\nmodules = 3\nids = 2\n')
    code, out, _ = run(capsys, "analyze", "prism-sle", "--config", str(saved), "-n", "4")
    assert code == 0 and "N=4, K=2" in out
    code, out, _ = run(capsys, "analyze", "prism-sle", "--config", str(saved))
    assert code == 0 and "N=3, K=2" in out


def test_the_file_may_give_the_fields_without_a_default(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    saved = tmp_path / "study.json"
    saved.write_text(json.dumps({"modules": 3, "ids": 2}))  # no "analysis" key: any study
    code, out, _ = run(capsys, "analyze", "ringsize", "--config", str(saved))
    assert code == 0 and "P(final estimate wrong): 1/4" in out


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ('analysis = "ringsize"\nmodules = 3\nids = 2\n', "configures analysis 'ringsize', not"),
        ("modules = 3\nidz = 2\n", "unknown field 'idz' (fields: analysis, max_states"),
        ('modules = "three"\nids = 2\n', "study.toml: modules needs an integer, got 'three'"),
        ("modules = 3\nids = 1\n", "study.toml: ids 1: with ids 1..1"),
        ("modules = \n", "is not valid TOML"),
    ],
)
def test_a_bad_file_is_one_line_naming_the_file_and_its_field(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str, says: str
) -> None:
    saved = tmp_path / "study.toml"
    saved.write_text(text)
    code, out, err = run(capsys, "analyze", "election", "--config", str(saved))
    assert code == 2 and out == "" and err.count("\n") == 1 and says in err, err


def test_a_file_that_is_not_a_file_is_refused_before_reading(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, _, err = run(capsys, "analyze", "election", "--config", str(tmp_path))
    assert code == 2 and "is not a file" in err


def test_a_refused_study_writes_no_configuration(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    saved = tmp_path / "study.toml"
    code, _, _ = run(capsys, "analyze", "election", "-n", "1", "--save-config", str(saved))
    assert code == 2 and not saved.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["election", "-n", "2", "--ids", "2", "--links", "unordered", "--within", "2"],
        ["ringsize", "-n", "3", "--ids", "2"],
        ["loop", "--reading", "fixed"],
        ["recovery", "--loss", "1/20"],
    ],
    ids=lambda argv: argv[0],
)
def test_a_saved_export_rewrites_the_same_model(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str]
) -> None:
    saved, first, again = tmp_path / "study.toml", tmp_path / "a.drn", tmp_path / "b.drn"
    code, _, _ = run(capsys, "export", *argv, "--out", str(first), "--save-config", str(saved))
    assert code == 0 and load_mapping(saved)["study"] == argv[0]
    code, _, _ = run(capsys, "export", argv[0], "--config", str(saved), "--out", str(again))
    assert code == 0 and again.read_text() == first.read_text()


def test_the_loss_is_saved_as_an_exact_fraction(tmp_path: Path) -> None:
    config = RecoveryExportConfig(loss="0.05")
    assert config.loss == Fraction(1, 20) and EXPORTS.record(config)["loss"] == "1/20"
    assert EXPORTS.read(EXPORTS.record(config)) == config


# -- the library entry points ---------------------------------------------------------------------
def test_analyse_gives_the_numbers_of_the_command() -> None:
    a = analyse(ElectionAnalysisConfig(modules=3, ids=2))
    assert a.expected_rounds == (Fraction(7, 3), Fraction(7, 3))
    assert analyse(PrismSleConfig(modules=3, ids=2)).expected_rounds == Fraction(4, 3)
    low, high, states = analyse(ComposeAnalysisConfig(modules=2, ids=2, quiet=1, delay=1))
    assert (low, high, states) == (0, 0, 683)
    sampled = analyse(RingSizeAnalysisConfig(modules=4, ids=2, sample=20, seed=1))
    assert sampled.runs == 20 and sampled.seed == 1  # type: ignore[union-attr]
    r = analyse(RecoveryAnalysisConfig(modules=3, reading="paper", advance="return", steps=2))
    assert r.worst.bound == r.formula == 7 and r.timed is None


def test_study_of_builds_what_the_builder_builds() -> None:
    by_config = study_of(ElectionExportConfig(modules=2, ids=2, within=2))
    by_hand = election(2, 2, within=2, max_states=1_000_000)
    assert by_config.title == by_hand.title and by_config.queries == by_hand.queries


def test_a_memory_budget_is_put_in_force_within_the_callers() -> None:
    report = []
    outer = Guard(max_memory_mb=500.0, max_seconds=60.0, report=lambda *a: report.append(a))
    with guarded(outer):
        with bounded(Limits(max_memory=800)):
            inner = current()
            assert inner is not None and inner.max_memory_mb == 500.0  # the smaller budget
            assert inner.report is outer.report and inner.started == outer.started
        with bounded(Limits(max_memory=100)):
            assert current().max_memory_mb == 100.0  # type: ignore[union-attr]
        with bounded(Limits()):
            assert current() is outer
    with bounded(Limits(max_memory=100)):
        assert current().max_memory_mb == 100.0  # type: ignore[union-attr]
    assert current() is None
