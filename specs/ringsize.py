"""Itai–Rodeh ring size on the module ring: models, properties, exact error, timing, composition.

Three models, all of `specs.toys.ring` modules:

- `ringsize_system`: the algorithm alone (untimed, no clocks). Every run ends quiet; the
  exact probability that the final estimate is wrong is `ringsize_error`. On FIFO links the
  deliveries commute (each module has one incoming channel), so every scheduler gives the
  same number; on unordered links the minimum and maximum are both reported.
- `quiet_system`: with the quiet-period decision (`protocol.ringsize.RingSize` ``quiet=Q``)
  over discrete time with delivery deadline D. "A decided size is final" holds only for a
  long enough Q: `shortest_safe_quiet` finds the threshold.
- `composed_system`: ring size with the quiet period, then election with the learned size
  (`protocol.election.Election` ``size=None``), one `protocol.automaton.Stack` per module.
  A wrong size propagates; `composed_error` is the probability the pair ends with anything
  but one leader and every other module passive.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, NamedTuple

from protocol.automaton import Stack, Tagged
from protocol.checker import Bounds, Symmetry, check, explore
from protocol.checker.bfs import Exploration
from protocol.checker.markov import Chain, chain_of, probability
from protocol.checker.model import Action
from protocol.checker.properties import Property, always, eventually, sometimes
from protocol.checker.reduce import Abstracted, Abstraction, Scheduled
from protocol.checker.rewards import reward_bounded
from protocol.config import option
from protocol.election import Election, ElectionMsg, ElectionState, Rounds, Status
from protocol.network import Network, Order, Startup
from protocol.ringsize import RingSize, SizeMsg, SizeState
from protocol.system import System, View
from specs.config import ModelConfig, network_of
from specs.registry import Built, ModelSpec, SpecError, register
from specs.toys import ring

__all__ = [
    "ComposedError",
    "ErrorProbability",
    "composed_error",
    "composed_properties",
    "composed_system",
    "quiet_properties",
    "quiet_system",
    "ringsize_chain",
    "ringsize_error",
    "ringsize_properties",
    "ringsize_system",
    "shortest_safe_quiet",
    "wrong_final_estimate",
]


def _sizes(view: View) -> list[SizeState]:
    out = []
    for s in view.modules:
        state = s if isinstance(s, SizeState) else s[0] if isinstance(s, tuple) and s else s
        if isinstance(state, SizeState):
            out.append(state)
    return out


def _size_messages(view: View) -> list[SizeMsg]:
    out = []
    for _, _, m in view.in_flight():
        msg = getattr(m, "msg", m)  # a Stack tags messages with the layer
        if isinstance(msg, SizeMsg):
            out.append(msg)
    return out


def _bounded(n: int) -> Any:
    def holds(view: View) -> bool:
        return all(s.est <= n for s in _sizes(view)) and all(
            m.hop_count <= m.est <= n for m in _size_messages(view)
        )

    return holds


def _agree_when_quiet(view: View) -> bool:
    sizes = _sizes(view)
    if _size_messages(view) or len(sizes) < view.system.n:
        return True  # messages in flight, or a module still to start: not quiet yet
    return len({s.est for s in sizes}) == 1


def _final_estimate(view: View) -> int:
    return max((s.est for s in _sizes(view)), default=0)


def wrong_final_estimate(n: int) -> Callable[[View], bool]:
    """The run has ended wrong: every module started, no size message in flight, and the
    (common) estimate below ``n``."""

    def holds(view: View) -> bool:
        started = len(_sizes(view)) == view.system.n
        return started and not _size_messages(view) and _final_estimate(view) < n

    return holds


def ringsize_properties(n: int) -> list[Property]:
    """Invariants and non-vacuity of the ring-size algorithm on a ring of ``n``."""
    return [
        always("hops <= est <= N", _bounded(n), "for every module and every message"),
        always(
            "estimates agree when the ring is quiet",
            _agree_when_quiet,
            "no size message in flight: every module has the same estimate",
        ),
        eventually(
            "ends quiet",
            lambda v: not _size_messages(v),
            "message-terminating: under weak fairness every run goes quiet",
        ),
        sometimes("the estimate reaches N", lambda v: _final_estimate(v) == n),
        sometimes(
            "a wrong final estimate",
            wrong_final_estimate(n),
            "Monte Carlo: modules est apart drew the same ids (needs ids small enough)",
        ),
    ]


def ringsize_system(
    n: int, ids: int, *, order: Order = Order.FIFO, startup: Startup = Startup.TOGETHER
) -> System:
    """The ring-size algorithm alone on a ring of ``n``, ids ``1..ids``, untimed (large rings:
    start ``INTERLEAVED``, as the initial distribution has ``ids ** n`` branches otherwise)."""
    _check_sizes(n, ids)
    return System(
        ring(n),
        RingSize(ids=ids),
        network=Network(order=order),
        ticks=False,
        startup=startup,
        wide=n > 5 or ids > 16,
    )


def _check_sizes(n: int, ids: int) -> None:
    if n < 2:
        raise SpecError(f"a ring needs at least 2 modules, got {n}")
    if ids < 1:
        raise SpecError(f"`ids` must be at least 1, got {ids}")


@dataclass(frozen=True)
class ErrorProbability:
    """P(the final estimate is wrong), minimum and maximum over schedulers, and model size."""

    modules: int
    ids: int
    low: Fraction
    high: Fraction
    states: int
    seconds: float


def ringsize_error(
    n: int,
    ids: int,
    *,
    order: Order = Order.FIFO,
    one_scheduler: bool | None = None,
    max_states: int | None = None,
) -> ErrorProbability:
    """The exact probability that the ring-size algorithm ends with a wrong estimate."""
    chain, exp, one = ringsize_chain(
        n, ids, order=order, one_scheduler=one_scheduler, max_states=max_states
    )
    wrong = chain.states_where(wrong_final_estimate(n))
    # Estimates and hop counts only grow: the graph is acyclic, and P(reach) is one backward
    # pass (reward-bounded reachability with no reward at all).
    (low,) = reward_bounded(chain, wrong, _free, 0, objective="min")
    (high,) = (low,) if one else reward_bounded(chain, wrong, _free, 0, objective="max")
    return ErrorProbability(n, ids, low, high, len(exp.graph), exp.seconds)


def ringsize_chain(
    n: int,
    ids: int,
    *,
    order: Order = Order.FIFO,
    one_scheduler: bool | None = None,
    max_states: int | None = None,
) -> tuple[Chain, Exploration, bool]:
    """The explored ring size under rotations, one scheduler's chain on FIFO links (every
    scheduler gives the same error there) or the MDP; and whether it is one scheduler's."""
    system = ringsize_system(n, ids, order=order)
    one = order is Order.FIFO if one_scheduler is None else one_scheduler
    exp = explore(
        Scheduled(system) if one else system,
        symmetry=Symmetry(system),
        edges=False,
        bounds=Bounds(max_states=max_states),
    )
    return chain_of(exp), exp, one


def _free(view: View, action: Action) -> int:
    return 0


# -- the quiet period -----------------------------------------------------------------------------
def _decision_final(view: View) -> bool:
    return all(s.decided is None or s.decided == s.est for s in _sizes(view))


def quiet_properties(n: int) -> list[Property]:
    """The ring-size properties plus those of the quiet-period decision."""
    return [
        *ringsize_properties(n)[:2],
        always(
            "a decided size is final",
            _decision_final,
            "no module's estimate changes after it decided (the timing assumption holds)",
        ),
        eventually(
            "every module decides",
            lambda v: all(s.decided is not None for s in _sizes(v)),
            "time passes (the global tick is weakly fair), so the quiet period ends",
        ),
    ]


def quiet_system(n: int, ids: int, *, quiet: int, deadline: int) -> System:
    """Ring size with the quiet-period decision, over discrete time with deadline D."""
    _check_sizes(n, ids)
    return System(ring(n), RingSize(ids=ids, quiet=quiet), network=Network(deadline=deadline))


def shortest_safe_quiet(n: int, ids: int, *, deadline: int, limit: int = 30) -> tuple[int, int]:
    """The smallest quiet period for which "a decided size is final" holds, and the length of
    the shortest counterexample one tick shorter (0 when even 1 tick is safe)."""
    shortest = 0
    for quiet in range(1, limit + 1):
        result = check(
            quiet_system(n, ids, quiet=quiet, deadline=deadline),
            [quiet_properties(n)[2]],
            symmetry=True,
        )
        found = result.discoveries["a decided size is final"]
        if found.status == "holds":
            return quiet, shortest
        assert found.trace is not None
        shortest = len(found.trace)
    raise SpecError(f"no quiet period up to {limit} ticks is safe")


# -- composition: size first, then election with the learned size ------------------------------
def _elections(view: View) -> list[ElectionState]:
    return [s[1] for s in view.modules if isinstance(s, tuple) and isinstance(s[1], ElectionState)]


def _settled(view: View) -> bool:
    statuses = [e.status for e in _elections(view)]
    return (
        statuses.count(Status.LEADER) == 1 and statuses.count(Status.PASSIVE) == view.system.n - 1
    )


def composed_properties(n: int) -> list[Property]:
    """What the composition must achieve (fails with the probability of a wrong size)."""
    return [
        always(
            "at most one leader",
            lambda v: sum(e.is_leader for e in _elections(v)) <= 1,
            "fails when the learned size is wrong",
        ),
        always("a decided size is final", _decision_final),
        sometimes("a leader is elected on the learned size", _settled),
    ]


def composed_system(n: int, ids: int, *, quiet: int, deadline: int) -> System:
    """Each module: `RingSize` (quiet period) below `Election` learning the size from it.

    The links are FIFO, so the election is the finite-state variant without round numbers.
    With a wrong (smaller) learned size a message can circle the ring for ever; hop counts
    above ``N + 1`` are clamped, which is exact since no learned size exceeds ``N``.
    """
    _check_sizes(n, ids)
    election = Election(size=None, rounds=Rounds.NONE, size_layer="ringsize")
    stack = Stack([RingSize(ids=ids, quiet=quiet), election])
    return Abstracted(
        ring(n),
        stack,
        network=Network(deadline=deadline),
        wide=True,
        abstraction=_clamp_election_hops(n + 1),
    )


def _clamp_election_hops(cap: int) -> Abstraction:
    """Clamp the hop counts of election messages in flight at ``cap``."""
    memo: dict[int, int] = {}

    def channel(system: System, cid: int) -> int:
        found = memo.get(cid)
        if found is None:
            entries = []
            for mid, age in system.contents.values[cid]:  # timed: (message, age) pairs
                tagged = system.messages.values[mid]
                msg = tagged.msg
                if isinstance(msg, ElectionMsg) and msg.hop_count > cap:
                    clamped = Tagged(tagged.layer, msg._replace(hop_count=cap))
                    entries.append((system.messages.id(clamped), age))
                else:
                    entries.append((mid, age))
            found = memo[cid] = system.contents.id(tuple(entries))
        return found

    def abstract(system: System, vec: list[int]) -> list[int]:
        n, end = system.n, system.n + system.channels
        return vec[:n] + [channel(system, c) if c else 0 for c in vec[n:end]] + vec[end:]

    return abstract


class ComposedError(NamedTuple):
    """P(the composition does not end with one leader and every other module passive), min
    and max over schedulers, and the number of states explored."""

    low: Fraction | float
    high: Fraction | float
    states: int


def composed_error(
    n: int, ids: int, *, quiet: int, deadline: int, bounds: Bounds | None = None
) -> ComposedError:
    """P(the pair does not end with one leader and every other module passive): min, max over
    schedulers (the scheduler chooses delivery delays), and the number of states."""
    system = composed_system(n, ids, quiet=quiet, deadline=deadline)
    exp = explore(system, symmetry=Symmetry(system), edges=False, bounds=bounds or Bounds())
    chain = chain_of(exp)
    good = chain.states_where(_settled)
    low, high = 1 - _reach(chain, good, "max"), 1 - _reach(chain, good, "min")
    return ComposedError(low, high, len(exp.graph))


def _reach(chain: Chain, target: frozenset[int], objective: str) -> Fraction | float:
    return probability(chain, target, objective="max" if objective == "max" else "min")


# -- registration -------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class RingSizeConfig(ModelConfig):
    """``rolltrack check ringsize``: Itai-Rodeh ring size on a ring of ``modules``."""

    ids: int = option(2, "ids drawn from 1..R", metavar="R")
    quiet: int | None = option(None, "decide after Q quiet ticks (needs --delay D)", metavar="Q")


def _build(args: RingSizeConfig) -> Built:
    net = network_of(args, Network())
    n = args.n
    if args.topology:
        raise SpecError("ring size runs on a ring of `modules` N; it takes no `topology`")
    if args.quiet is None:
        if net.timed or net.lossy or net.duplicating or net.capacity is not None:
            raise SpecError("ring size without `quiet` takes `network` fifo or unordered only")
        system = ringsize_system(n, args.ids, order=net.order)
        return Built(system, ringsize_properties(n), f"Itai-Rodeh ring size, N={n}, R={args.ids}")
    if net.deadline is None:
        raise SpecError("`quiet` Q needs discrete time: give `delay` D")
    system = quiet_system(n, args.ids, quiet=args.quiet, deadline=net.deadline)
    return Built(
        system,
        quiet_properties(n),
        f"ring size, N={n}, R={args.ids}, decide after {args.quiet} quiet ticks, "
        f"delivery within {net.deadline}",
    )


register(
    ModelSpec(
        "ringsize",
        "Itai-Rodeh ring size on the module ring (Monte Carlo, message-terminating)",
        _build,
        RingSizeConfig,
        draws=lambda c: (c.n, c.ids),
        default_modules=3,
        min_modules=2,
        max_modules=6,
        too_big="states grow ~30x a module: 6 modules are ~20 million",
    )
)
