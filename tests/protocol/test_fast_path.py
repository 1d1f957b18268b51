"""The safety fast path (`System.next_keys`) lists exactly the keys `successors` lists.

Explored without it and with it, every model gives the same states, transitions and
verdicts (the pinned counts of the other tests run through it); here, state by state, the
keys agree with `successors` on plain, abstracted, timed, interleaved, lossy and changing
models, and a one-scheduler wrapper never borrows its model's unrestricted keys.
"""

from __future__ import annotations

import pytest

from protocol.checker import explore
from protocol.checker.model import OVERFLOW
from protocol.checker.properties import Property
from protocol.checker.reduce import Abstracted, Scheduled
from protocol.system import System
from tests.quality.test_partial_order import build

MODELS = [
    "election -n 3",
    "election -n 3 --variant no-rounds-non-fifo",
    "token-ring -n 3 --variant duplicating",
    "mutex",
    "coins -n 3",
    "loop -n 3",
    "ringsize -n 3",
    "ac -n 3",
    "election -n 3 --network unordered",
]


def _lossy_token_ring() -> tuple[System, list[Property]]:
    """A token ring on lossy links of capacity 2 (built directly: the registered token ring
    fixes its own links, and refuses --network since issue 16; before, the flag was dropped
    silently and this case ran on reliable links)."""
    from protocol.network import Network, Overflow
    from specs.toys import TokenPasser, ring

    n = 3
    net = Network(lossy=True, capacity=2, overflow=Overflow.DROP)
    system = System(ring(n), TokenPasser(), network=net, initial=[(True,) + (False,) * (n - 1)])
    return system, []


def _keys(system: System, key: object) -> list[object]:
    return [k for _, branches in system.successors(key) for _, k in branches]


@pytest.mark.parametrize("argv", [*MODELS, "lossy token ring"])
def test_next_keys_are_the_keys_of_successors(argv: str) -> None:
    system, props = _lossy_token_ring() if argv == "lossy token ring" else build(argv)
    exp = explore(system, props)
    fast = 0
    for key in exp.graph.keys:
        if key == OVERFLOW:
            continue
        found = system.next_keys(key)
        if found is not None:
            fast += 1
            assert found == _keys(system, key)
    # A subclass with its own successors (the loop's oracle) takes the full path.
    offered = system.has_plain_successors() or type(system).successors is Abstracted.successors
    assert fast == (len([k for k in exp.graph.keys if k != OVERFLOW]) if offered else 0)


def test_the_fast_path_gives_the_counts_of_the_full_path() -> None:
    system, props = build("election -n 4")
    fast = explore(system, props)
    slow = explore(system, props, edges=True)  # edges kept: the full path
    assert (len(fast.graph), fast.transitions) == (len(slow.graph), slow.transitions)
    assert {k: d.status for k, d in fast.discoveries.items()} == {
        k: d.status for k, d in slow.discoveries.items()
    }


def test_a_one_scheduler_wrapper_does_not_take_the_fast_path() -> None:
    system, props = build("election -n 3")
    one = explore(Scheduled(system), props)
    assert len(one.graph) < len(explore(system, props).graph)


@pytest.mark.parametrize("argv", MODELS)
def test_actions_and_next_list_what_successors_lists(argv: str) -> None:
    system, props = build(argv)
    for key in explore(system, props).graph.keys:
        if key != OVERFLOW:
            split = [(a, system.next(key, a)) for a in system.actions(key)]
            assert split == list(system.successors(key))


@pytest.mark.parametrize("broadcast", [True, False])
def test_the_environment_and_interleaved_starts_agree_too(broadcast: bool) -> None:
    from tests.quality.test_partial_order import environment_system

    system = environment_system(broadcast)
    keys = explore(system).graph.keys
    assert len(keys) > 20
    for key in keys:
        if key != OVERFLOW:
            split = [(a, system.next(key, a)) for a in system.actions(key)]
            assert split == list(system.successors(key))
            assert system.next_keys(key) == _keys(system, key)
