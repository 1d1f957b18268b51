"""Hop-counted recovery (section 4) under the checker: the findings of docs/findings.md.

Models: `specs.recovery.recovery_system` (a ring lying flat, the leader module 0, size and
leader given), toy tables of a few steps; every schedule, untimed or with a deadline D.
"""

from __future__ import annotations

from fractions import Fraction

import pytest

from protocol.checker import check
from protocol.checker.properties import sometimes
from protocol.recovery import Advance, RecoveryState
from specs.recovery import recovery_automaton, recovery_properties, recovery_system
from specs.recovery_analysis import expected_ticks, worst_formula, worst_ticks
from specs.views import layers

ENDS_EARLY = "ends only after every module performed the last step"
SKEW = "skew at most one step"
TERMINATES = "the leader terminates"
ALL_END = "every module knows recovery ended"


def _check(n: int, reading: str, advance: Advance, delay: int | None, **options: object):
    faults = options.pop("faults", ())
    believed = options.pop("believed", None)
    leaders = options.pop("leaders", (0,))
    r = recovery_automaton(n, reading=reading, advance=advance, **options)  # type: ignore[arg-type]
    system = recovery_system(n, r, delay=delay, faults=faults, believed=believed, leaders=leaders)
    props = recovery_properties(r.last, leader=leaders[0] if len(leaders) == 1 else None)
    failed = sometimes(
        "a module finds N wrong",
        lambda v: any(s is not None and s.failed for s in layers(v, RecoveryState)),
    )
    return check(system, [*props, failed])


def _violated(result) -> dict[str, int]:
    return {
        d.name: len(d.trace) if d.trace else 0
        for d in result.violations
        if d.name != "a module finds N wrong"
    }


@pytest.mark.parametrize(
    ("advance", "steps"), [(Advance.TIMER, 13), (Advance.RETURN, 8), (Advance.SETTLE, 10)]
)
def test_in_every_reading_the_paper_lets_a_module_leave_recovery_before_the_loop_is_done(
    advance: Advance, steps: int
) -> None:
    # RecoveryStep >= LAST_STEP: a module ends when it performs the final step itself, while
    # the modules after it have not; the only violation of a fault-free run.
    result = _check(3, "paper", advance, 1, steps=3, period=3, settle=1)
    assert _violated(result) == {ENDS_EARLY: steps}


@pytest.mark.parametrize(("n", "delay"), [(n, d) for n in range(2, 7) for d in (1, 2)])
def test_a_timer_keeps_every_module_within_one_step_iff_its_period_is_n_minus_1_d_plus_1(
    n: int, delay: int
) -> None:
    bound = (n - 1) * delay + 1
    at = _check(n, "paper", Advance.TIMER, delay, steps=3, period=bound)
    below = _check(n, "paper", Advance.TIMER, delay, steps=3, period=bound - 1)
    assert at.discoveries[SKEW].ok
    assert bound == 1 or not below.discoveries[SKEW].ok


@pytest.mark.parametrize("period", [2, 20])
def test_untimed_no_timer_keeps_the_skew_at_one_step(period: int) -> None:
    # the leader's own ticks outrun a message that nothing forces to arrive: start, then P
    # ticks, and the second step is out while the first is still on its way
    result = _check(3, "paper", Advance.TIMER, None, steps=3, period=period)
    assert _violated(result)[SKEW] == period + 1


@pytest.mark.parametrize("n", range(2, 7))
@pytest.mark.parametrize("delay", [None, 1])
@pytest.mark.parametrize("advance", [Advance.RETURN, Advance.SETTLE])
def test_advancing_on_returns_keeps_the_skew_on_any_network_and_the_fixes_hold_everything(
    n: int, delay: int | None, advance: Advance
) -> None:
    paper = _check(n, "paper", advance, delay, steps=3, settle=1)
    # (with two modules the one after the leader is also the last)
    assert set(_violated(paper)) == ({ENDS_EARLY} if n > 2 else set())
    # untimed, a timer means nothing: the fixed reading without retransmission
    retransmit = None if delay is None else n + 1
    fixed = _check(n, "fixed", advance, delay, steps=3, settle=1, retransmit=retransmit)
    assert _violated(fixed) == {}


def test_untimed_retransmission_into_bounded_buffers_keeps_every_property() -> None:
    fixed = _check(3, "fixed", Advance.SETTLE, None, steps=3, settle=1, retransmit=4)
    assert fixed.states == 8564 and _violated(fixed) == {}


# (reading, advance, fault) -> (states, {violated property: shortest trace}) on 3 modules,
# D = 1, three steps, P = 3, S = 1, R = 4 (docs/findings.md, "Recovery under faults").
FAULTS: dict[tuple[str, Advance, str], tuple[int, dict[str, int]]] = {
    ("paper", Advance.TIMER, "loss"): (
        110,
        {ENDS_EARLY: 11, ALL_END: 15, SKEW: 5, "steps in order": 12, TERMINATES: 15},
    ),
    ("paper", Advance.TIMER, "dup"): (248, {ENDS_EARLY: 13}),
    ("paper", Advance.TIMER, "restart"): (154, {ENDS_EARLY: 13, SKEW: 7}),
    ("paper", Advance.TIMER, "restart-leader"): (
        392,
        {
            "each module runs its own row": 5,
            ENDS_EARLY: 13,
            ALL_END: 13,
            "no row outside the table": 5,
            "no step again with other angles": 6,
            SKEW: 8,
            "steps in order": 10,
            TERMINATES: 26,
        },
    ),
    ("paper", Advance.TIMER, "open"): (
        156,
        {ENDS_EARLY: 11, ALL_END: 15, SKEW: 5, TERMINATES: 15},
    ),
    ("paper", Advance.RETURN, "loss"): (27, {ENDS_EARLY: 8, ALL_END: 9, TERMINATES: 9}),
    ("paper", Advance.RETURN, "dup"): (138, {ENDS_EARLY: 8}),
    ("paper", Advance.RETURN, "restart"): (71, {ENDS_EARLY: 8, SKEW: 5}),
    ("paper", Advance.RETURN, "open"): (59, {ENDS_EARLY: 8, ALL_END: 11, TERMINATES: 11}),
    ("paper", Advance.RETURN, "restart-leader"): (
        114,
        {
            "each module runs its own row": 5,
            ENDS_EARLY: 8,
            ALL_END: 17,
            "no row outside the table": 5,
            "no step again with other angles": 6,
            SKEW: 6,
            TERMINATES: 20,
        },
    ),
    ("fixed", Advance.SETTLE, "loss"): (169, {}),
    ("fixed", Advance.SETTLE, "dup"): (351, {}),
    ("fixed", Advance.SETTLE, "restart"): (
        204,
        {ENDS_EARLY: 15, SKEW: 6, "terminates after every module performed the last step": 14},
    ),
    ("fixed", Advance.SETTLE, "restart-leader"): (
        116,
        {ENDS_EARLY: 15, ALL_END: 15, SKEW: 7, TERMINATES: 15},
    ),
    ("fixed", Advance.SETTLE, "open"): (222, {ALL_END: 28, TERMINATES: 18}),
    # the fault-tolerant program's recovery: progress kept across a reboot, resumed by the leader
    ("resilient", Advance.SETTLE, "loss"): (169, {}),
    ("resilient", Advance.SETTLE, "dup"): (351, {}),
    ("resilient", Advance.SETTLE, "restart"): (148, {}),
    ("resilient", Advance.SETTLE, "restart-leader"): (349, {}),
    ("resilient", Advance.SETTLE, "open"): (222, {ALL_END: 28, TERMINATES: 18}),
}


@pytest.mark.parametrize("case", list(FAULTS), ids=lambda c: f"{c[0]}-{c[1].value}-{c[2]}")
def test_each_fault_breaks_what_the_findings_say_and_the_fixes_survive_loss_and_duplicates(
    case: tuple[str, Advance, str],
) -> None:
    reading, advance, fault = case
    result = _check(
        3, reading, advance, 1, steps=3, period=3, settle=1, retransmit=4, faults=(fault,)
    )
    assert (result.states, _violated(result)) == FAULTS[case]


@pytest.mark.parametrize("n", [3, 4, 5, pytest.param(6, marks=pytest.mark.long)])
def test_kept_progress_and_a_resuming_leader_survive_every_fault_but_an_opened_loop(n: int) -> None:
    # The resilient reading (Recovery persist): a lost message, a duplicate, a module's
    # reboot and the leader's, all four in one run (each once, mid-sequence), D = 1: every
    # property holds (5,456 / 12,620 / 25,127 / 45,135 states for 3 / 4 / 5 / 6 modules).
    # `rolltrack check recovery --reading resilient --faults loss,dup,restart,restart-leader`
    every = ("loss", "dup", "restart", "restart-leader")
    result = _check(
        n, "resilient", Advance.SETTLE, 1, steps=3, settle=1, faults=every, retransmit=n + 1
    )
    assert _violated(result) == {}
    assert result.states == {3: 5_456, 4: 12_620, 5: 25_127, 6: 45_135}[n]


@pytest.mark.long
def test_untimed_kept_progress_survives_a_reboot_of_the_leader_on_four_modules() -> None:
    # No delivery deadline: every schedule of 4 modules, the leader rebooting mid-sequence.
    result = _check(
        4,
        "resilient",
        Advance.SETTLE,
        None,
        steps=3,
        settle=1,
        retransmit=5,
        faults=("restart-leader",),
    )
    assert _violated(result) == {} and result.states == 181_608


@pytest.mark.parametrize("believed", [3, 5])
def test_with_a_wrong_n_the_paper_looks_up_rows_the_table_lacks_and_the_fix_stops(
    believed: int,
) -> None:
    # N = 4 modules told N = 3 or 5. The paper's leader passes on a message whose hop count
    # is not N, as any module would; the fixed modules see the mismatch and stop.
    paper = _check(4, "paper", Advance.RETURN, 1, steps=3, believed=believed)
    assert _violated(paper)["no row outside the table"] == 5
    fixed = _check(4, "fixed", Advance.SETTLE, 1, steps=3, believed=believed, retransmit=5)
    assert fixed.discoveries["a module finds N wrong"].ok
    assert fixed.discoveries["no row outside the table"].ok
    assert set(_violated(fixed)) == {TERMINATES, ALL_END, "the last step is performed"}


def test_a_wrong_n_that_divides_the_ring_is_invisible_to_hop_counts() -> None:
    # Two leaders two apart on a ring of 4, both told N = 2 (what Itai-Rodeh concludes when
    # the ids repeat with period 2): each takes the other's message for its own return.
    fixed = _check(4, "fixed", Advance.SETTLE, 1, steps=3, believed=2, leaders=(0, 2), retransmit=5)
    assert not fixed.discoveries["a module finds N wrong"].ok
    assert _violated(fixed) == {
        SKEW: 3,
        "terminates after every module performed the last step": 11,
        "one termination, by the leader": 13,
    }


@pytest.mark.parametrize("reading", ["paper", "fixed"])
@pytest.mark.parametrize("advance", list(Advance))
@pytest.mark.parametrize(("n", "delay"), [(2, 1), (3, 2), (5, 1)])
def test_the_worst_case_time_to_the_end_is_the_closed_form(
    reading: str, advance: Advance, n: int, delay: int
) -> None:
    if reading == "fixed" and advance is Advance.TIMER:
        return
    for steps in (1, 3):
        found = worst_ticks(n, reading, advance, steps=steps, delay=delay, settle=2)
        assert found.bound == worst_formula(n, reading, advance, steps=steps, delay=delay, settle=2)


@pytest.mark.parametrize(("n", "paper", "fixed"), [(6, 55, 70), (8, 73, 90), (10, 91, 110)])
def test_nine_steps_on_the_papers_loops_take_at_worst(n: int, paper: int, fixed: int) -> None:
    # D = 1; the paper on its timer P = (n - 1)D + 1, the fixed reading settling 1 tick.
    assert worst_ticks(n, "paper", Advance.TIMER, steps=9, delay=1).bound == paper
    assert worst_ticks(n, "fixed", Advance.SETTLE, steps=9, delay=1).bound == fixed


def test_at_the_hardwares_three_seconds_a_step_six_modules_take_24_seconds() -> None:
    # 30 ticks a second: P = 90 ticks; 1 + 8 P + n D ticks
    found = worst_ticks(6, "paper", Advance.TIMER, steps=9, delay=1, period=90)
    assert found.bound == 727 and round(found.bound / 30, 1) == 24.2


@pytest.mark.parametrize(("n", "best", "worst"), [(8, 129.08, 209.08), (10, 215.48, 315.48)])
def test_with_a_tenth_of_messages_lost_eight_and_ten_modules_expect(
    n: int, best: float, worst: float
) -> None:
    found = expected_ticks(n, "fixed", Advance.SETTLE, steps=9, delay=1, loss=Fraction(1, 10))
    assert found.best == pytest.approx(best, abs=0.01)
    assert found.worst == pytest.approx(worst, abs=0.01)


def test_with_a_tenth_of_messages_lost_only_retransmission_ends_recovery_surely() -> None:
    tenth = Fraction(1, 10)
    paper = expected_ticks(6, "paper", Advance.RETURN, steps=9, delay=1, loss=tenth, exact=True)
    assert paper.completes == Fraction(9, 10) ** 54 and paper.worst is None  # 54 messages
    fixed = expected_ticks(6, "fixed", Advance.SETTLE, steps=9, delay=1, loss=tenth)
    assert fixed.completes == pytest.approx(1.0)
    assert fixed.best == pytest.approx(71.72, abs=0.01)
    assert fixed.worst == pytest.approx(131.72, abs=0.01)


def test_a_lossy_link_keeps_the_progress_its_module_keeps_across_a_reboot() -> None:
    # The lossy wrapper hands a reboot to the program inside it: the resilient recovery keeps
    # its step on a lossy link as on a perfect one (else `analyze recovery --loss` would judge
    # the resilient reading with its memory wiped).
    from protocol.automaton import Receive
    from protocol.orientation import Side
    from protocol.recovery import StepMsg
    from protocol.topology import Port
    from specs.recovery_analysis import LossyReceipt

    r = recovery_automaton(3, reading="resilient", advance=Advance.SETTLE, settle=1, retransmit=4)
    performed = RecoveryState(step=1, hop=2, size=3, requested=True)
    lossy = LossyReceipt(r, Fraction(1, 10), port=Port.FRONT)
    assert lossy.reboot(performed) == r.reboot(performed) != r.initial()
    assert lossy.reboot(performed).step == 1
    # only what arrives on the port is lost: a receipt elsewhere is the program's own
    back = Receive(Port.BACK, StepMsg(2, 1, Side.LEFT))
    assert lossy.step(performed, back) == r.step(performed, back)
    assert len(lossy.step(performed, Receive(Port.FRONT, back.msg))) == 2
