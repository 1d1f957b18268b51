"""The committed numbers of docs/findings.md against the committed sweep outputs.

Each table or count below is re-derived from a results file under ``results/sweeps/`` (what
``rolltrack sweep run SWEEP.toml --out results/sweeps/NAME`` wrote, and resumes), through the
same `sweep.report` functions ``rolltrack sweep report`` prints with, so a finding is read off
data, not typed by hand:

- Loop detection: the timeout table (every number but the seconds), the verdicts of 6 modules
  at D = 2 and the kinds of its 45 configurations, AC's settling time on two modules;
- Ring size: the sampled table (every number but the seconds);
- Sweeps: which results are committed and how many cells each holds, the verdicts of 8 modules
  (how many settle right, of how many run) and what their cells cost, the timeout table to
  n = 10, the six-port AC pass over 3 modules, the recovery rates' tables;
- Simulation: the recovery counts and stand times of 6, 8 and 10 modules (from the rates).

A folder not committed skips its tests; one holding part of its grid is checked on the cells
it holds, and the Sweeps section's table of committed results says how many that is. The files
themselves are checked against the code where that is cheap: the timeout table's cells with
n <= 4 are run again here, and must give the committed rows.
"""

from __future__ import annotations

import re
import statistics
from collections import Counter
from functools import cache
from pathlib import Path
from typing import Any

import pytest

from sweep.report import render, verdict_costs, verdict_summary
from sweep.runner import run_sweep
from sweep.store import read_rows, study_of
from sweep.sweepfile import load, parse

ROOT = Path(__file__).resolve().parents[2]
FINDINGS = ROOT / "docs" / "findings.md"
RESULTS = ROOT / "results" / "sweeps"
SWEEPS = ROOT / "sweeps"
ROW = re.compile(r"^\| (\d+) \| (\d+) \| \d+ \| .*\|$", re.M)
"""A row of a timeout table (n, D first)."""

Row = dict[str, Any]


def section(title: str) -> str:
    """The text of the findings section ``## title`` (to the next ``## ``)."""
    text = FINDINGS.read_text()
    start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 3)
    return text[start : end if end != -1 else len(text)]


def cells(line: str) -> list[str]:
    """The cells of a Markdown table row."""
    return [c.strip() for c in line.strip().strip("|").split("|")]


@cache
def rows(name: str) -> tuple[Row, ...]:
    """The committed results of ``results/sweeps/NAME``: the latest row of every cell (the
    test is skipped when the folder is not committed: the Sweeps section lists what is)."""
    if not (RESULTS / name).is_dir():
        pytest.skip(f"results/sweeps/{name} is not committed")
    return tuple(read_rows(RESULTS / name))


def ok(name: str) -> list[Row]:
    return [r for r in rows(name) if r["status"] == "ok"]


def timeout_rows(text: str, columns: int = 7) -> dict[tuple[int, int], list[str]]:
    """The rows of the timeout tables in ``text`` by (n, D): their first ``columns`` cells
    (n, D, G, T, the formula, configurations, states: the seconds left out)."""
    return {
        (int(m[1]), int(m[2])): cells(m[0])[:columns]
        for m in ROW.finditer(text)
        if len(cells(m[0])) >= 8
    }


def report(name: str) -> str:
    """What ``rolltrack sweep report results/sweeps/NAME`` prints."""
    found = list(rows(name))
    return render(study_of(RESULTS / name), found)


# -- which results are committed ------------------------------------------------------------


def committed_line(name: str) -> str:
    """The Sweeps section's line for ``results/sweeps/NAME``: the sweep file, the cells it
    holds (answered, stopped by a limit) and the cells of the grid."""
    sweep = load(SWEEPS / f"{name}.toml")
    found = Counter(r["status"] for r in rows(name))
    stopped = f", {found['stopped']} stopped by a limit" if found["stopped"] else ""
    return (
        f"| `results/sweeps/{name}` | `sweeps/{name}.toml` | {found['ok']:,}{stopped} | "
        f"{len(sweep.cells()):,} |"
    )


def test_every_committed_result_is_a_sweep_file_s_and_listed_with_its_cells() -> None:
    folders = sorted(p.name for p in RESULTS.iterdir() if p.is_dir())
    assert folders, "no committed sweep results"
    text = section("Sweeps")
    for name in folders:
        assert (SWEEPS / f"{name}.toml").exists(), name
        sweep = load(SWEEPS / f"{name}.toml")
        wrote = parse((RESULTS / name / "sweep.toml").read_text(), name=name)
        assert (wrote.study, wrote.cells(), wrote.limits) == (
            sweep.study,
            sweep.cells(),
            sweep.limits,
        ), f"{name}: the results were written by another grid than its sweep file's"
        assert study_of(RESULTS / name) == sweep.study
        assert not [r for r in rows(name) if r["status"] in ("error", "killed")], name
        assert committed_line(name) in text, committed_line(name)


# -- Loop detection ----------------------------------------------------------------------------


def test_the_committed_timeout_table_is_the_committed_sweep_s() -> None:
    committed = timeout_rows(section("Loop detection"))
    assert set(committed) == {(n, d) for n in range(2, 9) for d in (1, 2, 3)}
    sweep = load(SWEEPS / "timeout_table.toml")
    assert {(c.config["modules"], c.config["delay"]) for c in sweep.cells()} == set(committed)
    derived = timeout_rows(report("timeout_table"))  # every cell the file holds so far
    assert derived
    for cell, row in derived.items():
        assert committed[cell] == row, cell


def test_the_timeout_sweep_s_cheap_cells_are_what_the_checker_gives_now(tmp_path: Path) -> None:
    sweep = load(SWEEPS / "timeout_table.toml")
    cheap = [c for c in sweep.cells() if c.config["modules"] <= 4]
    summary = run_sweep(sweep, tmp_path / "out", workers=0, cells=cheap)
    assert summary.ok == len(cheap) == 9
    now = timeout_rows(render(sweep.study, read_rows(tmp_path / "out")))
    assert set(now) == {(n, d) for n in (2, 3, 4) for d in (1, 2, 3)}
    committed = timeout_rows(report("timeout_table"))
    for cell, row in now.items():
        if cell in committed:
            assert committed[cell] == row, cell


def test_the_six_module_verdicts_at_delay_two_are_the_committed_sweep_s() -> None:
    text = section("Loop detection")
    table = re.search(r"\| reading \(n = 6, D = 2, static\) \|.*?\n\n", text, re.S)
    assert table is not None
    lines = [line for line in table[0].splitlines()[2:] if line.strip()]
    committed = {cells(line)[0]: cells(line)[1].split(" (")[0] for line in lines}
    names = {
        "paper": "paper",
        "paper + fresh numbers": "fresh",
        "paper + fresh numbers + oriented types": "fresh-oriented",
        "fixed (all four fixes)": "fixed",
    }
    at_two = [r for r in ok("loop_verdicts_n6") if r["delay"] == 2]
    if len(at_two) < 4 * 45:
        pytest.skip(
            f"results/sweeps/loop_verdicts_n6 holds {len(at_two)} of the 180 cells at D = 2"
        )
    derived = {}
    for shown, reading in names.items():
        mine = [r for r in at_two if r["reading"] == reading]
        derived[shown] = f"{sum(bool(r['right']) for r in mine)} of {len(mine)}"
    assert derived == committed


def kinds(found: list[Row]) -> Counter[str]:
    """How many configurations of each kind (each counted once)."""
    return Counter(str(r["kind"]) for r in {r["configuration"]: r for r in found}.values())


def kind_sentence(count: Counter[str], total: int) -> str:
    """``The 45 are 1 rolling loop, 8 mis-oriented cycles, ...`` as findings words it."""
    chains = sum(v for k, v in count.items() if k.startswith("mis-oriented chain"))
    return (
        f"The {total} are {count['rolling loop']} rolling loop, {count['mis-oriented cycle']} "
        f"mis-oriented cycles, {count['oriented chain']} consistently oriented chain and "
        f"{chains} mis-oriented chains ({count['mis-oriented chain, 0 BK ends']} with no BK end, "
        f"{count['mis-oriented chain, 1 BK end']} with one, "
        f"{count['mis-oriented chain, 2 BK ends']} with two)"
    )


def test_the_kinds_of_the_six_module_configurations_are_the_committed_sweep_s() -> None:
    found = kinds([r for r in ok("loop_verdicts_n6") if r["delay"] == 1])
    assert sum(found.values()) == 45  # every configuration, under some reading
    text = " ".join(section("Loop detection").split())
    assert kind_sentence(found, 45) in text, kind_sentence(found, 45)


AC_CLAIM = (
    "Checked on every six-port configuration of up to 2 modules for (P, D) = (1, 1), (2, 1), "
    "(1, 2), with and without the orientation fix (W + 1 = 3, 4, 4 ticks, reached)."
)


def test_ac_settles_on_two_modules_within_the_committed_ticks() -> None:
    assert AC_CLAIM in " ".join(section("Loop detection").split())
    found = ok("ac_two_modules")
    assert len(found) == len(load(SWEEPS / "ac_two_modules.toml").cells())
    for (p, d), ticks in {(1, 1): 3, (2, 1): 4, (1, 2): 4}.items():
        for oriented in (False, True):
            mine = [
                r for r in found if (r["period"], r["delay"], r["oriented"]) == (p, d, oriented)
            ]
            assert mine and all(r["settled"] for r in mine), (p, d, oriented)
            assert max(r["worst"] for r in mine) == ticks, (p, d, oriented)


# -- Ring size -------------------------------------------------------------------------------


SAMPLE_ROW = re.compile(r"^\| (\d+) \| (\d+) \| \d+ / \d+ \|.*\|$", re.M)


def sample_rows(text: str) -> dict[tuple[int, int], list[str]]:
    """The sampled ring-size rows by (N, R): N, R, wrong runs, P, interval, mean steps."""
    return {(int(m[1]), int(m[2])): cells(m[0])[:6] for m in SAMPLE_ROW.finditer(text)}


def test_the_sampled_ring_size_table_is_the_committed_sweep_s() -> None:
    committed = sample_rows(section("Ring size and leader election"))
    assert len(committed) == 15
    derived = sample_rows(report("ringsize_sampling"))  # every cell the file holds so far
    assert derived
    for cell, row in derived.items():
        assert committed[cell] == row, cell


# -- Sweeps ----------------------------------------------------------------------------------


def test_the_eight_module_verdicts_are_the_committed_sweep_s() -> None:
    text = section("Sweeps")
    name = "loop_verdicts_n8"
    study = study_of(RESULTS / name)
    summary = verdict_summary(study, list(rows(name)))
    costs = verdict_costs(list(rows(name)))
    assert summary in text, summary
    assert costs in text, costs
    fixed_one = [r for r in ok(name) if (r["delay"], r["reading"]) == (1, "fixed")]
    if len(fixed_one) == 158:
        assert kind_sentence(kinds(fixed_one), 158) in " ".join(text.split())


@pytest.mark.parametrize("name", ["timeout_table_n10"])
def test_the_timeout_table_to_ten_modules_is_the_committed_sweep_s(name: str) -> None:
    rows(name)  # skipped when not committed
    committed = timeout_rows(section("Sweeps"), columns=9)
    derived = timeout_rows(report(name), columns=9)
    assert derived and set(derived) <= set(committed)
    for cell, row in derived.items():
        assert committed[cell] == row, cell
    last = [r for r in ok(name) if (r["modules"], r["delay"]) == (10, 3)]
    if last:  # the largest cell's cost, as the text says it
        (r,) = last
        text = " ".join(section("Sweeps").split())
        cost = f"{float(r['cpu_seconds']):,.0f} CPU s"
        assert cost in text and f"at most {float(r['peak_mb']):,.0f} MB" in text, cost


def test_the_findings_command_prints_the_committed_verdicts_and_refuses_bad_requests(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``python -m sweep.findings verdicts 6 2`` prints the committed six-module counts at once
    (nothing is run again); a malformed request is one line and exit code 2."""
    from sweep.findings import main

    if not (RESULTS / "loop_verdicts_n6").is_dir():
        pytest.skip("results/sweeps/loop_verdicts_n6 is not committed")
    assert main(["verdicts", "6", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("configurations: 45 ")
    assert lines[-1].startswith("fixed: 45 of 45 ")
    for bad in (["verdicts", "6"], ["verdicts", "x", "2"], ["verdicts", "9", "2"], ["nope"]):
        assert main(bad) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("rolltrack: ") and "\n" not in err


# -- the six-port AC pass and the recovery rates ------------------------------------------------


AC_ROW = re.compile(r"^\| \d+ \| \d+ \| \d+ \| (?:P \+ D|\d+) \| (?:True|False) \|.*\|$", re.M)
"""A row of an AC table (n, P, D, W, oriented first)."""


def ac_rows(text: str) -> dict[str, list[str]]:
    """The rows of the AC tables in ``text`` by (n, P, D, W, oriented): every cell but the
    seconds."""
    return {" ".join(cells(m[0])[:5]): cells(m[0])[:9] for m in AC_ROW.finditer(text)}


def test_the_three_module_ac_pass_is_the_committed_sweep_s() -> None:
    found = ok("ac_pass_n3")
    text = " ".join(section("Sweeps").split())
    links = Counter(len(str(r["topology"]).split()) for r in found)
    assert set(links) <= {2, 3}  # three modules: paths (2 links) and triangles (3)
    assert all(r["settled"] for r in found)
    worst = max(int(r["worst"]) for r in found)
    assert all(int(r["worst"]) == worst for r in found)  # each reaches it
    sentence = (
        f"all {links[2]:,} paths and {links[3]:,} triangles settle after a link's removal "
        f"within {worst} ticks"
    )
    assert sentence in text, sentence
    states = sum(int(r["states"]) for r in found)
    assert f"{states:,} states in all" in text, states
    cpu = [float(r["cpu_seconds"]) for r in found if len(str(r["topology"]).split()) == 3]
    hours = sum(float(r["cpu_seconds"]) for r in found) / 3600
    peak = max(float(r["peak_mb"]) for r in found)
    cost = (
        f"{hours:.1f} CPU-hours ({statistics.mean(cpu):.2f} CPU s a triangle on average, "
        f"{statistics.median(cpu):.2f} median, {max(cpu):.2f} at most;"
    )
    assert cost in text and f"at most {peak:.0f} MB a cell" in text, (cost, peak)
    derived = ac_rows(report("ac_pass_n3"))
    committed = ac_rows(section("Sweeps"))
    assert derived and all(committed.get(k) == row for k, row in derived.items()), derived


def recover_rows(name: str, **where: object) -> list[Row]:
    return [r for r in ok(name) if all(r[k] == v for k, v in where.items())]


def span(found: list[Row]) -> str:
    """The range of the stand times of ``found``, as findings writes it (``37.5-37.9 s``)."""
    stands = [float(r["time_to_stand"]) for r in found]
    return f"{min(stands):.1f}-{max(stands):.1f} s"


def six(table: str) -> tuple[list[Row], list[Row]]:
    """The six-module recovery runs of ``table``: with the leader told, and elected."""
    runs = recover_rows("recover_n6", table=table)
    return [r for r in runs if r["leader"] is not None], [r for r in runs if r["leader"] is None]


def stood(found: list[Row]) -> str:
    """``48 of 48``: the runs of ``found`` that stood and rolled, of all."""
    return f"{sum(bool(r['success']) for r in found)} of {len(found)}"


def toppled(eight: list[Row]) -> str:
    """When the 8-module runs toppled (``12.00-12.35 s``)."""
    at = [float(r["toppled"]) for r in eight]
    return f"{min(at):.2f}-{max(at):.2f} s"


def test_the_recovery_rates_are_the_committed_sweeps_s() -> None:
    sweeps = section("Sweeps")
    for name in ("recover_n6", "recover_n8_n10"):
        lines = report(name).splitlines()
        assert len(lines) > 2 and all(line in sweeps for line in lines), name
    text = " ".join(section("Simulation").split())
    # six modules: both tables, every leader told by the oracle and elected
    runs = {table: six(table) for table in ("repaired", "printed")}
    for table, (told, chosen) in runs.items():
        assert len(told) == 48 and len(chosen) == 8, table
        assert all(r["overlaps"] == 0 and r["idle_relapses"] == 0 for r in told + chosen)
    lags = {t: max(float(r["tracking_error"]) for r in a + b) for t, (a, b) in runs.items()}
    told, chosen = runs["repaired"]
    claims = [
        f"{stood(told)} runs with the leader told by the checker's oracle",
        f"{stood(chosen)} with the leader elected",
        f"the loop stands {span(told + chosen)} after power-up",
    ]
    told, chosen = runs["printed"]
    claims.append(f"{stood(told)} and {stood(chosen)} runs, standing {span(told + chosen)}")
    # ten modules stand with their plan's torque; eight topple whoever leads
    ten = recover_rows("recover_n8_n10", modules=10)
    eight = recover_rows("recover_n8_n10", modules=8)
    (torque,) = {r["used_torque"] for r in eight}
    (ended,) = {f"{float(r['terminated']):.1f}" for r in eight}
    assert all(r["toppled"] < r["terminated"] for r in eight)
    claims += [
        f"{stood(ten)} runs (both sides x each of the 10 modules as leader), standing "
        f"{span(ten)} after power-up",
        f"{stood(eight)} with {torque} N m",
        f"{toppled(eight)} after power-up in all {len(eight)} runs, before the sequence has "
        f"ended ({ended} s)",
    ]
    for claim in claims:
        assert claim in text, claim
    # the Sweeps section's words on the same runs
    seconds = [float(r["seconds"]) for r in ok("recover_n6")]
    rates = [float(r["real_time_factor"]) for r in ok("recover_n6")]
    words = " ".join(sweeps.split())
    for claim in (
        f"worst joint lag was {lags['repaired']:.1f}° with the repaired table and "
        f"{lags['printed']:.0f}° with the printed one",
        f"{min(seconds):.1f}-{max(seconds):.1f} s of wall time a run "
        f"({min(rates):.1f}-{max(rates):.1f}x real time)",
        f"all toppled, {toppled(eight)} after power-up",
    ):
        assert claim in words, claim


def test_the_readme_s_recovery_table_is_the_committed_sweeps_s() -> None:
    readme = (ROOT / "README.md").read_text()
    for table, shown in (("repaired", "Table 3 repaired"), ("printed", "Table 3 printed + mirror")):
        told, chosen = six(table)
        counts = f"{stood(told)}; {stood(chosen)}".replace(" of ", "/")
        cell = f"| {span(told + chosen)} | {counts} "
        assert f"| 6 | {shown}, " in readme and cell in readme, cell
    ten = recover_rows("recover_n8_n10", modules=10)
    cell = f"| {span(ten)} | {stood(ten).replace(' of ', '/')}; "
    assert cell in readme, cell
    eight = recover_rows("recover_n8_n10", modules=8)
    cell = f"| 0/{len(eight)}: stands on end, topples out of its plane at {toppled(eight)}"
    assert cell in readme and not any(r["success"] for r in eight), cell


def test_the_fault_baselines_are_the_committed_sweeps_s() -> None:
    lines = report("faults_loss_baseline").splitlines()
    assert len(lines) == 7 and all(line in section("Sweeps") for line in lines)
    text = " ".join(section("Simulation").split())
    sweeps = " ".join(section("Sweeps").split())
    reboots, losses = ok("faults_reboot_baseline"), ok("faults_loss_baseline")
    assert len(reboots) == 26 and len(losses) == 10
    fired = [float(r["fired"]) for r in reboots]
    late = [float(r["final_tilt"]) for r in reboots if float(r["fired"]) >= 15]
    early = [float(r["final_tilt"]) for r in reboots if float(r["fired"]) < 15]
    restart = [r for r in reboots if r["fault"] == "restart"]
    leader = [r for r in reboots if r["fault"] == "restart-leader"]
    assert len(restart) == len(leader) == 13
    assert all(r["led_before"] == 1 and str(r["leaders_after"]) == "1" for r in restart)
    assert all(r["terminated"] is None for r in restart)
    assert all(r["led_before"] == 1 and r["leaders_after"] is None for r in leader)
    assert all(r["relapses"] == 1 for r in reboots)
    by_loss: dict[float, list[Row]] = {}
    for r in losses:
        by_loss.setdefault(float(r["loss"]), []).append(r)
    clean = by_loss.pop(0.0)
    sent = sorted(int(r["messages_sent"]) for r in clean)
    relapses = [statistics.mean(int(r["relapses"]) for r in by_loss[p]) for p in sorted(by_loss)]
    walls = [float(r["seconds"]) for r in reboots + losses]
    cpus = [float(r["cpu_seconds"]) for r in reboots + losses]
    claims = [
        f"{sum(bool(r['success']) for r in reboots)} of 26 reboots stand, at "
        f"{min(fired):g}-{max(fired):g} s",
        f"axle {min(late):.1f}-{max(late):.1f}° from horizontal",
        f"it ends flat ({min(early):.1f}-{max(early):.1f}°)",
        f"{sum(bool(r['success']) for r in clean)} of 2 stand at 0% "
        f"(at {min(float(r['stood_at']) for r in clean):.1f} s, {sent[0]:,}-{sent[-1]:,} messages",
        f"{sum(bool(r['success']) for rs in by_loss.values() for r in rs)} of 8 at 2-20% "
        f"({', '.join(f'{x:g}' for x in relapses[:-1])} and {relapses[-1]:g} relapses",
        f"A run took {min(walls):.0f}-{max(walls):.0f} s of wall time "
        f"({min(cpus):.0f}-{max(cpus):.0f} CPU s)",
    ]
    for claim in claims:
        assert claim in text, claim
    assert f"0 of {len(restart)} stand after `restart` and 0 of {len(leader)}" in sweeps
    assert not any(r["success"] for r in reboots)
