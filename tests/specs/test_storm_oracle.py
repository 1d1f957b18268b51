"""Storm, an independent engine, reads our exported models and gets our numbers exactly.

Every number here is also a finding of `docs/findings.md` asserted by its own test against
our engine or a closed form; this file adds the third opinion. stormpy is the optional
``storm`` extra, installed by ``make test``; without it these tests are skipped, not failed.
"""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest

pytest.importorskip("stormpy")

from protocol.checker.export import Row, to_drn
from protocol.checker.storm import StormError, solve
from sim.cli import main
from specs.election_analysis import rounds_closed_form
from specs.export import Study, compare, election, loop, recovery, ringsize


def _storm(study: Study) -> dict[str, Fraction | float]:
    result = compare(study)
    assert all(agrees for _, _, agrees in result), [(q.name, q.ours, t) for q, t, _ in result]
    return {q.name: theirs for q, theirs, _ in result}


@pytest.mark.parametrize(("n", "k"), [(2, 2), (3, 2), (3, 3), (4, 4)])
def test_storm_gets_the_expected_rounds_on_fifo_links_and_the_closed_form(n: int, k: int) -> None:
    values = _storm(election(n, k))
    assert values["expected rounds"] == rounds_closed_form(n, k)


def test_storm_gets_p_elected_within_l_rounds() -> None:
    values = _storm(election(3, 3, within=3))
    within = [values[f"P(elected within {r} rounds)"] for r in (1, 2, 3)]
    assert within == [Fraction(5, 9), Fraction(68, 81), Fraction(689, 729)]


def test_on_non_fifo_links_storm_gets_the_min_and_max_rounds_over_schedulers() -> None:
    values = _storm(election(3, 2, links="unordered", within=1))
    assert (values["expected rounds (min)"], values["expected rounds (max)"]) == (
        Fraction(13, 8),
        Fraction(67, 28),
    )


def test_storm_proves_the_non_fifo_three_id_rounds_are_13_9_and_133_78_exactly() -> None:
    # our engine solves this 6,308-state MDP in floating point by default (exact takes
    # minutes); the findings gave 13/9 and 133/78 "to 12 digits": Storm's exact engine
    # confirms them as fractions
    values = _storm(election(3, 3, links="unordered", within=1))
    assert values["expected rounds (min)"] == Fraction(13, 9)
    assert values["expected rounds (max)"] == Fraction(133, 78)


@pytest.mark.parametrize("links", ["fifo", "unordered"])
def test_storm_gets_the_ring_size_error(links: str) -> None:
    values = _storm(ringsize(3, 2, links=links))
    assert set(values.values()) == {Fraction(1, 4)}


@pytest.mark.parametrize(
    ("numbers", "extra", "fastest", "slowest"),
    [(2, 0, 11, 12), (3, 0, 14, 15), (4, 0, 17, 18), (2, 3, 23, 24)],
)
def test_storm_gets_the_expected_ticks_to_the_papers_false_loop(
    numbers: int, extra: int, fastest: int, slowest: int
) -> None:
    values = _storm(loop(numbers=numbers, extra=extra))
    assert values["P(a false loop) (min)"] == 1
    assert values["expected ticks to a false loop (min)"] == fastest
    assert values["expected ticks to a false loop (max)"] == slowest


def test_storm_agrees_the_fixed_reading_never_claims_a_false_loop() -> None:
    values = _storm(loop(reading="fixed"))
    assert values["P(a false loop) (min)"] == 0
    assert values["expected ticks to a false loop (max)"] == float("inf")


def test_storm_gets_the_expected_ticks_of_recovery_under_loss() -> None:
    values = _storm(recovery(3, steps=2, delay=1, loss=Fraction(1, 10)))
    assert values["P(every module ends) (min)"] == 1
    assert values["expected ticks to every module ends (min)"] == Fraction(1813, 243)
    assert values["expected ticks to every module ends (max)"] == Fraction(4000, 243)


# -- the oracle can disagree ----------------------------------------------------------------------
def test_a_wrong_probability_in_the_exported_model_makes_storm_disagree() -> None:
    study = election(2, 2)
    rows = list(study.model.rows)
    (start,) = rows[0]
    (p, a), (q, b), *rest = start.outcomes
    skewed = ((p + Fraction(1, 8), a), (q - Fraction(1, 8), b), *rest)
    rows[0] = (Row(start.action, start.rewards, skewed),)
    mutant = replace(study, model=replace(study.model, rows=tuple(rows)))
    assert not all(agrees for _, _, agrees in compare(mutant))


def test_a_wrong_number_of_ours_is_reported_and_exits_1(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import specs.export

    def wrong(*args: object, **kwargs: object) -> Study:
        study = election(2, 2)
        first, *rest = study.queries
        return replace(study, queries=(replace(first, ours=Fraction(5, 2)), *rest))

    monkeypatch.setitem(specs.export.STUDIES, "election", wrong)
    assert main(["export", "election", "-n", "2", "--ids", "2", "--storm"]) == 1
    err = capsys.readouterr().err
    assert "ours 5/2, Storm 2  DIFFERS" in err and "Storm agrees on 3 of 4" in err


def test_storm_refuses_what_it_cannot_read() -> None:
    with pytest.raises(StormError, match="could not read"):
        solve("@type: DTMC\nnonsense\n", ['P=? [F "x"]'])
    drn = to_drn(election(2, 2).model)
    with pytest.raises(StormError, match="could not check"):
        solve(drn, ["P=? [F"])


def test_the_cli_exports_checks_with_storm_and_writes_prism_files(tmp_path: Path) -> None:
    assert main(["export", "ringsize", "-n", "3", "--ids", "2", "--storm"]) == 0
    base = tmp_path / "ringsize"
    argv = ["export", "ringsize", "-n", "3", "--ids", "2", "--format", "prism", "--out", str(base)]
    assert main(argv) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "ringsize.lab",
        "ringsize.sta",
        "ringsize.tra",
    ]


@pytest.mark.long
def test_our_exact_engine_gets_13_9_and_133_78_too() -> None:
    # minutes: exact policy iteration on the 6,308-state MDP (Storm: about a second)
    study = election(3, 3, links="unordered", within=1, exact=True)
    ours = {q.name: q.ours for q in study.queries}
    assert ours["expected rounds (min)"] == Fraction(13, 9)
    assert ours["expected rounds (max)"] == Fraction(133, 78)
