"""The committed plan files: shipped as package data, read by the protocol, equal to what the
code derives (the planned ones for 8-12 modules re-derived under ``make test-long``)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from kinematics.plan_files import PLAN_NAMES, PLANNED_SIZES, build, load_or_plan, plan_name
from kinematics.recovery_plan import committed_plan, committed_plans, mirror
from kinematics.statics import Side
from kinematics.superbot import KinematicsError
from protocol.plan import load_plan
from tests.kinematics.rebuilt import ROUNDING, differences, same_file, same_table

ROOT = Path(__file__).resolve().parents[2]
FOLDER = ROOT / "kinematics" / "plans"


def test_every_committed_file_is_named_and_shipped_as_package_data() -> None:
    assert sorted(PLAN_NAMES) == committed_plans()
    assert sorted(p.stem for p in FOLDER.glob("*.json")) == committed_plans()
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "plans/*.json" in config["tool"]["setuptools"]["package-data"]["kinematics"]


@pytest.mark.parametrize("name", PLAN_NAMES)
def test_the_protocol_reads_every_committed_plan_as_the_kinematics_wrote_it(name: str) -> None:
    ours, theirs = committed_plan(name), load_plan(FOLDER / f"{name}.json")
    assert (theirs.name, theirs.modules, theirs.side.value) == (name, ours.modules, ours.side.value)
    assert theirs.table == tuple(tuple(tuple(q) for q in row) for row in ours.table)
    assert theirs.phases == ours.phases


@pytest.mark.parametrize("name", [n for n in PLAN_NAMES if n.endswith("-left")])
def test_each_right_plan_is_the_mirror_of_its_left_plan(name: str) -> None:
    left, right = committed_plan(name), committed_plan(name.replace("-left", "-right"))
    assert mirror(left).table == right.table and right.side is Side.RIGHT


@pytest.mark.parametrize("name", ["table3-printed-left", "table3-printed-right"])
def test_the_printed_files_are_rebuilt_exactly(name: str) -> None:
    assert same_file(build(name).dumps(), (FOLDER / f"{name}.json").read_text()) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", ["table3-repaired-left", "planned-6-left"])
def test_the_repaired_and_the_six_module_planned_tables_are_rebuilt_exactly(name: str) -> None:
    rebuilt, committed = build(name), committed_plan(name)
    assert same_table(rebuilt.table, committed.table) == []
    assert same_file(rebuilt.dumps(), (FOLDER / f"{name}.json").read_text()) == []


@pytest.mark.long
@pytest.mark.parametrize("n", PLANNED_SIZES[1:])
def test_the_planned_tables_for_8_10_and_12_modules_are_rebuilt_exactly(n: int) -> None:
    """Re-derives ``planned-{n}-left`` (8: 20 s, 10: 30 s, 12: 35 s on one core) and its mirror."""
    for side in Side:
        name = f"planned-{n}-{side.value}"
        assert same_file(build(name).dumps(), (FOLDER / f"{name}.json").read_text()) == []


def test_lookup_by_size_side_and_table() -> None:
    assert plan_name(6, Side.LEFT, "printed") == "table3-printed-left"
    assert load_or_plan(10, Side.RIGHT, "planned").name == "planned-10-right"
    with pytest.raises(KinematicsError, match="Table 3 is for 6 modules"):
        plan_name(8, Side.LEFT, "repaired")
    with pytest.raises(KinematicsError, match="--table must be one of"):
        plan_name(6, Side.LEFT, "guessed")
    with pytest.raises(KinematicsError, match="no plan named"):
        build("planned-14-left")


def test_rebuilt_means_the_same_counts_and_names_and_numbers_within_the_rounding() -> None:
    """The comparison is not blind: a plan off by more than `ROUNDING`, a changed name or
    a missing step is a difference; the last bits of a float are not."""
    committed = {"name": "p", "passed": True, "steps": [[[27.75374932772979, 90.0]]]}
    assert differences(committed, committed) == []
    assert differences({**committed, "steps": [[[27.753749327729786, 90.0]]]}, committed) == []
    moved = 27.75374932772979 + 10 * ROUNDING
    off = {**committed, "steps": [[[moved, 90.0]]]}
    assert differences(off, committed) == [f".steps[0][0][0]: {moved!r} != 27.75374932772979"]
    assert differences({**committed, "name": "q"}, committed) == [".name: 'q' != 'p'"]
    assert differences({**committed, "passed": 1}, committed) != []
    assert differences({**committed, "steps": []}, committed) == [".steps: 0 items != 1"]
