"""The checker catches every known-buggy Itai–Rodeh election, with its shortest trace.

Variants are in `specs.election_variants`; each changes one hook of the real automaton (or
runs the FIFO variant on links that reorder). The correct protocol passes the same checks.
"""

from __future__ import annotations

import pytest

from protocol.checker import Symmetry, check, explore
from protocol.checker.markov import chain_of, fair_avoidance, probability
from protocol.network import Order
from protocol.system import System
from specs.election import elected, election_properties, election_system
from specs.election_variants import VARIANTS


def variant(name: str, n: int) -> System:
    automaton, rounds, forced = VARIANTS[name](n, None)
    return election_system(n, rounds=rounds, order=forced or Order.FIFO, automaton=automaton)


def violated(system: System) -> dict[str, int]:
    result = check(system, election_properties(), symmetry=True)
    return {
        d.name: len(d.trace) if d.trace is not None else -1
        for d in result.discoveries.values()
        if d.status == "violated" and not d.name.startswith("a leader is eventually")
    }


def elected_with_probability(system: System) -> tuple[float, float, bool]:
    chain = chain_of(explore(system, symmetry=Symmetry(system)))
    target = chain.states_where(elected)
    low, high = (float(probability(chain, target, objective=o)) for o in ("min", "max"))
    return low, high, fair_avoidance(chain, target) is None


@pytest.mark.parametrize("n", [2, 3, 4])
def test_the_correct_election_violates_nothing_but_the_adversarial_eventually(n: int) -> None:
    assert violated(election_system(n)) == {}


@pytest.mark.parametrize(("n", "steps"), [(2, 4), (3, 7), (4, 10)])
def test_without_the_clash_bit_two_modules_with_the_top_id_both_lead(n: int, steps: int) -> None:
    found = violated(variant("no-clash-bit", n))
    assert found["at most one leader"] == steps
    assert found["ends with one leader who knows it"] == steps


def test_without_round_numbers_on_non_fifo_links_everyone_can_end_passive() -> None:
    found = violated(variant("no-rounds-non-fifo", 3))
    assert found["a candidate remains"] == 8
    assert found["ends with one leader who knows it"] == 10
    low, high, fair = elected_with_probability(variant("no-rounds-non-fifo", 3))
    assert low == pytest.approx(13 / 16) and high == pytest.approx(1) and not fair


def test_without_round_numbers_two_modules_are_still_safe_on_non_fifo_links() -> None:
    # With two modules the overtaking that breaks the variant cannot happen.
    assert violated(variant("no-rounds-non-fifo", 2)) == {}
    assert elected_with_probability(variant("no-rounds-non-fifo", 2)) == (1.0, 1.0, True)


def test_a_hop_count_compared_with_n_minus_one_elects_the_wrong_module() -> None:
    assert violated(variant("hop-size-minus-one", 2))["at most one leader"] == 2
    assert violated(variant("hop-size-minus-one", 3)) == {"ends with one leader who knows it": 6}


def test_a_hop_count_compared_with_n_plus_one_never_elects_anyone() -> None:
    # Its own message passes the sender at hop N and circles for ever: a livelock, which no
    # safety property sees. Non-vacuity and the Markov analysis do.
    assert violated(variant("hop-size-plus-one", 3)) == {"a leader is elected": -1}
    assert elected_with_probability(variant("hop-size-plus-one", 3)) == (0.0, 0.0, False)


def test_rolltrack_check_passes_the_election_and_fails_each_buggy_variant(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from sim.cli import main

    assert main(["check", "election", "-n", "3", "--symmetry"]) == 0
    assert "violated" not in capsys.readouterr().out
    assert main(["check", "election", "-n", "3", "--variant", "no-clash-bit"]) == 1
    out = capsys.readouterr().out
    assert _verdict(out, "at most one leader") == "violated" and "1: LEADER r0; 2: LEADER" in out
    assert main(["check", "election", "-n", "3", "--variant", "hop-size-plus-one"]) == 1
    assert _verdict(capsys.readouterr().out, "a leader is elected") == "violated"


def _verdict(table: str, name: str) -> str:
    row = next(line for line in table.splitlines() if line.startswith(name + "  "))
    return row[len(name) :].split()[1]
