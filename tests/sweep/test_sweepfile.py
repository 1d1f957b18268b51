"""Malformed sweep files are one line on stderr, exit 2, before any cell runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.cli import main
from sweep.errors import SweepError
from sweep.sweepfile import load, parse

SWEEPS = Path(__file__).resolve().parents[2] / "sweeps"

GOOD = 'study = "timeout-table"\n[grid]\nmodules = [3, 4]\ndelay = 1\n'


MALFORMED = [
    (
        'study = "timeout-tables"\n[grid]\nmodules = 3\ndelay = 1\n',
        "unknown study 'timeout-tables'",
    ),
    ('study = "timeout-table"\n[grid]\nmodules = 3\ndelays = 1\n', "unknown field 'delays'"),
    (
        'study = "timeout-table"\n[grid]\nmodules = 3\ndelay = "one"\n',
        "delay must be an integer",
    ),
    (
        'study = "timeout-table"\n[grid]\nmodules = 11\ndelay = 1\n',
        "modules must be at most 10",
    ),
    ('study = "timeout-table"\n[grid]\n', "grid is empty"),
    ('study = "timeout-table"\n', "no [grid]"),
    ('study = "timeout-table"\n[grid]\nmodules = []\ndelay = 1\n', "modules is an empty list"),
    ('study = "timeout-table"\n[grid]\nmodules = "5..3"\ndelay = 1\n', "range '5..3' is empty"),
    ('study = "timeout-table"\n[grid]\nmodules = 3\n', "no value for delay"),
    (
        'study = "timeout-table"\nseeds = [1]\n[grid]\nmodules = 3\ndelay = 1\n',
        "takes no seeds",
    ),
    (
        'study = "timeout-table"\nowner = 1\n[grid]\nmodules = 3\ndelay = 1\n',
        "unknown key 'owner'",
    ),
    (GOOD + "[limits]\nmax_hours = 1\n", "unknown limit 'max_hours'"),
    (GOOD + "[limits]\nmax_seconds = -1\n", "max_seconds must be a positive"),
    (GOOD + "[limits]\nmax_cpu_seconds = 0\n", "max_cpu_seconds must be a positive"),
    (GOOD + '[limits]\nmax_cpu_seconds = "1h"\n', "max_cpu_seconds must be a number"),
    (GOOD + "[limits]\nmax_cpu_seconds = inf\n", "max_cpu_seconds must be a positive finite"),
    (
        'study = "loop-verdicts"\n[grid]\nmodules = 4\ndelay = 1\nreading = "all"\n'
        "configuration = 14\n",
        "configuration 14 is out of range",
    ),
    (
        'study = "loop-verdicts"\n[grid]\nmodules = 4\ndelay = 1\nreading = "papr"\n',
        "reading must be one of",
    ),
    ('study = "recover"\n[grid]\nmodules = 7\nside = "left"\n', "modules must be even"),
    (
        'study = "ac-pass"\n[grid]\nmodules = 2\nperiod = 1\ndelay = 1\noriented = 1\n',
        "oriented must be true or false",
    ),
    (
        'study = "recover"\n[grid]\nmodules = 8\ntable = "printed"\n',
        "table printed: Table 3 is for 6 modules, got modules 8",
    ),
    ('study = "recover"\n[grid]\nmodules = 18\n', "modules must be at most 16"),
    ('study = "recover"\n[grid]\ntorque = [6, -1]\n', "torque must be positive"),
    ('study = "recover"\n[grid]\nmodules = -2\nleader = "all"\n', "the grid has no cells"),
    (
        'study = "ringsize-sampling"\n[grid]\nmodules = 6\nids = 2\nruns = 2000000\n',
        "at most 1,000,000 runs may be sampled (`runs`;",
    ),
    ('study = "ringsize-sampling"\n[grid]\nmodules = 6\nids = 2\n', "no value for runs"),
    (
        'study = "ringsize-sampling"\n[grid]\nmodules = [6, 65]\nids = 2\nruns = 1\n',
        "up to 64 modules",
    ),
    ("study = [\n", "not valid TOML"),
]
"""Sweep files and what their one-line refusal says."""

CLI = {0, 1, 2, 4, len(MALFORMED) - 1}
"""Through ``rolltrack``: unknown study, unknown field, bad value, empty grid, not TOML."""


@pytest.mark.parametrize(("text", "says"), [m for i, m in enumerate(MALFORMED) if i in CLI])
def test_a_malformed_sweep_file_is_one_line_naming_the_field_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, says: str
) -> None:
    sweep = tmp_path / "bad.toml"
    sweep.write_text(text)
    out = tmp_path / "out"
    assert main(["sweep", "run", str(sweep), "--out", str(out), "--workers", "0"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rolltrack: error: "), captured.err
    assert str(sweep) in lines[0] and says in lines[0], lines[0]
    assert not out.exists()  # refused before any work


@pytest.mark.parametrize(("text", "says"), MALFORMED)
def test_every_malformed_sweep_file_is_refused_naming_the_field(text: str, says: str) -> None:
    with pytest.raises(SweepError) as refused:
        parse(text, name="bad.toml")
    message = str(refused.value)
    assert message.startswith("bad.toml: ") and says in message and "\n" not in message


def test_a_missing_file_and_bad_flags_are_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = tmp_path / "good.toml"
    good.write_text(GOOD)
    for words in (
        ["sweep", "run", str(tmp_path / "none.toml")],
        ["sweep", "run", str(good), "--workers", "65"],
        ["sweep", "run", str(good), "--workers", "1", "--scheduler", "tcp://127.0.0.1:1"],
        ["sweep", "run", str(good), "--out", str(good)],
        ["sweep", "report", str(tmp_path / "nowhere")],
        ["sweep", "run", str(good), "--scheduler", "no address", "--out", str(tmp_path / "x")],
    ):
        assert main(words) == 2, words
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("rolltrack: error: "), (words, err)
    assert not (tmp_path / "x").exists()  # a scheduler that cannot answer: nothing left behind


def test_an_output_folder_of_another_study_is_refused(tmp_path: Path) -> None:
    from sweep.store import Store

    Store.open(tmp_path / "out", parse(GOOD)).close()
    other = parse('study = "calibrate"\n[grid]\nbusy = 0\nindex = 1\n')
    with pytest.raises(SweepError, match="holds a sweep of study timeout-table"):
        Store.open(tmp_path / "out", other)


def test_every_committed_sweep_file_parses() -> None:
    counts = {p.stem: len(load(p).cells()) for p in sorted(SWEEPS.glob("*.toml"))}
    assert counts["timeout_table"] == 21
    assert counts["loop_verdicts_n8"] == 2 * 4 * 158
    assert counts["ac_pass_n3"] == 5050
    assert counts["ringsize_sampling"] == 15


def test_grid_words_ranges_and_seeds_expand() -> None:
    sweep = parse(
        'study = "recover"\nseeds = "0..1"\n[grid]\nmodules = 6\nside = "all"\n'
        'leader = ["elected", 2]\n'
    )
    configs = [(c.config["side"], c.config["leader"], c.config["seed"]) for c in sweep.cells()]
    assert configs == [
        (side, leader, seed)
        for side in ("left", "right")
        for leader in (None, 2)
        for seed in (0, 1)
    ]


def test_configured_studies_take_their_ranges_and_refusals_from_the_typed_configurations() -> None:
    from protocol.config import options_of
    from sim.scenarios.configs import RecoverConfig
    from specs.analysis_config import RingSizeAnalysisConfig
    from sweep.studies import get

    for study, config, renamed in (
        ("recover", RecoverConfig, {}),
        ("ringsize-sampling", RingSizeAnalysisConfig, {"runs": "sample"}),
    ):
        declared = options_of(config)
        for f in get(study).fields:
            meta = declared[renamed.get(f.name, f.name)][3]
            assert (f.low, f.high, f.choices) == (meta.low, meta.high, meta.choices), f.name
    # a cell the configuration refuses across fields is refused by the sweep file, on that cell
    text = 'study = "recover"\n[grid]\nmodules = [6, 8]\ntable = "repaired"\n'
    with pytest.raises(SweepError, match="table repaired: Table 3 is for 6 modules, got modules 8"):
        parse(text)
    assert [c.config["modules"] for c in parse(text.replace("[6, 8]", "6")).cells()] == [6]


def test_the_recovery_sweep_files_grid_the_runs_the_findings_count() -> None:
    """``sweeps/recover_n6.toml``: both tables x both sides x (each of the 6 modules told it
    leads, and elected) x 4 seeds; ``recover_n8_n10.toml``: the planned tables of 8 and 10
    modules, both sides x each module told it leads, seed 0 (docs/findings.md, Simulation)."""
    fields = ("modules", "table", "side", "leader", "torque", "seed")

    def runs(name: str) -> list[tuple[object, ...]]:
        return [tuple(c.config[f] for f in fields) for c in load(SWEEPS / name).cells()]

    six = runs("recover_n6.toml")
    expected = [
        (6, table, side, leader, None, seed)
        for table in ("repaired", "printed")
        for side in ("left", "right")
        for leader in (None, *range(6))
        for seed in range(4)
    ]
    assert len(six) == 112 and sorted(six, key=repr) == sorted(expected, key=repr)
    planned = runs("recover_n8_n10.toml")
    expected = [
        (n, "planned", side, leader, None, 0)
        for n in (8, 10)
        for side in ("left", "right")
        for leader in range(n)
    ]
    assert len(planned) == 36 and sorted(planned, key=repr) == sorted(expected, key=repr)
