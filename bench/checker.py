"""Checker benchmark (issue 3): unique states per second and bytes per stored state on a
reference model of a quarter of a million states, against a hand-written minimal BFS over the
same model in the same run; and the symmetry reduction factor on rings of 4 to 8 modules.

The two state stores (issue 15, `protocol.checker.store`) are measured side by side in the
same run, both on the Python core (the numpy core, `bench.core`, takes the flat store only):
states/s (wall clock and CPU time of the exploration, each in a fresh process; the medians
of `PAIRS` interleaved rounds, and the ratio flat/object within each round: its median, min
and max), bytes per state as the store accounts them (``sys.getsizeof`` of its
structures), as tracemalloc sees the exploration's peak (everything allocated during it, the
system's memo tables included), and as resident memory grows in a fresh process running one
exploration.

The reference model: a ring of 5 modules, each flipping a bit on every tick and sending it out
of BACK (a capacity-1 channel that drops on full), storing the last bit it received. Every
module's tick is always enabled, so the branching is high: 12^5 = 248,832 states.
"""

from __future__ import annotations

import subprocess
import sys
import time
import tracemalloc
from collections import deque
from collections.abc import Iterator
from statistics import median

from protocol.automaton import Automaton, Event, Outcomes, Receive, Send, Tick, stay
from protocol.checker import Property, always, bfs, check, explore
from protocol.checker.store import STORES
from protocol.network import Network, Overflow
from protocol.system import System
from protocol.topology import Port
from specs.toys import ring

__all__ = ["Flip", "hand_bfs", "main"]

N = 5


class Flip(Automaton[tuple[int, int]]):
    """(bit, last bit received): a tick flips the bit and sends its old value out of BACK."""

    name = "flip"

    def initial(self) -> tuple[int, int]:
        return (0, 0)

    def step(self, state: tuple[int, int], event: Event) -> Outcomes[tuple[int, int]]:
        bit, last = state
        if isinstance(event, Tick):
            return stay((1 - bit, last), Send(Port.BACK, bit))
        if isinstance(event, Receive) and isinstance(event.msg, int):
            return stay((bit, event.msg))
        return stay(state)


def _hand_successors(
    n: int, mods: tuple[tuple[int, int], ...], chans: tuple[int | None, ...]
) -> Iterator[tuple[tuple[tuple[int, int], ...], tuple[int | None, ...]]]:
    for i in range(n):
        bit, last = mods[i]
        new_chans = chans if chans[i] is not None else (*chans[:i], bit, *chans[i + 1 :])
        yield (*mods[:i], (1 - bit, last), *mods[i + 1 :]), new_chans
    for i in range(n):
        msg = chans[i]
        if msg is not None:
            j = (i + 1) % n
            bit, _ = mods[j]
            yield (*mods[:j], (bit, msg), *mods[j + 1 :]), (*chans[:i], None, *chans[i + 1 :])


def hand_bfs(n: int) -> int:
    """The same model by hand: a set of tuples and a queue, nothing else."""
    start: tuple[tuple[tuple[int, int], ...], tuple[int | None, ...]] = (((0, 0),) * n, (None,) * n)
    seen = {start}
    queue = deque([start])
    while queue:
        mods, chans = queue.popleft()
        for nxt in _hand_successors(n, mods, chans):
            if nxt not in seen:
                seen.add(nxt)
                queue.append(nxt)
    return len(seen)


def _system(n: int = N) -> System:
    return System(ring(n), Flip(), network=Network(capacity=1, overflow=Overflow.DROP))


def _property() -> Property:
    return always("bits are bits", lambda v: all(s[0] in (0, 1) for s in v.modules))


def _timed(store: str) -> tuple[int, int, float, float, int]:
    """States, transitions, wall and CPU seconds, stored bytes of one exploration."""
    system, prop = _system(), _property()
    wall, cpu = time.perf_counter(), time.process_time()
    exp = explore(system, [prop], store=store, core="python")  # the cores: bench.core
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    return len(exp.graph), exp.transitions, wall, cpu, exp.graph.stored_bytes()


_TIMED = """
import sys
from bench.checker import _timed
print(*_timed(sys.argv[1]))
"""


def _timed_fresh(store: str) -> tuple[int, int, float, float, int]:
    """`_timed` in a fresh process: in one process the figure depends on what ran before (the
    flat store measured about 5% slower right after the hand BFS had freed its quarter of a
    million tuples, a little faster before it; the object store moved less)."""
    out = subprocess.run(
        [sys.executable, "-c", _TIMED, store], capture_output=True, text=True, check=True
    )
    states, transitions, wall, cpu, size = out.stdout.split()
    return int(states), int(transitions), float(wall), float(cpu), int(size)


def _traced(store: str) -> float:
    """Peak bytes tracemalloc sees during one exploration, per state."""
    system, prop = _system(), _property()
    tracemalloc.start()
    try:
        exp = explore(system, [prop], store=store, core="python")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak / len(exp.graph)


_RSS = """
import sys
from pathlib import Path
from bench.checker import _property, _system
from protocol.checker import explore
def kb(field):  # VmRSS: now; VmHWM: the peak of this process (ru_maxrss survives exec)
    lines = Path("/proc/self/status").read_text().splitlines()
    return int(next(x for x in lines if x.startswith(field)).split()[1])
system, prop = _system(), _property()
before = kb("VmRSS")
exp = explore(system, [prop], store=sys.argv[1], core="python")
print((kb("VmHWM") - before) * 1024 / len(exp.graph))
"""


def _resident(store: str) -> float:
    """Growth of peak resident memory over one exploration in a fresh process, per state
    (Linux: read from /proc)."""
    out = subprocess.run(
        [sys.executable, "-c", _RSS, store], capture_output=True, text=True, check=True
    )
    return float(out.stdout.split()[-1])


PAIRS = 3
"""Interleaved rounds of the store comparison: each round times both stores, one after the
other, so a ratio is taken within a round (the machine's speed drifts between rounds)."""


def _spread(values: list[float]) -> str:
    """Median, then min and max, of some ratios."""
    return f"{median(values):.2f}x ({min(values):.2f}-{max(values):.2f} over {len(values)} rounds)"


def _reference() -> None:
    runs: dict[str, list[tuple[float, float]]] = {store: [] for store in STORES}  # wall, CPU
    stored: dict[str, float] = {}
    hands: list[float] = []
    for _ in range(PAIRS):
        start = time.perf_counter()
        hand = hand_bfs(N)
        hands.append(hand / (time.perf_counter() - start))
        for store in STORES:
            states, transitions, wall, cpu, size = _timed_fresh(store)
            assert states == hand == 12**N, (states, hand)
            runs[store].append((states / wall, states / cpu))
            stored[store] = size / states
    system = _system()
    result = check(system, [_property()])
    assert result.states == 12**N
    print(f"reference model: {states:,} states, {transitions:,} transitions")
    traced = {store: _traced(store) for store in runs}
    resident = {store: _resident(store) for store in runs}
    rates = {store: (median(w for w, _ in r), median(c for _, c in r)) for store, r in runs.items()}
    for store, (wall, cpu) in rates.items():
        print(
            f"store {store:6}: {wall:,.0f} unique states/s ({cpu:,.0f} per CPU second; "
            f"medians of {PAIRS}), {stored[store]:.0f} bytes per stored state; tracemalloc "
            f"peak {traced[store]:.0f} B/state, RSS growth {resident[store]:.0f} B/state"
        )
    pairs = list(zip(runs["flat"], runs["object"], strict=True))
    print(
        f"ratio flat/object: states per CPU second {_spread([f[1] / o[1] for f, o in pairs])}, "
        f"wall {_spread([f[0] / o[0] for f, o in pairs])}; bytes per state "
        f"{stored['flat'] / stored['object']:.2f}x (aims: states/s not lower, <= 60 B/state)"
    )
    base = median(hands)
    ours = rates[bfs.STORE][0]
    print(f"checker (default store, {bfs.STORE}): {ours:,.0f} unique states/s")
    print(f"hand BFS: {base:,.0f} unique states/s (a set of tuples and a deque)")
    print(f"ratio hand/checker: {base / ours:.2f}x (aim: within 2x)")
    print(f"checker peak RSS {result.peak_rss_mb:.0f} MB")


def _symmetry() -> None:
    from tests.quality.test_symmetry import table_ring

    tick, recv = [(1, True), (2, False), (0, True)], [2, 0, 1]
    for n in range(4, 9):
        system = table_ring(n, tick, recv)
        prop = always("any", lambda v: True)
        reduced = check(system, [prop], symmetry=True)
        plain = check(system, [prop])
        factor = plain.states / reduced.states
        sizes = f"{plain.states:,} -> {reduced.states:,} states"
        times = f"{plain.seconds:.1f} s -> {reduced.seconds:.1f} s"
        print(
            f"symmetry ring {n}: {sizes}, factor {factor:.2f} "
            f"(group order {reduced.symmetry_order}); time {times}"
        )


def main() -> None:
    _reference()
    _symmetry()
