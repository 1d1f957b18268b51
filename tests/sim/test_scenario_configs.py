"""Every sim scenario's typed configuration (issue 16): fields declared once, validated by name,
the command line generated from them, saved and re-run as TOML or JSON.

Nothing here runs the physics but the two short rolls of the round trip through files.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest

from protocol.config import dump_toml, options_of
from sim.cli import build_parser, given_flags, main, parser_chain
from sim.commands.scenario import SCENARIO_KEY, load_run
from sim.params import ModuleParams
from sim.scenarios.configs import (
    BREAK_FORCE,
    LOSS,
    SCENARIOS,
    FaultsConfig,
    RecoverConfig,
    RollConfig,
    ScenarioError,
    SimConfig,
    SnakeConfig,
    TurnConfig,
)

HAND_MADE = {
    "fault": "fault",  # the positional of sim faults
    "counter_balance": "--counter-balance",  # on|off
    "weak_motors": "--weak-motors",  # on|off
    "switch_at_landing": "--paper-switch",  # its negation
    "program": "--program",  # FIELD=VALUE, repeatable: the table's entries
}
"""The fields whose flag is declared by hand (the field's type cannot spell it)."""

SAMPLES: dict[str, SimConfig] = {
    "roll": RollConfig(modules=8, seconds=3.0, gait="nearest", theta=100.0, noise_std=0.1),
    "recover": RecoverConfig(
        modules=8, side="right", leader=3, torque=9.5, program={"timeout": 20, "announce": True}
    ),
    "complete": SCENARIOS["complete"](seed=4, impulse=6.0, params=ModuleParams(friction=0.6)),
    "faults": FaultsConfig(fault="loss-recovery", loss=0.1, table="printed"),
    "snake": SnakeConfig(bend=15.0, curl_seconds=1.5, curl_into=8, side="right"),
    "turn": TurnConfig(gamma=-5.0, connectors="soft", weak_motors=True, switch_at_landing=False),
}


def _leaf(scenario: str) -> argparse.ArgumentParser:
    parser, _ = build_parser()
    args = parser.parse_args(["sim", scenario, *(["break"] if scenario == "faults" else [])])
    return parser_chain(parser, args)[-1]


def _parse(*words: str) -> argparse.Namespace:
    """The namespace ``rolltrack`` hands a handler, typed flags recorded."""
    parser, _ = build_parser()
    args = parser.parse_args(list(words))
    args.given_flags = given_flags(parser_chain(parser, args), list(words))
    return args


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_the_flags_are_generated_from_the_fields_and_cover_every_one(scenario: str) -> None:
    cls = SCENARIOS[scenario]
    actions = {a.dest: a for a in _leaf(scenario)._actions}
    for name, (_, _, default, meta) in options_of(cls).items():
        if meta.cli:  # generated: the field's own default and help, nothing restated
            action = actions[name]
            assert action.default == default and action.help == meta.help, name
            assert tuple(action.choices or ()) == meta.choices, name
        elif name in HAND_MADE:
            flag = HAND_MADE[name]
            found = [a for a in actions.values() if flag in (*a.option_strings, a.dest)]
            assert found, (name, flag)
            assert found[0].default in (argparse.SUPPRESS, []), name  # no default repeated
        # every other field is set from a file (--config) or from Python only
    assert all(dest in options_of(cls) or dest in _NOT_FIELDS for dest in actions)


_NOT_FIELDS = {
    "help",
    "record",
    "csv",
    "plot",
    "summary",
    "gui",
    "format",
    "config",
    "save_config",
    "program_items",
}
"""The flags that are not part of a configuration: outputs and run files."""


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_the_defaults_build_and_every_configuration_round_trips_through_toml_and_json(
    scenario: str,
) -> None:
    cls = SCENARIOS[scenario]
    for config in (SAMPLES[scenario], *([] if scenario == "faults" else [cls()])):
        data = config.to_mapping()
        assert cls.from_mapping(tomllib.loads(dump_toml(data))) == config
        assert cls.from_mapping(json.loads(json.dumps(data))) == config


@pytest.mark.parametrize(
    ("config", "options", "says"),
    [
        (RollConfig, {"modules": 7}, "modules must be even"),
        (RollConfig, {"seconds": float("inf")}, "seconds must be positive and at most 3600"),
        (RollConfig, {"gait": "sideways"}, "gait takes corner"),
        (RollConfig, {"noise_std": -0.1}, "noise_std must be at least 0"),
        (RollConfig, {"theta": 200.0}, "theta 200: the corner gait cannot run"),
        (RecoverConfig, {"modules": 18}, "modules 18 is more than the planner plans (16)"),
        (RecoverConfig, {"modules": 8, "table": "repaired"}, "table repaired: Table 3 is for 6"),
        (RecoverConfig, {"leader": 6}, "leader must be a module 0..5, got 6"),
        (RecoverConfig, {"torque": 0.0}, "torque must be positive"),
        (RecoverConfig, {"side": "up"}, "side takes left, right, got 'up'"),
        (RecoverConfig, {"seconds": -1.0}, "seconds must be positive"),
        (RecoverConfig, {"program": {"timeout": 1.5}}, "program timeout needs an integer"),
        (RecoverConfig, {"seed": "one"}, "seed needs an integer"),
        (FaultsConfig, {}, "fault needs a value"),
        (FaultsConfig, {"fault": "break", "loss": 1.5}, "loss must be a probability in [0, 1]"),
        (FaultsConfig, {"fault": "break", "break_force": 0.0}, "break_force must be positive"),
        (SnakeConfig, {"bend": float("nan")}, "bend must be in [0, 30] degrees"),
        (SnakeConfig, {"curl_seconds": 61.0}, "curl_seconds must be in (0, 60]"),
        (SnakeConfig, {"curl_into": 2}, "curl_into, the curl's loop size, must be in 3..40"),
        (TurnConfig, {"gamma": 91.0}, "gamma must be within +-90 degrees"),
        (TurnConfig, {"connectors": "springy"}, "connectors takes rigid, soft, softer"),
        (TurnConfig, {"seconds": 1e9}, "seconds must be positive and at most 600"),
        (TurnConfig, {"program": {"switch_at_landing": False}}, "program switch_at_landing"),
    ],
)
def test_python_is_refused_in_one_error_that_names_the_field(
    config: type[SimConfig], options: dict[str, Any], says: str
) -> None:
    with pytest.raises(ScenarioError) as refused:
        config(**options)
    message = str(refused.value)
    assert message.startswith(says) and "\n" not in message
    name = message.split(maxsplit=1)[0].rstrip(":,")
    assert name in options or name in ("modules", "fault"), message


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["roll", "--noise", "-1"], "--noise must be at least 0, got -1"),
        (["roll", "--theta", "200"], "--theta 200: the corner gait cannot run"),
        (["roll", "-n", "7"], "--modules must be even and at least 6 (Eqs 2-3), got 7"),
        (["recover", "--leader", "9", "-n", "8"], "--leader must be a module 0..7, got 9"),
        (["recover", "--table", "printed", "-n", "8"], "--table printed: Table 3 is for 6"),
        (["complete", "--torque", "inf"], "--torque must be positive and finite, got inf"),
        (["faults", "loss", "--side", "right", "--loss", "2"], "--loss must be a probability"),
        (["faults", "break", "--break-force", "-5"], "--break-force must be positive"),
        (["faults"], "fault needs a value: one of break, restart"),
        (["snake", "--curl-seconds", "0"], "--curl-seconds must be in (0, 60], got 0.0"),
        (["turn", "--gamma", "-91"], "--gamma must be within +-90 degrees"),
        (["turn", "--torque", "0"], "--torque must be positive"),
    ],
)
def test_the_command_line_is_refused_in_one_line_that_names_the_flag(
    argv: list[str], says: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sim", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"rolltrack: error: {says}"), err


def _save(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(dump_toml(data))
    return path


def test_a_config_file_is_read_under_the_flags_typed_which_win(tmp_path: Path) -> None:
    saved = SAMPLES["recover"]
    run = _save(tmp_path / "run.toml", {SCENARIO_KEY: "recover", **saved.to_mapping()})
    args = _parse("sim", "recover", "--config", str(run))
    assert load_run(RecoverConfig, args) == saved
    args = _parse("sim", "recover", "--config", str(run), "--seed", "5", "--program", "quiet=9")
    typed = load_run(RecoverConfig, args)
    changes = {"timeout": 20, "announce": True, "quiet": 9}
    assert typed == dataclasses.replace(saved, seed=5, program=changes)
    faults = SAMPLES["faults"]
    run = _save(tmp_path / "faults.json", {SCENARIO_KEY: "faults", **faults.to_mapping()})
    run.write_text(json.dumps({SCENARIO_KEY: "faults", **faults.to_mapping()}))
    assert load_run(FaultsConfig, _parse("sim", "faults", "--config", str(run))) == faults
    typed_fault = _parse("sim", "faults", "break", "--config", str(run))
    assert load_run(FaultsConfig, typed_fault, positional=("fault",)).fault == "break"
    turn = SAMPLES["turn"]
    run = _save(tmp_path / "turn.toml", turn.to_mapping())  # no scenario key: fine
    args = _parse("sim", "turn", "--config", str(run), "--counter-balance", "off")
    assert load_run(TurnConfig, args) == dataclasses.replace(turn, counter_balance=False)


@pytest.mark.parametrize(
    ("scenario", "content", "says"),
    [
        ("recover", 'scenario = "roll"\n', "is a run of 'roll', not of 'recover'"),
        ("recover", "modules = 7\n", "run.toml: modules must be even"),
        ("snake", "bend = 99\n", "run.toml: bend must be in [0, 30]"),
        ("turn", "speed = 1\n", "run.toml: unknown field 'speed'"),
        ("complete", "[program]\ntimeout = 1.5\n", "run.toml: program timeout needs an integer"),
        ("roll", "[params]\ntork = 1\n", "run.toml: params: unknown field 'tork'"),
        ("roll", "modules = [", "run.toml is not valid TOML"),
    ],
)
def test_a_bad_config_file_is_refused_in_one_line_before_anything_runs(
    scenario: str, content: str, says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "run.toml"
    run.write_text(content)
    assert main(["sim", scenario, "--config", str(run)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err, err


def test_save_config_is_checked_before_the_run_and_refused_runs_write_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "no" / "run.toml"
    assert main(["sim", "recover", "--save-config", str(missing)]) == 2
    assert "there is no folder" in capsys.readouterr().err
    saved = tmp_path / "run.toml"
    assert main(["sim", "recover", "-n", "7", "--save-config", str(saved)]) == 2
    same = ["sim", "turn", "--save-config", str(saved), "--summary", str(saved)]
    assert main(same) == 2
    assert "both write" in capsys.readouterr().err
    assert not saved.exists()


def test_a_saved_run_runs_again_as_it_was_and_its_json_records_the_configuration(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    saved, summary = tmp_path / "run.toml", tmp_path / "summary.json"
    argv = ["sim", "roll", "-n", "8", "--seconds", "0.2", "--gait", "nearest", "--noise", "0.1"]
    assert main([*argv, "--save-config", str(saved), "--summary", str(summary)]) == 0
    config = RollConfig(modules=8, seconds=0.2, gait="nearest", noise_std=0.1)
    assert tomllib.loads(saved.read_text()) == {SCENARIO_KEY: "roll", **config.to_mapping()}
    assert RollConfig.from_mapping(json.loads(summary.read_text())["config"]) == config
    capsys.readouterr()
    assert main(["sim", "roll", "--config", str(saved), "--format", "json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert RollConfig.from_mapping(again["config"]) == config and again["modules"] == 8


def test_the_configurations_and_the_refusals_load_no_pybullet() -> None:
    code = (
        "import sys; from sim.scenarios import configs; from sim.cli import main; "
        "[c() for n, c in configs.SCENARIOS.items() if n != 'faults']; "
        "configs.FaultsConfig(fault='break'); "
        "codes = [main(['sim', s, '-n', '7']) for s in configs.SCENARIOS]; "
        "sys.exit(codes != [2] * 6 or 'pybullet' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True)
    assert done.returncode == 0, done.stderr


def test_the_fault_defaults_are_the_scenario_s() -> None:
    args = _parse("sim", "faults", "break")
    config = load_run(FaultsConfig, args, positional=("fault",))
    assert (config.loss, config.break_force, config.fault) == (LOSS, BREAK_FORCE, "break")


def test_the_tables_are_the_planner_s() -> None:
    from kinematics.plan_files import TABLES as PLANNED
    from sim.scenarios.configs import TABLES, ProgramLoopConfig

    assert TABLES == PLANNED == ProgramLoopConfig.fields()["table"][2].choices
