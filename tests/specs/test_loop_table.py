"""The sweeps committed in docs/findings.md (section Loop detection), re-derived on small cells.

The full sweeps take tens of minutes (``python -m sweep.findings table|verdicts|ac``); these
tests recompute the cheap cells and check the committed text agrees.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from specs.loop_params import min_timeout
from specs.loop_sweeps import ac_sweep, smallest_timeout, verdicts

FINDINGS = Path(__file__).resolve().parents[2] / "docs" / "findings.md"
ROW = re.compile(
    r"^\| (\d+) \| (\d+) \| (\d+) \| (\d+) \| (\d+)\S* [^|]*\| (\d+) \| ([\d,]+) \|", re.M
)


def _section() -> str:
    text = FINDINGS.read_text()
    start = text.index("## Loop detection")
    end = text.find("\n## ", start + 3)
    return text[start : end if end > 0 else None]


def committed_rows() -> dict[tuple[int, int], tuple[int, int, int, int, int]]:
    rows = {}
    for n, d, g, found, formula, configs, states in ROW.findall(_section()):
        rows[(int(n), int(d))] = (
            int(g),
            int(found),
            int(formula),
            int(configs),
            int(states.replace(",", "")),
        )
    return rows


def test_the_committed_table_covers_n_2_to_8_and_d_1_to_3_and_matches_the_formula() -> None:
    rows = committed_rows()
    assert set(rows) == {(n, d) for n in range(2, 9) for d in (1, 2, 3)}
    for (n, d), (g, found, formula, _, _) in rows.items():
        assert found == formula == min_timeout(n, d, g), (n, d)


CHEAP = {(n, d) for n in (2, 3, 4, 5) for d in (1, 2)}
CELLS = [
    pytest.param(n, d, marks=() if (n, d) in CHEAP else pytest.mark.long)
    for n in range(2, 9)
    for d in (1, 2, 3)
]
"""Every cell of the committed table: the cheap ones in CI, the others (seconds to about five
minutes each, n = 8 with D = 3 the longest) in ``make test-long``."""


@pytest.mark.parametrize(("n", "delay"), CELLS)
def test_the_committed_timeout_table_is_what_the_checker_finds(n: int, delay: int) -> None:
    row = smallest_timeout(n, delay)
    assert committed_rows()[(n, delay)] == (
        row.period,
        row.found,
        row.formula,
        row.configurations,
        row.states,
    )


@pytest.mark.parametrize("period", [1, 2, 3, 6])
def test_the_timeout_formula_holds_for_other_periods(period: int) -> None:
    row = smallest_timeout(4, 1, period=period)
    assert row.found == row.formula == period + 2 * 1 + 1


KINDS_N6 = {
    "mis-oriented chain, 0 BK ends": 10,
    "mis-oriented chain, 1 BK end": 15,
    "mis-oriented chain, 2 BK ends": 10,
    "mis-oriented cycle": 8,
    "oriented chain": 1,
    "rolling loop": 1,
}
RIGHT_N6 = {
    "paper": {"rolling loop": 1},
    "paper + fresh numbers": {
        "mis-oriented chain, 1 BK end": 15,
        "mis-oriented chain, 2 BK ends": 10,
        "oriented chain": 1,
        "rolling loop": 1,
    },
    "paper + fresh numbers + oriented types": KINDS_N6,
    "fixed": KINDS_N6,
}


def _verdicts_are_committed(delay: int) -> None:
    found = verdicts(6, delay)
    assert dict(found["configurations"]) == KINDS_N6
    for reading, right in RIGHT_N6.items():
        assert {k: v for k, v in found[reading].items() if v} == right, reading
        label = "fixed (all four fixes)" if reading == "fixed" else reading
        assert f"| {label} | {sum(right.values())} of 45" in _section(), reading


@pytest.mark.slow
def test_the_verdicts_on_all_45_six_module_configurations_with_delay_one() -> None:
    _verdicts_are_committed(1)  # what make demo draws


@pytest.mark.long
def test_the_committed_verdict_table_is_what_the_sweep_gives_on_six_modules_delay_two() -> None:
    _verdicts_are_committed(2)  # make test-long: about three minutes


def test_the_committed_verdict_table_is_what_the_sweep_gives_on_four_modules() -> None:
    found = {name: sum(c.values()) for name, c in verdicts(4, 1).items()}
    assert found["paper"] == 1 and found["fixed"] == found["configurations"] == 14
    assert (
        "| paper | 1 of 45 (the rolling loop) |" in _section()
        and "| fixed (all four fixes) | 45 of 45 |" in _section()
    )


@pytest.mark.parametrize("oriented", [False, True])
@pytest.mark.parametrize(("period", "delay"), [(1, 1), (2, 1), (1, 2)])
def test_ac_settles_within_w_plus_one_on_every_two_module_configuration(
    period: int, delay: int, oriented: bool
) -> None:
    # Ports and connection types both, after a link removal; W = P + D (the default).
    two = ac_sweep(2, period=period, delay=delay, oriented=oriented)
    assert (two.configurations, two.settled, two.worst) == (21, 21, period + delay + 1)


@pytest.mark.parametrize("oriented", [False, True])
def test_ac_settles_on_every_two_module_configuration_and_on_three(
    oriented: bool,
) -> None:
    two = ac_sweep(2, period=1, delay=1, oriented=oriented)
    assert (two.configurations, two.settled, two.worst) == (21, 21, 3)
    three = ac_sweep(3, period=1, delay=1, every=2525, oriented=oriented)  # a path, a triangle
    assert (three.configurations, three.settled, three.worst) == (2, 2, 3)
