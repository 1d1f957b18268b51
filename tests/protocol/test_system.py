"""Network semantics, time models and environment actions of `System`, on hand-sized models."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import pytest

from protocol.automaton import (
    Automaton,
    AutomatonError,
    Command,
    Event,
    Note,
    Outcome,
    Outcomes,
    Receive,
    Send,
    Sense,
    Stack,
    Start,
    Tick,
    Update,
    stay,
    uniform,
)
from protocol.checker import always, check, explore, sometimes
from protocol.checker.footprints import transition_of
from protocol.network import Environment, Network, NetworkError, Order, Overflow, Startup
from protocol.system import CRASHED, System, View
from protocol.topology import Link, Port, Topology

PAIR = Topology.parse("0.B-1.F")


@dataclass(frozen=True)
class Log:
    """What a module saw: the last 3 messages in order, ticks counted (capped), other events."""

    got: tuple[object, ...] = ()
    ticks: int = 0
    seen: tuple[object, ...] = ()


class Talker(Automaton[Log]):
    """At start, module-agnostic: sends ``words`` out of BACK; logs everything it receives."""

    name = "talker"

    def __init__(self, words: tuple[str, ...] = ("a", "b"), cap: int = 5) -> None:
        self.words, self.cap = words, cap

    def initial(self) -> Log:
        return Log()

    def step(self, state: Log, event: Event) -> Outcomes[Log]:
        if isinstance(event, Start):
            return stay(Log(seen=("start",)), *(Send(Port.BACK, w) for w in self.words))
        if isinstance(event, Receive):
            return stay(Log((*state.got, event.msg)[-3:], state.ticks, state.seen))
        if isinstance(event, Tick):
            return stay(Log(state.got, min(state.ticks + 1, self.cap), state.seen))
        if isinstance(event, Sense | Command):
            return stay(Log(state.got, state.ticks, (*state.seen, event)))
        return stay(state)


def receipts(system: System) -> set[tuple[object, ...]]:
    exp = explore(system)
    return {system.view(k).modules[1].got for k in exp.graph.keys if isinstance(k, bytes)}


def test_fifo_channels_keep_the_order_of_sends() -> None:
    assert receipts(System(PAIR, Talker(), ticks=False)) == {(), ("a",), ("a", "b")}


def test_unordered_channels_may_deliver_in_either_order() -> None:
    system = System(PAIR, Talker(), network=Network(order=Order.UNORDERED), ticks=False)
    assert receipts(system) == {(), ("a",), ("b",), ("a", "b"), ("b", "a")}


def test_lossy_channels_may_lose_any_message() -> None:
    system = System(PAIR, Talker(), network=Network(lossy=True), ticks=False)
    assert receipts(system) == {(), ("a",), ("b",), ("a", "b")}


def test_duplicating_channels_may_deliver_a_message_again() -> None:
    system = System(
        PAIR, Talker(("a",)), network=Network(duplicating=True, capacity=2), ticks=False
    )
    assert ("a", "a") in receipts(system)


def test_a_full_channel_is_a_violation_unless_it_drops() -> None:
    tight = System(PAIR, Talker(("a", "b", "c")), network=Network(capacity=2), ticks=False)
    assert check(tight, []).discoveries["channel capacity"].status == "violated"
    dropping = System(
        PAIR,
        Talker(("a", "b", "c")),
        network=Network(capacity=2, overflow=Overflow.DROP),
        ticks=False,
    )
    assert receipts(dropping) == {(), ("a",), ("a", "b")}


@pytest.mark.parametrize("deadline", [0, 1, 2])
def test_with_a_delivery_deadline_no_message_waits_more_than_d_ticks(deadline: int) -> None:
    # Module 1 counts ticks since the start; the first message arrives within the deadline.
    system = System(PAIR, Talker(("a",)), network=Network(deadline=deadline))

    def late(v: View) -> bool:
        return not v.modules[1].got and v.modules[1].ticks > deadline

    def last_moment(v: View) -> bool:
        return not v.modules[1].got and v.modules[1].ticks == deadline

    result = check(
        system,
        [always("on time", lambda v: not late(v)), sometimes("at the deadline", last_moment)],
    )
    assert result.discoveries["on time"].status == "holds"
    assert result.discoveries["at the deadline"].status == "witnessed"


def test_untimed_ticks_interleave_so_a_message_may_wait_any_number_of_them() -> None:
    system = System(PAIR, Talker(("a",), cap=5))
    found = check(
        system,
        [sometimes("waited 5 ticks", lambda v: not v.modules[1].got and v.modules[1].ticks == 5)],
    )
    assert found.discoveries["waited 5 ticks"].status == "witnessed"


def test_a_timed_tick_advances_every_module_at_once() -> None:
    system = System(PAIR, Talker(()), network=Network(deadline=1))
    views = [system.view(k) for k in explore(system).graph.keys]
    assert {(v.modules[0].ticks, v.modules[1].ticks) for v in views} == {(t, t) for t in range(6)}


def test_a_message_sent_before_a_link_is_attached_is_lost_and_one_after_arrives() -> None:
    apart = Topology.parse("n=2")
    link = Link.parse("0.B-1.F")
    system = System(
        apart, Talker(("a",)), environment=Environment(attach=(link,), changes=1), ticks=False
    )
    assert receipts(system) == {()}  # the start message went nowhere
    assert any(v.topology.links == (link,) for v in map(system.view, explore(system).graph.keys))


def test_detaching_a_link_loses_what_is_in_flight_on_it() -> None:
    link = Link.parse("0.B-1.F")
    system = System(
        PAIR, Talker(("a", "b")), environment=Environment(detach=(link,), changes=1), ticks=False
    )
    got = receipts(system)
    assert () in got and ("a",) in got and ("a", "b") in got
    quiet = [
        system.view(k) for k in explore(system).graph.keys if not system.view(k).topology.links
    ]
    assert (
        quiet
        and all(not v.in_flight() for v in quiet)
        and all(v.settled_environment for v in quiet)
    )


def test_a_crashed_module_loses_its_state_and_messages_to_it_and_may_restart() -> None:
    env = Environment(crash=(1,), crashes=1)
    system = System(PAIR, Talker(("a",)), environment=env, ticks=False)
    views = [system.view(k) for k in explore(system).graph.keys]
    assert any(v.modules[1] is CRASHED for v in views)
    restarted = [v for v in views if v.running(1) and v.budgets[1] == 0]
    assert restarted and all(v.modules[1].seen == ("start",) for v in restarted)


def test_sensor_readings_and_broadcast_commands_reach_the_protocol() -> None:
    env = Environment(readings=("flat",), senses=1, commands=("TURN",), command_budget=1)
    system = System(PAIR, Talker(()), environment=env, ticks=False)
    views = [system.view(k) for k in explore(system).graph.keys]
    assert any(Sense("flat") in v.modules[0].seen for v in views)
    assert any(all(Command("TURN") in v.modules[m].seen for m in (0, 1)) for v in views)


def test_with_interleaved_startup_a_message_starts_the_module_it_reaches() -> None:
    system = System(PAIR, Talker(("a",)), startup=Startup.INTERLEAVED, ticks=False)
    views = [system.view(k) for k in explore(system).graph.keys]
    woken = [v for v in views if v.running(1) and v.modules[1].got == ("a",)]
    assert woken and all(v.modules[1].seen == ("start",) for v in woken)


def test_a_link_present_at_the_start_can_be_detached_and_attached_again() -> None:
    link = Link.parse("0.B-1.F")
    env = Environment(attach=(link,), detach=(link,), changes=2)
    system = System(PAIR, Talker(()), environment=env, ticks=False)
    exp = explore(system)
    kinds = {a.kind for k in exp.graph.keys for a, _ in system.successors(k)}
    assert kinds == {"attach", "detach"} and len(exp.graph) == 3  # on, off, on again


def test_bad_environments_are_refused_with_the_offending_link() -> None:
    with pytest.raises(NetworkError, match="neither present nor attachable"):
        System(PAIR, Talker(), environment=Environment(detach=(Link.parse("0.F-1.B"),), changes=1))
    with pytest.raises(NetworkError, match="capacity"):
        Network(duplicating=True)


# -- automata: weighted outcomes, errors, stacks ---------------------------------------------------
class Bad(Automaton[int]):
    def initial(self) -> int:
        return 0

    def step(self, state: int, event: Event) -> Outcomes[int]:
        return (Outcome(Fraction(1, 3), 1, ()), Outcome(Fraction(1, 3), 2, ()))


def test_probabilities_that_do_not_sum_to_one_are_refused() -> None:
    with pytest.raises(AutomatonError, match="summing to 2/3"):
        explore(System(PAIR, Bad()))


class Dice(Automaton[int]):
    name = "dice"

    def initial(self) -> int:
        return 0

    def step(self, state: int, event: Event) -> Outcomes[int]:
        if isinstance(event, Tick):
            return uniform([(1, ()), (2, ())])
        return stay(state)

    def publish(self, state: int) -> int:
        return state


class Echo(Automaton[tuple[int, ...]]):
    """Remembers every value the dice layer publishes; greets its neighbour at start."""

    name = "echo"

    def initial(self) -> tuple[int, ...]:
        return ()

    def step(self, state: tuple[int, ...], event: Event) -> Outcomes[tuple[int, ...]]:
        if isinstance(event, Update) and event.layer == "dice":
            return stay((*state, int(event.value)), Note("heard", event.value))  # type: ignore[call-overload]
        if isinstance(event, Start):
            return stay(state, Send(Port.BACK, "hello"))
        return stay(state)


def test_a_stack_passes_published_values_up_and_multiplies_probabilities() -> None:
    stack = Stack([Dice(), Echo()])
    outcomes = stack.step(stack.initial(), Tick())
    assert sorted((o.state, o.probability) for o in outcomes) == [
        ((1, (1,)), Fraction(1, 2)),
        ((2, (2,)), Fraction(1, 2)),
    ]
    assert all(Note("heard", o.state[0]) in o.effects for o in outcomes)


def test_a_stack_tags_each_layers_messages_and_routes_them_back() -> None:
    stack = Stack([Dice(), Echo()])
    (start,) = stack.step(stack.initial(), Start())
    (send,) = [e for e in start.effects if isinstance(e, Send)]
    assert getattr(send.msg, "layer", None) == "echo"
    (got,) = stack.step(start.state, Receive(Port.FRONT, send.msg))
    assert got.state == start.state  # echo ignores a greeting; dice never saw it


def test_timed_dice_on_two_modules_branch_into_four_equally_likely_outcomes() -> None:
    system = System(PAIR, Dice(), network=Network(deadline=0))
    (first,) = system.initial()
    (tick,) = [b for a, b in system.successors(first[1]) if a.kind == "tick"]
    assert sorted(p for p, _ in tick) == [Fraction(1, 4)] * 4


def test_actions_with_independent_footprints_commute() -> None:
    # Four modules in a ring, each starting with a message in flight to its BACK neighbour.
    system = System(Topology.parse("0.B-1.F 1.B-2.F 2.B-3.F 3.B-0.F"), Talker(("a",)), ticks=False)
    (start,) = system.initial()
    key = start[1]
    actions = dict(system.successors(key))
    footprints = system.por_vocabulary().footprints
    checked = 0
    for a, branches_a in actions.items():
        for b in actions:
            fa, fb = footprints[transition_of(a)], footprints[transition_of(b)]
            if a == b or fa.dependent(fb):
                continue
            after_a = branches_a[0][1]
            after_b = dict(system.successors(key))[b][0][1]
            ab = dict(system.successors(after_a))[b][0][1]
            ba = dict(system.successors(after_b))[a][0][1]
            assert ab == ba
            checked += 1
    assert checked == 12  # every ordered pair of the four deliveries
