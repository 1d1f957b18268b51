"""Message sequence charts label each lifeline with the automaton's own description."""

from __future__ import annotations

from protocol.checker import check
from protocol.checker.msc import render_msc
from specs.loop import NO_FALSE_LOOP, chain, hormone_system, loop_properties
from specs.loop_params import LoopParams, Reading, hormone


def test_lifelines_show_describe_not_repr() -> None:
    params = LoopParams.smallest(3, delay=1)
    system = hormone_system(chain(3), hormone(Reading.PAPER, params), delay=1)
    trace = check(system, loop_properties()).discoveries[NO_FALSE_LOOP].trace
    assert trace is not None
    svg = render_msc(system, trace)
    assert ">BK t=5<" in svg and "HormoneState(" not in svg


def test_a_chart_draws_the_messages_already_in_flight_at_power_up() -> None:
    # every module of the election sends at power-up, so its initial states hold messages in
    # flight; the chart used to pop them from an empty list (rolltrack check election --trace)
    from protocol.checker import always
    from specs.election import elected, election_system

    system = election_system(3, ids=3)
    result = check(system, [always("never elected", lambda v: not elected(v))])
    trace = result.discoveries["never elected"].trace
    assert trace is not None and system.view(trace.steps[0].key).in_flight()
    svg = render_msc(system, trace)
    deliveries = sum(
        1 for s in trace.steps[1:] if s.action is not None and s.action.kind == "deliver"
    )
    assert deliveries > 0 and svg.count('marker-end="url(#a)"') == deliveries
