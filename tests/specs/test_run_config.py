"""Typed configurations (issue 16): a run saved, shared and re-run, the same from a file, from
flags and from Python; every refusal one line naming the field, exit 2."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from protocol.commands.guard import OptionError
from protocol.config import ConfigError, load_mapping
from sim.cli import main
from specs.config import CheckConfig, ModelConfig
from specs.election import ElectionConfig
from specs.loop_models import LoopConfig
from specs.registry import SpecError, build
from specs.run import RunConfig


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_a_saved_run_reruns_to_the_same_table(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    saved = tmp_path / "run.toml"
    args = ["check", "loop", "-n", "3", "--protocol", "fixed", "--changes", "1", "--symmetry"]
    code, first, _ = run(capsys, *args, "--save-config", str(saved))
    assert code == 0
    assert load_mapping(saved) == {
        "model": "loop",
        "options": {
            "modules": 3,
            "protocol": "fixed",
            "numbers": 2,
            "memory": 1,
            "changes": 1,
            "anywhere": False,
        },
        "check": {
            "symmetry": True,
            "reduction": "none",
            "safety_only": False,
            "store": "flat",
            "core": "auto",
            "workers": 1,
        },
    }
    code, again, _ = run(capsys, "check", "--config", str(saved))
    strip = [line.split("  ")[0] for line in first.splitlines()]
    assert code == 0 and [line.split("  ")[0] for line in again.splitlines()] == strip


def test_typed_flags_win_over_the_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    saved = tmp_path / "run.toml"
    saved.write_text('model = "token-ring"\n[options]\nmodules = 3\n')
    code, out, _ = run(capsys, "check", "token-ring", "--config", str(saved), "-n", "5")
    assert code == 0 and "a ring of 5" in out
    code, out, _ = run(capsys, "check", "token-ring", "--config", str(saved))
    assert code == 0 and "a ring of 3" in out


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ('model = "loop"\n[options]\nmodulez = 3\n', "unknown field 'modulez'"),
        ('model = "loop"\n[options]\nmodules = "six"\n', "modules needs an integer, got 'six'"),
        ('model = "loop"\n[options]\nprotocol = "new"\n', "protocol takes paper, fixed"),
        ('model = "loop"\n[check]\nmax_states = 0\n', "max_states must be at least 1"),
        ('model = "nope"\n', "unknown model 'nope'"),
        ("[options]\nmodules = 3\n", "model needs a model's name"),
        ('model = "loop"\ncolour = 1\n', "unknown key 'colour'"),
        ("model = \n", "is not valid TOML"),
    ],
)
def test_a_bad_run_file_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str, says: str
) -> None:
    saved = tmp_path / "run.toml"
    saved.write_text(text)
    code, out, err = run(capsys, "check", "--config", str(saved))
    assert code == 2 and out == "" and err.count("\n") == 1 and says in err, err


def test_a_file_of_another_model_is_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    saved = tmp_path / "run.toml"
    saved.write_text('model = "mutex"\n')
    code, _, err = run(capsys, "check", "loop", "--config", str(saved))
    assert code == 2 and "is a run of 'mutex', not of 'loop'" in err


def test_check_without_a_model_or_a_file_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "check")
    assert code == 2 and "check needs a MODEL (or --config RUN.toml)" in err


def test_a_refused_run_writes_no_configuration(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    saved = tmp_path / "run.toml"
    code, _, _ = run(capsys, "check", "coins", "--reduction", "por", "--save-config", str(saved))
    assert code == 2 and not saved.exists()


def test_json_results_record_the_configuration_that_rebuilds_them(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, out, _ = run(capsys, "check", "mutex", "--variant", "naive", "--format", "json")
    data = json.loads(out)
    assert code == 1 and data["config"]["options"] == {"variant": "naive"}
    again = RunConfig.from_mapping(data["config"]).build()
    assert again.description.endswith("rule 'naive'")
    saved = tmp_path / "trace.json"
    saved.write_text(out)
    code, out, _ = run(capsys, "replay", str(saved))
    assert code == 0 and "replayed: reproduced" in out


def test_the_python_api_refuses_what_the_command_line_refuses() -> None:
    with pytest.raises(ConfigError, match="delay must be at most 64"):
        LoopConfig(delay=65)
    with pytest.raises(SpecError, match="loop has no variant 'x'"):
        build("loop", LoopConfig(variant="x"))
    with pytest.raises(SpecError, match=r"takes a LoopConfig, not an? ElectionConfig"):
        build("loop", ElectionConfig())
    with pytest.raises(SpecError, match="election model takes `network` fifo or unordered"):
        build("election", ElectionConfig(modules=3, delay=1))
    with pytest.raises(OptionError, match="`modules` must be at most 2"):
        build("mutex", build_config("mutex", modules=3))
    with pytest.raises(SpecError, match="ring size runs on a ring of `modules` N"):
        build("ringsize", build_config("ringsize", topology="0.B-1.F 1.B-2.F 2.B-0.F"))
    with pytest.raises(SpecError, match="first draws"):
        build("election", ElectionConfig(modules=6, ids=30), max_states=10)


def build_config(name: str, **fields: object) -> ModelConfig:
    from specs.registry import get

    return get(name).config.from_mapping(fields)


def test_every_model_configuration_round_trips_through_its_mapping() -> None:
    from specs.registry import models

    for name, spec in models().items():
        config = spec.config(modules=spec.default_modules)
        assert spec.config.from_mapping(config.to_mapping()) == config, name
        run_ = RunConfig(model=name, options=config)
        assert RunConfig.from_mapping(run_.to_mapping()) == run_, name


# -- property selection (CheckConfig.properties, --property) --------------------------------

SOMETIMES = "a module declares a loop"
SETTLED = "no false loop once settled"


def test_a_run_checks_only_the_properties_it_names_from_python_and_the_command_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    chosen = RunConfig.from_mapping(
        {"model": "loop", "options": {"modules": 3}, "check": {"properties": [SOMETIMES]}}
    )
    assert chosen.check.properties == (SOMETIMES,)
    assert [p.name for p in chosen.build().properties] == [SOMETIMES]
    assert len(RunConfig(model="loop").build().properties) == 4
    result = chosen.run()
    assert list(result.discoveries) == [SOMETIMES] and result.complete
    saved = tmp_path / "run.toml"
    code, out, _ = run(
        capsys, "check", "loop", "-n", "3", "--property", SOMETIMES, "--format", "json",
        "--save-config", str(saved),
    )  # fmt: skip
    data = json.loads(out)
    assert code == 0 and list(data["properties"]) == [SOMETIMES]
    assert data["config"]["check"]["properties"] == [SOMETIMES]
    assert load_mapping(saved)["check"]["properties"] == [SOMETIMES]
    code, again, _ = run(capsys, "check", "loop", "--config", str(saved), "--format", "json")
    assert code == 0 and json.loads(again)["properties"] == data["properties"]


def test_two_named_properties_keep_the_models_order() -> None:
    chosen = CheckConfig(properties=(SOMETIMES, SETTLED))
    model = build("loop")
    assert [p.name for p in chosen.select(model.properties)] == [SETTLED, SOMETIMES]


def test_selecting_only_safety_properties_lets_partial_order_reduction_run(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """POR is refused with liveness properties; naming the safety one alone is a check it
    can reduce, with the verdict of the unreduced check."""
    code, _, err = run(capsys, "check", "loop", "-n", "3", "--reduction", "por")
    assert code == 2 and "preserves safety only" in err and "--property NAME" in err
    verdicts = []
    for extra in ([], ["--reduction", "por"]):
        code, out, _ = run(
            capsys, "check", "loop", "-n", "3", "--property", SOMETIMES, "--format", "json", *extra
        )
        assert code == 0
        found = json.loads(out)["properties"]
        verdicts.append({name: p["status"] for name, p in found.items()})
    assert verdicts[0] == verdicts[1] == {SOMETIMES: "witnessed"}


@pytest.mark.parametrize(
    ("check", "python", "flags"),
    [
        ({"properties": ["nope"]}, "properties names 'nope', which loop does not have", None),
        (
            {"properties": [SETTLED], "safety_only": True},
            f"properties names {SETTLED!r}, a liveness property, and `safety_only` checks none",
            f"--property names {SETTLED!r}, a liveness property, and --safety-only checks none",
        ),
    ],
)
def test_a_selection_the_model_cannot_take_is_refused_by_name(
    capsys: pytest.CaptureFixture[str], check: dict[str, Any], python: str, flags: str | None
) -> None:
    with pytest.raises(ConfigError) as err:
        RunConfig.from_mapping({"model": "loop", "check": check}).build()
    assert str(err.value).startswith(python)
    argv = ["check", "loop"]
    for name in check["properties"]:
        argv += ["--property", name]
    if check.get("safety_only"):
        argv.append("--safety-only")
    code, _, message = run(capsys, *argv)
    said = flags or python.replace("properties", "--property", 1)
    assert code == 2 and message.startswith(f"rolltrack: error: {said}")
    assert message.count("\n") == 1


@pytest.mark.parametrize(
    ("value", "said"),
    [
        ([], "properties must name at least one property"),
        ("a module declares a loop", "properties needs a list of text, got 'a module"),
        ([1], "properties needs a list of text, got [1]"),
    ],
)
def test_a_malformed_property_list_is_refused_naming_the_field(value: Any, said: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(said)):
        CheckConfig.from_mapping({"properties": value})


# -- a refusal names the field from Python and the flag from the command line ---------------


@pytest.mark.parametrize(
    ("model", "fields", "python"),
    [
        ("recovery", {"steps": 40}, "`steps` must be 1..12, got 40"),
        ("recovery", {"retransmit": 2}, "`retransmit` is one of the fixes: give `reading` fixed"),
        ("loop", {"window": 3}, "`window` is AC's: give `ac` P too"),
        ("loop", {"numbers": 99}, "`numbers` must be at most 64"),
        ("modes", {"falls": 99}, "`falls` must be at most"),
        ("modes", {"command_budget": 1}, "`command_budget` needs `commands`"),
    ],
)
def test_a_model_refusal_names_the_field_from_python_and_the_flag_from_the_cli(
    capsys: pytest.CaptureFixture[str], model: str, fields: dict[str, Any], python: str
) -> None:
    with pytest.raises((SpecError, OptionError)) as err:
        RunConfig.from_mapping({"model": model, "options": fields}).build()
    assert str(err.value).startswith(python) and "--" not in str(err.value)
    argv = ["check", model]
    for name, value in fields.items():
        argv += [f"--{name.replace('_', '-')}", str(value)]
    code, _, message = run(capsys, *argv)
    flagged = re.sub(r"`(\w+)`", lambda m: "--" + m[1].replace("_", "-"), python)
    assert code == 2 and message.startswith(f"rolltrack: error: {flagged}"), message
    assert message.count("\n") == 1


@pytest.mark.parametrize(
    ("path", "said"),
    [
        ("/dev/zero", "cannot read /dev/zero: it is not a regular file"),
        ("missing.toml", "it does not exist"),
        ("big.toml", "is larger than 1,024 KiB: a configuration is a few lines"),
    ],
)
def test_a_config_file_that_is_no_file_or_too_big_is_refused_before_reading_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, path: str, said: str
) -> None:
    """``--config /dev/zero`` read for ever before; a file is read up to 1 MiB, no further."""
    where = Path(path) if path.startswith("/") else tmp_path / path
    if path == "big.toml":
        where.write_text("# " + "a" * (1 << 20))
    code, _, err = run(capsys, "check", "--config", str(where))
    assert code == 2 and said in err and err.count("\n") == 1


def test_the_store_is_part_of_the_check_and_both_give_the_same_table(
    capsys: pytest.CaptureFixture[str],
) -> None:
    tables = []
    for store in ("flat", "object"):
        code, out, _ = run(capsys, "check", "election", "-n", "3", "--store", store)
        assert code == 0
        tables.append([line for line in out.splitlines() if "states/s" not in line])
    assert tables[0] == tables[1]
    flat = RunConfig(model="election", check=CheckConfig(store="flat")).run()
    objects = RunConfig(model="election", check=CheckConfig(store="object")).run()
    assert (flat.states, flat.transitions) == (objects.states, objects.transitions)
    assert flat.stored_bytes < objects.stored_bytes
    with pytest.raises(ConfigError, match="store takes object, flat, got 'disk'"):
        CheckConfig(store="disk")
