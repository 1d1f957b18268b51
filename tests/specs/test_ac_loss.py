"""AC on a lossy link: closed form = Markov engine = Storm (docs/findings.md, *Faults*).

Every number below is computed by the engine on the explored model of one docked link
(`specs.ac_loss`), in exact fractions, and compared with the closed form and, where stormpy is
installed, with Storm on the same model exported as DRN; the same numbers are in the findings'
table. The checker's bounds (a new link read within k·P + D ticks, a removed one within W + 1)
are measured on the explored graphs, every schedule and every loss pattern.
"""

from __future__ import annotations

import json
from fractions import Fraction
from functools import cache
from pathlib import Path

import pytest

from protocol.bounds import LOSSY_RUN, ac_lag, ac_removal_lag, loss_run, lossy_window
from protocol.checker import explore
from protocol.checker.storm import available
from protocol.checker.timing import settling_time
from protocol.network import Environment, Network
from protocol.system import System
from protocol.topology import Port, Topology
from sim.cli import main
from specs.ac_loss import (
    HOUR_TICKS,
    LINK,
    LOSSES,
    LinkNumbers,
    ac_of,
    closed_form,
    link_numbers,
    run_slots,
    storm_check,
    worst_detection,
)

TICK = 1 / 30
TEN, TWENTY = Fraction(1, 10), Fraction(1, 5)
storm = pytest.mark.skipif(not available(), reason="stormpy is the optional storm extra")


@cache
def numbers(loss: Fraction, window: int, confirm: int, delay: int = 0) -> LinkNumbers:
    return link_numbers(loss, period=1, window=window, confirm=confirm, delay=delay)


def _storm_agrees(n: LinkNumbers) -> None:
    answers = storm_check(n)
    assert answers and all(ok for *_, ok in answers), [a for a in answers if not a[3]]


# -- today's default: W = P + D = 2, k = 1 ---------------------------------------------------
def test_todays_window_flips_at_two_lost_probes_closed_form_engine_and_storm_agree() -> None:
    per_1000h = []
    for p in LOSSES:
        n, c = numbers(p, 2, 1), closed_form(p, period=1, window=2)
        assert c.run == 2 and n.flips == (p**2, p**2) == c.flips
        assert n.open_ticks == (c.open_ticks, c.open_ticks)  # P (E[N] - r) + W + 1
        assert n.false_close == 0 and n.misread == 0 and n.detect_ticks == 3
        per_1000h.append(n.per_1000_hours)
    assert [numbers(p, 2, 1).open_ticks[0] for p in LOSSES[1:]] == [10101, 2551, 421, 111, 31]
    assert per_1000h[0] == 0 and [round(x, -3) for x in per_1000h[1:]] == [
        21_000,
        85_000,
        513_000,
        1_944_000,
        6_912_000,
    ]
    if available():
        _storm_agrees(numbers(TEN, 2, 1))


def test_the_run_formula_is_the_expected_slots_to_r_losses_in_a_row() -> None:
    # a run of 1: geometric; with p = 1/2 and r = 2 the textbook value 6
    assert run_slots(Fraction(1, 4), 1) == 4 and run_slots(Fraction(1, 2), 2) == 6
    assert run_slots(Fraction(0), 3) == float("inf")
    assert numbers(Fraction(1, 2), 2, 1).open_ticks[0] == 1 * (6 - 2) + 3


# -- the lossy profile: W = 12·P + D, k = 2 -----------------------------------------------------
LONG = pytest.mark.long  # minutes in all: `make test-long`
INF = float("inf")
FIXED_HOPS = [  # loss, (E[T], E[R], false flips per link per 1,000 h): the findings' table
    (Fraction(0), (INF, INF, 0.0)),
    (Fraction(1, 100), (1.0101e26, 1.0202, 2.138e-18)),
    (Fraction(1, 50), (1.2456e22, 1.0408, 1.734e-14)),
    (Fraction(1, 20), (8.6232e16, 1.1053, 2.505e-9)),
    (TEN, (1.1111e13, 1.2222, 1.944e-5)),
    (TWENTY, (1.5259e9, 1.5, 0.1416)),
]
WORST_SCHEDULE = [  # loss, (E[T] on the worst schedule, false flips per link per 1,000 h)
    (Fraction(0), (INF, 0.0)),
    pytest.param(Fraction(1, 100), (1.0101e24, 2.138e-16), marks=LONG),
    pytest.param(Fraction(1, 50), (2.4912e20, 8.670e-13), marks=LONG),
    pytest.param(Fraction(1, 20), (4.3116e15, 5.010e-8), marks=LONG),
    (TEN, (1.1111e12, 1.944e-4)),
    pytest.param(TWENTY, (3.0518e8, 0.7078), marks=LONG),  # 11 s: make test-long
]


@pytest.mark.slow
@pytest.mark.parametrize(("p", "table"), FIXED_HOPS)
def test_the_lossy_profile_on_fixed_hops_holds_a_link_and_reads_a_break_within_half_a_second(
    p: Fraction, table: tuple[float, float, float]
) -> None:
    window = lossy_window(1, 1)  # what ControllerConfig.lossy(delay=1) runs: 13
    n, c = numbers(p, window, 2), closed_form(p, period=1, window=window)
    expected, again, rate = table
    assert c.run == 13 and n.flips == (p**13, p**13)
    assert n.open_ticks == (c.open_ticks, c.open_ticks)
    assert float(n.open_ticks[0]) == pytest.approx(expected, rel=1e-4)
    assert float(n.reconnect_ticks[0]) == pytest.approx(again, rel=1e-4)
    assert n.per_1000_hours == pytest.approx(rate, rel=1e-3) and n.per_1000_hours < 1
    assert n.detect_ticks == 14 == worst_detection(period=1, window=window, confirm=2)
    assert n.false_close == 0 and n.misread == 0 and 14 * TICK < 0.5
    if p == TEN and available():
        _storm_agrees(n)


@pytest.mark.slow
@pytest.mark.parametrize(("p", "table"), WORST_SCHEDULE)
def test_the_lossy_profile_holds_on_the_worst_schedule_of_hops_within_one_tick(
    p: Fraction, table: tuple[float, float]
) -> None:
    expected, rate = table
    # the schedule delivers the probe before a run early and the one after it late: 12
    # losses in a row suffice, and the kindest needs 14
    n, c = numbers(p, 13, 2, delay=1), closed_form(p, period=1, window=13, delay=1)
    assert c.run == LOSSY_RUN and n.flips == (p**14, p**12) == c.flips
    assert n.open_ticks[0] == c.open_ticks
    assert float(n.open_ticks[0]) == pytest.approx(expected, rel=1e-4)
    if p:
        assert c.open_ticks == closed_form(p, period=1, window=12).open_ticks + 1
        assert n.open_ticks[1] > n.open_ticks[0]
    assert n.per_1000_hours == pytest.approx(rate, rel=1e-3) and n.per_1000_hours < 1
    assert n.false_close == 0 and n.misread == 0 and n.detect_ticks == 14


@storm
@pytest.mark.slow
def test_storm_agrees_on_the_lossy_profile_on_the_worst_schedule() -> None:
    _storm_agrees(numbers(TWENTY, 13, 2, delay=1))


@pytest.mark.parametrize(("window", "delay"), [(2, 1), (3, 1), (4, 1), (3, 2), (4, 2)])
def test_with_a_deadline_the_flip_lies_between_p_to_the_w_plus_d_and_p_to_the_w_minus_d(
    window: int, delay: int
) -> None:
    n = numbers(TEN, window, 1, delay)
    c = closed_form(TEN, period=1, window=window, delay=delay)
    assert n.flips == (TEN ** (window + delay), TEN ** (window - delay)) == c.flips
    assert n.open_ticks[0] == c.open_ticks


def test_losing_probes_both_ways_gives_the_numbers_of_the_measured_direction() -> None:
    for window, confirm in ((2, 1), (2, 2)):
        one = link_numbers(TEN, period=1, window=window, confirm=confirm, detect=False)
        both = link_numbers(TEN, period=1, window=window, confirm=confirm, detect=False, both=True)
        assert (one.flips, one.open_ticks, one.reconnect_ticks) == (
            both.flips,
            both.open_ticks,
            both.reconnect_ticks,
        )
        assert both.states > one.states


def test_a_longer_period_covers_fewer_probes_in_the_same_window() -> None:
    n = link_numbers(TEN, period=2, window=5, confirm=1)
    c = closed_form(TEN, period=2, window=5)
    assert loss_run(2, 5) == c.run == 2 and n.flips == (TEN**2, TEN**2)
    assert n.open_ticks == (c.open_ticks, c.open_ticks) == (2 * (run_slots(TEN, 2) - 2) + 6,) * 2


def test_hysteresis_costs_only_the_time_to_read_a_link_again() -> None:
    plain, twice = numbers(TEN, 13, 1), numbers(TEN, 13, 2)
    assert plain.flips == twice.flips and plain.open_ticks == twice.open_ticks
    assert plain.reconnect_ticks[0] == Fraction(1, 9)  # the next probe: p / (1 - p)
    assert twice.reconnect_ticks[0] > 1 + plain.reconnect_ticks[0]


# -- the checker's bounds: a new link within k·P + D, a removed one within W + 1 -------------------
@pytest.mark.parametrize(
    ("period", "window", "confirm", "delay"),
    [(1, 2, 1, 1), (1, 2, 2, 1), (1, 3, 3, 1), (2, 4, 2, 1), (1, 4, 2, 2), (2, 6, 3, 2)],
)
def test_ac_reads_a_new_link_within_k_p_plus_d_and_a_removed_one_within_w_plus_one(
    period: int, window: int, confirm: int, delay: int
) -> None:
    ac = ac_of(period, window, confirm)
    attach = System(
        Topology(2, []),
        ac,
        network=Network(deadline=delay),
        environment=Environment(attach=(LINK,), changes=1),
    )

    def reads(view: object) -> bool:
        state = view.modules[0]  # type: ignore[attr-defined]
        return ac.is_connected(state, Port.FRONT) == bool(view.topology.links)  # type: ignore[attr-defined]

    lag = settling_time(explore(attach, edges=True), reads).bound
    assert lag == ac_lag(period, delay, confirm=confirm) == confirm * period + delay
    seen = worst_detection(period=period, window=window, confirm=confirm, delay=delay)
    assert seen == ac_removal_lag(window) == window + 1


# -- the command -----------------------------------------------------------------------------
def test_analyze_ac_loss_prints_the_table_and_writes_the_plot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plot = tmp_path / "ac.png"
    args = ["analyze", "ac-loss", "--loss", "1/10", "--window", "3", "--confirm", "1"]
    assert main([*args, "--plot", str(plot), "--max-window", "4"]) == 0
    out = capsys.readouterr().out
    assert "10.00%  0.001 " in out and "1111 (1111)" in out and "within 4 ticks" in out
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main([*args, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    (row,) = data["rows"]
    assert row["open_ticks"] == ["1111", "1111"] and row["closed_form"]["open_ticks"] == "1111"
    assert data["config"]["analysis"] == "ac-loss" and data["worst_detection_ticks"] == 4
    assert row["flips_per_link_per_1000_hours"] == pytest.approx(2 * 1000 * HOUR_TICKS / 1111.1111)


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--loss", "1"], "--loss must be at least 0 and below 1, got 1"),
        (["--loss", "1/0"], "--loss needs fractions such as 1/10 or 0.1"),
        (["--window", "1", "--delay", "1"], "window 1 is below P + D = 2"),
        (["--window", "41"], "--window must be at most 40"),
        (["--confirm", "0"], "--confirm must be at least 1"),
        (["--delay", "3"], "--delay must be at most 2"),
    ],
)
def test_bad_input_is_one_line_and_exit_two(
    flags: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["analyze", "ac-loss", *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_a_storm_answer_that_differs_exits_one(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import specs.ac_loss

    def wrong(n: LinkNumbers) -> list[tuple[str, object, object, bool]]:
        return [("P(one decision flips) (max)", n.flips[1], Fraction(1, 3), False)]

    monkeypatch.setattr(specs.ac_loss, "storm_check", wrong)
    monkeypatch.setattr("specs.analysis_config.AcLossAnalysisConfig.validate", lambda self: None)
    flags = ["--loss", "1/10", "--window", "2", "--confirm", "1", "--storm"]
    assert main(["analyze", "ac-loss", *flags]) == 1
    assert "DIFFERS" in capsys.readouterr().out
