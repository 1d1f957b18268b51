"""What checking the paper's loop detection revealed (docs/findings.md, section Loop detection).

Each test reproduces one finding: the paper's reading fails, the smallest fix that keeps the
design holds, with pinned state counts and counterexample lengths.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import pytest

from protocol.checker import Result, check
from protocol.checker.markov import chain_of, expected_reward, probability
from protocol.checker.timing import settling_time, terminal_values
from protocol.hormone import Forward, HormoneState, NotALoop
from protocol.topology import Topology
from specs.loop import (
    CYCLE_TRUTH,
    LOOP_TRUTH,
    NO_FALSE_LOOP,
    chain,
    flags,
    hormone_system,
    in_flight_hormones,
    loop_environment,
    loop_properties,
    no_false_loop,
    ring,
    truth_of,
)
from specs.loop_params import LoopParams, Reading, hormone, min_period, min_timeout
from specs.loop_sweeps import verdicts

PAPER, FIXED = Reading.PAPER, Reading.FIXED


def run(
    topology: Topology,
    reading: Reading,
    params: LoopParams,
    *,
    changes: int = 0,
    oriented: bool | None = None,
    **options: Any,
) -> Result:
    h = hormone(reading, params, **options)
    if oriented is None:
        oriented = reading is FIXED
    system = hormone_system(topology, h, delay=params.delay, changes=changes, oriented=oriented)
    return check(system, loop_properties())


def status(result: Result, name: str) -> tuple[str, int | None]:
    d = result.discoveries[name]
    return d.status, None if d.trace is None else len(d.trace)


def emitted(result: Result, name: str) -> list[int]:
    """The numbers of the hormones emitted along a counterexample, in order."""
    trace = result.discoveries[name].trace
    assert trace is not None and result.exploration is not None
    system = result.exploration.model
    out = []
    for before, step in zip(trace.steps, trace.steps[1:], strict=False):
        assert step.action is not None
        if step.action.kind == "tick":
            effects = system.explain(before.key, step.action, step.key)  # type: ignore[attr-defined]
            out += [e.msg.number for _, e in effects if isinstance(e.msg, NotALoop)]
    return out


# -- 1. the random number can repeat --------------------------------------------------------------
def test_a_repeated_random_number_makes_a_chain_drop_a_hormone_and_claim_a_loop() -> None:
    params = LoopParams.smallest(3, delay=1)  # G = 3, T = 5
    paper = run(chain(3), PAPER, params)
    assert (paper.states, status(paper, NO_FALSE_LOOP)) == (65, ("violated", 11))
    assert emitted(paper, NO_FALSE_LOOP) == [0, 0]
    assert status(run(chain(3), FIXED, params), NO_FALSE_LOOP) == ("holds", None)


@pytest.mark.parametrize("factor", [2, 4])
def test_no_timeout_avoids_it_a_longer_one_only_needs_more_repeats(factor: int) -> None:
    params = LoopParams.smallest(3, delay=1)
    long = params.but(timeout=factor * params.period)
    paper = run(chain(3), PAPER, long)
    assert status(paper, NO_FALSE_LOOP)[0] == "violated"
    numbers = emitted(paper, NO_FALSE_LOOP)
    assert len(set(numbers)) == 1 and len(numbers) == factor + 1


@pytest.mark.parametrize(
    ("numbers", "extra", "fastest", "slowest"),
    [(2, 0, 11, 12), (3, 0, 14, 15), (4, 0, 17, 18), (2, 3, 23, 24), (3, 3, 41, 42)],
)
def test_a_false_loop_is_certain_and_expected_after_about_g_times_r_ticks(
    numbers: int, extra: int, fastest: int, slowest: int
) -> None:
    base = LoopParams.smallest(3, delay=1)  # G = 3, T = 5
    params = base.but(numbers=numbers, timeout=base.timeout + extra)
    system = hormone_system(chain(3), hormone(PAPER, params), delay=1)
    result = check(system, loop_properties())
    assert result.exploration is not None
    mdp = chain_of(result.exploration)
    false_loop = mdp.states_where(lambda v: not loop_properties()[0](v))
    assert probability(mdp, false_loop, objective="min") == 1

    def tick(view: Any, action: Any) -> int:
        return 1 if action.kind == "tick" else 0

    lo = expected_reward(mdp, false_loop, tick, objective="min")
    hi = expected_reward(mdp, false_loop, tick, objective="max")
    assert (lo, hi) == (Fraction(fastest), Fraction(slowest))
    if not extra:
        assert lo == params.period * numbers + params.timeout


# -- 2. hormones still in flight when a chain closes ----------------------------------------------
def test_two_hormones_in_flight_when_a_chain_closes_circulate_for_ever() -> None:
    params = LoopParams(3, 1, 1, min_timeout(3, 1, 1))  # G = 1 <= (n - 1) D
    for reading, length in ((PAPER, 13), (FIXED, 12)):
        result = run(chain(3), reading, params, changes=1)
        assert status(result, LOOP_TRUTH) == ("violated", length)
        trace = result.discoveries[LOOP_TRUTH].trace
        assert trace is not None and trace.is_lasso and result.exploration is not None
        system = result.exploration.model
        loop = [system.view(s.key) for s in trace.steps[trace.loop_start or 0 :]]
        assert all(in_flight_hormones(v) >= 2 for v in loop)
        assert all(m.kind.value == "FT&BK" and not m.is_in_loop for v in loop for m in v.modules)


def test_the_shortest_lasso_reported_is_eight_steps_on_a_two_module_ring() -> None:
    result = run(chain(2), PAPER, LoopParams(2, 2, 1, 1), changes=1)
    assert (result.states, status(result, LOOP_TRUTH)) == (237, ("violated", 8))


def test_no_smaller_chain_or_deadline_gives_a_shorter_lasso() -> None:
    lengths = {}
    for n in (2, 3):
        for delay in (1, 2):
            for period in range(1, (n - 1) * delay + 1):
                params = LoopParams(n, delay, period, min_timeout(n, delay, period))
                found = status(run(chain(n), PAPER, params, changes=1), LOOP_TRUTH)
                assert found[0] == "violated"
                lengths[(n, delay, period)] = found[1]
    assert min(lengths.values()) == 8 == lengths[(2, 2, 1)]


@pytest.mark.parametrize(("n", "delay", "memory"), [(3, 1, 1), (4, 1, 1), (3, 2, 1), (4, 1, 2)])
def test_the_fix_is_k_times_g_above_n_minus_one_times_d(n: int, delay: int, memory: int) -> None:
    g = min_period(n, delay, memory=memory)
    assert memory * g > (n - 1) * delay >= memory * (g - 1)
    for period, verdict in ((g, "holds"), (g - 1, "violated")):
        params = LoopParams(n, delay, period, min_timeout(n, delay, period), memory + 1, memory)
        result = run(chain(n), FIXED, params, changes=1)
        assert status(result, LOOP_TRUTH)[0] == verdict, (period, verdict)


# -- 3. a loop that opens leaves a stale isInLoop at the new chain head ---------------------------
def test_the_new_chain_head_keeps_is_in_loop_for_ever_after_the_loop_opens() -> None:
    params = LoopParams.smallest(3, delay=1)
    paper = run(ring(3), PAPER, params, changes=1)
    assert (paper.states, status(paper, LOOP_TRUTH)) == (443, ("violated", 19))
    trace = paper.discoveries[LOOP_TRUTH].trace
    assert trace is not None and paper.exploration is not None
    last = paper.exploration.model.view(trace.steps[-1].key).modules
    assert [str(m.kind) for m in last if isinstance(m, HormoneState) and m.is_in_loop] == ["BK"]
    fixed = run(ring(3), FIXED, params, changes=1)
    assert status(fixed, LOOP_TRUTH) == ("holds", None)


# -- 4. mis-oriented configurations ---------------------------------------------------------------
MIS_CYCLE = Topology.parse("0.B-1.F 1.B-2.B 2.F-3.F 3.B-0.F")
FT_ENDS = Topology.parse("0.F-1.F 1.B-2.F 2.B-3.F")
BK_ENDS = Topology.parse("0.B-1.F 1.B-2.F 2.B-3.B")


def settles_to(result: Result) -> set[Any]:
    assert result.exploration is not None
    return terminal_values(result.exploration, flags)


def test_a_mis_oriented_cycle_declares_every_module_in_a_loop() -> None:
    params = LoopParams.smallest(4, delay=1)
    paper = run(MIS_CYCLE, PAPER, params)
    assert settles_to(paper) == {(True,) * 4} and truth_of(MIS_CYCLE).in_loop == (False,) * 4
    assert status(paper, CYCLE_TRUTH) == ("holds", None)
    assert status(paper, NO_FALSE_LOOP)[0] == "violated"
    assert settles_to(run(MIS_CYCLE, FIXED, params)) == {(False,) * 4}


def test_a_chain_without_a_bk_end_has_no_emitter_and_its_middle_claims_a_loop() -> None:
    params = LoopParams.smallest(4, delay=1)
    paper = run(FT_ENDS, PAPER, params, fresh=True)
    assert settles_to(paper) == {(False, True, True, False)}
    assert settles_to(run(FT_ENDS, FIXED, params)) == {(False,) * 4}


def test_two_bk_ends_emit_numbers_that_collide_and_a_module_drops_both_streams() -> None:
    params = LoopParams.smallest(4, delay=1)
    fresh = run(BK_ENDS, PAPER, params, fresh=True)
    assert status(fresh, NO_FALSE_LOOP) == ("violated", 19)
    assert status(run(BK_ENDS, FIXED, params), NO_FALSE_LOOP) == ("holds", None)


def test_the_two_readings_of_forward_differ_only_on_mis_oriented_links() -> None:
    params = LoopParams.smallest(4, delay=1)
    for topology in (chain(4), ring(4)):
        a = run(topology, PAPER, params, forward=Forward.OPPOSITE, changes=1)
        b = run(topology, PAPER, params, forward=Forward.BACK, changes=1)
        assert a.states == b.states
    a = run(BK_ENDS, PAPER, params, fresh=True, forward=Forward.OPPOSITE)
    b = run(BK_ENDS, PAPER, params, fresh=True, forward=Forward.BACK)
    assert a.states != b.states


def test_on_four_modules_the_paper_is_right_on_the_loop_only_and_each_fix_adds_its_kinds() -> None:
    found = verdicts(4, 1)
    totals = {name: sum(c.values()) for name, c in found.items()}
    assert totals == {
        "configurations": 14,
        "paper": 1,
        "paper + fresh numbers": 8,
        "paper + fresh numbers + oriented types": 14,
        "fixed": 14,
    }


# -- 5. after a change a module may drop the first hormone of its new emitter ---------------------
def test_after_a_change_a_stale_memory_can_drop_a_new_emitters_first_hormone() -> None:
    params = LoopParams.smallest(3, delay=1)  # G = 3
    bounds = {}
    for anywhere in (False, True):
        env = loop_environment(chain(3), 2, anywhere=anywhere)
        system = hormone_system(
            chain(3), hormone(FIXED, params), delay=1, environment=env, oriented=True
        )
        result = check(system, loop_properties(cycles=False))
        assert result.exploration is not None
        assert status(result, LOOP_TRUTH) == ("holds", None)
        found = settling_time(result.exploration, no_false_loop)
        bounds[anywhere] = found.bound
        if anywhere:
            assert found.trace is not None and _drops(system, found.trace) == 1
    # Reopening where it closed: G + (n - 2) D; anywhere: one hormone more, 2G + (n - 2) D.
    assert bounds == {False: 4, True: 7}


def _drops(system: Any, trace: Any) -> int:
    """Hormones delivered to an FT&BK module that it did not forward (already sent)."""
    dropped = 0
    for before, step in zip(trace.steps, trace.steps[1:], strict=False):
        if step.action.kind == "deliver":
            target = system.view(before.key).modules
            effects = system.explain(before.key, step.action, step.key)
            receiver = system.channel_ends(step.action.a)[1].module
            if target[receiver].kind.value == "FT&BK" and not effects:
                dropped += 1
    return dropped
