"""Hop-counted recovery (section 4): the model, its properties, and ``rolltrack check recovery``.

The model is a ring of ``n`` modules, lying flat (the world's pose is fallen from the start),
each running `recovery_program`: the recovery layer (`protocol.recovery.Recovery`) between
oracles for the leader and the size (`specs.world`: election and ring size are verified on
their own) and a stand-in for the mode layer that asks for recovery at once. The leader is
module 0 (by the ring's rotations, the same as any module); ``leaders`` and ``believed``
break the inputs on purpose (two leaders, a wrong N). Faults come from the network (lossy,
duplicating) and the environment (a crash and restart, the loop opening).

Properties (`recovery_properties`):

- *each module runs its own row* (always): a module's hop count is its distance from the
  leader, so the row it looks up is its own;
- *steps in order* (always): no module performs a step more than one after the last it
  performed, or one older than it;
- *no step again with other angles* (always): a module never performs a step it performed
  already with another hop count;
- *no row outside the table* (always): no module looks up a (step, hop) the table lacks;
- *skew at most one step* (always): no module is ever more than one step ahead of another
  -- what the physical loop needs: each step's pose is a closed loop, and moving to step
  k + 1 while another module has not reached step k bends the loop through poses no table
  row describes (`docs/findings.md`);
- *one termination, by the leader* (always) and *terminates after every module performed
  the last step* (always);
- *ends only after every module performed the last step* (always): a module leaves recovery
  only when the whole loop is done;
- *the leader terminates* (eventually) and *every module knows recovery ended* (stabilises);
- *the last step is performed* (sometimes: not vacuous).

Examples
--------
>>> from protocol.plan import Plan
>>> from protocol.recovery import Advance, Recovery
>>> from protocol.checker import check
>>> r = Recovery(Plan.toy(modules=3, steps=2), advance=Advance.RETURN)
>>> result = check(recovery_system(3, r, delay=1), recovery_properties(r.last))
>>> result.ok, result.states
(False, 14)
>>> [d.name for d in result.violations]
['ends only after every module performed the last step']
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import Any

from protocol.automaton import Automaton, Event, Outcomes, Stack, Start, stay
from protocol.checker.properties import Property, always, eventually, sometimes, stabilises
from protocol.config import option
from protocol.controller import LEADER_ORACLE, SIZE_ORACLE
from protocol.election import Status
from protocol.layers import Given
from protocol.network import Environment, Network, Overflow
from protocol.orientation import Orientation
from protocol.plan import Plan
from protocol.recovery import REQUEST, Advance, Fault, Recovery, RecoveryState
from protocol.system import View
from protocol.topology import Topology
from specs.config import ModelConfig, network_of
from specs.registry import Built, ModelSpec, SpecError, register
from specs.toys import ring
from specs.views import layers
from specs.world import Oracle, World, WorldSystem

__all__ = [
    "FAULTS",
    "READINGS",
    "Requester",
    "recovery_automaton",
    "recovery_program",
    "recovery_properties",
    "recovery_system",
    "steps_of",
]

FAULTS = ("loss", "dup", "restart", "restart-leader", "open")
"""The faults ``--faults`` can inject (one of each at most)."""

READINGS = ("paper", "fixed", "resilient")
"""The readings of recovery: the paper's, every fix, and the fault-tolerant program's."""


class Requester(Automaton[bool]):
    """A stand-in for the mode layer: it asks for recovery from power-up on."""

    name = "modes"

    def initial(self) -> bool:
        return False

    def publish(self, state: bool) -> Hashable:
        return REQUEST if state else None

    def describe(self, state: bool) -> str:
        return "asks for recovery" if state else "off"

    def step(self, state: bool, event: Event) -> Outcomes[bool]:
        return stay(True) if isinstance(event, Start) else stay(state)


def recovery_program(recovery: Recovery) -> Stack:
    """Recovery between oracle-given leader and size and a requester, as one module runs it."""
    return Stack(
        [
            Given("election", source=LEADER_ORACLE),
            Given("ringsize", source=SIZE_ORACLE),
            recovery,
            Requester(),
        ],
        feedback=[("modes", "recovery")],
    )


def recovery_automaton(
    modules: int,
    *,
    steps: int = 3,
    reading: str = "paper",
    advance: Advance = Advance.TIMER,
    period: int = 1,
    settle: int = 0,
    retransmit: int | None = None,
) -> Recovery:
    """The paper's recovery (``reading="paper"``), with every fix (``"fixed"``), or the
    fault-tolerant program's (``"resilient"``: every fix, and the progress kept across a
    reboot, `protocol.recovery.Recovery` ``persist``), on a toy table of ``steps`` steps;
    the fixed readings retransmit only given ``retransmit``."""
    if reading not in READINGS:
        raise SpecError(f"reading must be one of {', '.join(READINGS)}, got {reading!r}")
    fixed = reading != "paper"
    if fixed and advance is Advance.TIMER:
        raise SpecError("the fixed recovery advances on returns: use `advance` return|settle")
    return Recovery(
        Plan.toy(modules=modules, steps=steps),
        advance=advance,
        period=period,
        settle=settle,
        sequence=fixed,
        retransmit=retransmit if fixed else None,
        announce=fixed,
        check_size=fixed,
        hold=fixed,
        persist=reading == "resilient",
    )


def _constant(layer: str, value: Hashable) -> Oracle:
    return Oracle(layer, lambda topology, module: value)  # the same for every module


def _leaders(leaders: Sequence[int]) -> Oracle:
    chosen = frozenset(leaders)

    def value(topology: Topology, module: int) -> Hashable:
        return Status.LEADER if module in chosen else Status.PASSIVE

    return Oracle(LEADER_ORACLE, value, anonymous=False)


def recovery_system(
    n: int,
    recovery: Recovery,
    *,
    delay: int | None,
    believed: int | None = None,
    leaders: Sequence[int] = (0,),
    faults: Sequence[str] = (),
    capacity: int | None = None,
    wrap: Callable[[Stack], Automaton[Any]] | None = None,
) -> WorldSystem:
    """``n`` modules lying flat, each running `recovery_program` (see the module docstring).

    ``delay`` is the delivery deadline (None: untimed). ``believed`` is the N every module is
    told (default ``n``). ``faults`` draws from `FAULTS`, one of each: a lost message, a
    duplicated one, a reboot of module 1 (``restart``) or of the leader, the loop opening
    at any link. A rebooted module is not told the leader or the size again, unless its
    recovery keeps its progress across a reboot (``persist``, the fault-tolerant program,
    whose membership epochs run ring size and election again after a reboot: the oracles
    stand in for them and tell it again). Faults strike
    mid-sequence: after the first step is performed and before any module has ended.
    ``wrap`` wraps the program every module runs (a lossy receiver, say).
    """
    if n < 2:
        raise SpecError(f"a recovery ring needs at least 2 modules, got {n}")
    unknown = set(faults) - set(FAULTS)
    if unknown:
        raise SpecError(f"unknown faults {sorted(unknown)} (faults: {', '.join(FAULTS)})")
    if any(not 0 <= m < n for m in leaders):
        raise SpecError(f"leaders {list(leaders)} must be modules 0..{n - 1}")
    topology = ring(n)
    # Untimed, a retransmitting leader may send faster than anything is delivered: channels
    # then hold at most ``capacity`` messages and a full one loses the newest (an IR
    # receiver's buffer), which keeps the model finite.
    floods = delay is None and recovery.retransmit is not None
    if capacity is None and floods:
        capacity = 2
    network = Network(
        capacity=capacity,
        overflow=Overflow.DROP if floods else Overflow.FAIL,
        deadline=delay,
    )
    opens = "open" in faults
    environment = Environment(detach=tuple(topology.links), changes=1) if opens else None
    victim = (0,) if "restart-leader" in faults else (1 % n,)
    world = World(
        start=Orientation.FALLEN_LEFT,
        losses=int("loss" in faults),
        duplicates=int("dup" in faults),
        reboot=victim if {"restart", "restart-leader"} & set(faults) else (),
        reboots=1,
    )
    oracles = [_leaders(leaders), _constant(SIZE_ORACLE, believed if believed else n)]
    program = recovery_program(recovery)
    return WorldSystem(
        topology,
        program if wrap is None else wrap(program),
        oracles=oracles,
        world=world,
        network=network,
        environment=environment,
        tell_on_restart=recovery.persist,
        fault_window=_under_way,
        window_changes=True,
    )


def _under_way(view: View) -> bool:
    """Recovery has started and no module has ended it: faults strike mid-sequence."""
    states = [r for r in layers(view, RecoveryState) if r is not None]
    return any(r.step >= 0 for r in states) and not any(r.ended for r in states)


# -- properties ----------------------------------------------------------------------------------
def steps_of(view: View) -> list[int]:
    """The last step each running module performed (-1: none yet)."""
    return [r.step for r in layers(view, RecoveryState) if r is not None]


def _running(view: View) -> list[RecoveryState]:
    return [r for r in layers(view, RecoveryState) if r is not None]


def _no_fault(flags: Fault) -> Any:
    def holds(view: View) -> bool:
        return not any(r.faults & flags for r in _running(view))

    return holds


def _skew(view: View) -> bool:
    steps = [r.step for r in _running(view) if not r.failed]
    return not steps or max(steps) - min(steps) <= 1


def _one_termination(view: View) -> bool:
    states = _running(view)
    return sum(r.terminations for r in states) <= 1 and all(
        r.leader for r in states if r.terminations
    )


def _all_done(last: int) -> Any:
    def done(view: View) -> bool:
        return all(s >= last for s in steps_of(view))

    return done


def _own_rows(leader: int) -> Any:
    def holds(view: View) -> bool:
        n = view.system.n
        return all(
            r is None or r.hop < 0 or r.hop == (m - leader) % n
            for m, r in enumerate(layers(view, RecoveryState))
        )

    return holds


def recovery_properties(last: int, *, leader: int | None = 0) -> list[Property]:
    """The named properties of recovery for a table whose final step is ``last``; with a
    ``leader`` (the module told it leads), also that each module runs its own row."""
    done = _all_done(last)
    rows = [] if leader is None else [always("each module runs its own row", _own_rows(leader))]
    return [
        *rows,
        always("steps in order", _no_fault(Fault.SKIPPED | Fault.REGRESSED)),
        always("no step again with other angles", _no_fault(Fault.OTHER_ANGLES)),
        always("no row outside the table", _no_fault(Fault.NO_ROW)),
        always("skew at most one step", _skew),
        always("one termination, by the leader", _one_termination),
        always(
            "terminates after every module performed the last step",
            lambda v: not any(r.terminations for r in _running(v)) or done(v),
        ),
        always(
            "ends only after every module performed the last step",
            lambda v: not any(r.ended for r in _running(v)) or done(v),
        ),
        eventually("the leader terminates", lambda v: any(r.terminations for r in _running(v))),
        stabilises(
            "every module knows recovery ended",
            lambda v: len(_running(v)) == v.system.n and all(r.ended for r in _running(v)),
        ),
        sometimes("the last step is performed", lambda v: any(s >= last for s in steps_of(v))),
    ]


# -- rolltrack check recovery --------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class RecoveryConfig(ModelConfig):
    """``rolltrack check recovery``: hop-counted recovery on a ring (leader and size given)."""

    reading: str = option(
        "paper",
        "the paper, every fix, or the fault-tolerant program's (progress kept across reboots)",
        choices=READINGS,
    )
    advance: str | None = option(
        None,
        "when the leader starts the next step (default: timer for the paper, settle fixed)",
        choices=tuple(a.value for a in Advance),
    )
    period: int | None = option(None, "timer ticks (default nD + 1)", metavar="P")
    settle: int | None = option(None, "settle ticks (default 1)", metavar="S")
    retransmit: int | None = option(None, "retransmission ticks (default nD + 1)", metavar="R")
    steps: int = option(3, "steps of the table", metavar="K")
    size: int | None = option(None, "the N every module believes", metavar="N")
    leaders: str = option("0", "modules told they lead", metavar="M,M")
    faults: str = option("", f"inject faults: {', '.join(FAULTS)}", metavar="F,F")


def _ints(text: str, flag: str) -> list[int]:
    try:
        return [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise SpecError(f"{flag} takes comma-separated module numbers, got {text!r}") from None


def _honoured(args: RecoveryConfig, advance: Advance) -> None:
    """Refuse timers the chosen reading never reads, and sizes beyond any table."""
    from protocol.commands.guard import cap

    if args.period is not None and advance is not Advance.TIMER:
        raise SpecError(f"`period` times `advance` timer; `advance` {advance.value} never reads it")
    if args.settle is not None and advance is not Advance.SETTLE:
        raise SpecError(f"`settle` is `advance` settle's; `advance` {advance.value} never reads it")
    if args.retransmit is not None and args.reading == "paper":
        raise SpecError("`retransmit` is one of the fixes: give `reading` fixed")
    for flag in ("`period`", "`settle`", "`retransmit`"):
        cap(flag, getattr(args, flag.strip("`")), high=10_000, why="a timer a module keeps")
    cap("`size`", args.size, low=1, high=2 * args.n, why="twice the ring is wrong enough")


def _build(args: RecoveryConfig) -> Built:
    if args.topology:
        raise SpecError("recovery runs on a ring of `modules` N; it takes no `topology`")
    net = network_of(args, Network())
    if net.order.value != "fifo" or net.lossy or net.duplicating or net.capacity is not None:
        raise SpecError("recovery takes `delay` D and `faults`; `network` must be fifo")
    n = args.n
    if args.steps < 1 or args.steps > 12:
        raise SpecError(f"`steps` must be 1..12, got {args.steps}")
    default = Advance.TIMER if args.reading == "paper" else Advance.SETTLE
    advance = Advance(args.advance) if args.advance else default
    _honoured(args, advance)
    delay = net.deadline if net.deadline is not None else 1
    period = args.period if args.period is not None else n * delay + 1
    retransmit = args.retransmit if args.retransmit is not None else n * delay + 1
    for flag, value in (("`period`", period), ("`retransmit`", retransmit)):
        if value < 1:
            raise SpecError(f"{flag} must be at least 1, got {value}")
    settle = 1 if args.settle is None else args.settle
    if settle < 0:
        raise SpecError(f"`settle` must be at least 0, got {settle}")
    recovery = recovery_automaton(
        n,
        steps=args.steps,
        reading=args.reading,
        advance=advance,
        period=period,
        settle=settle,
        retransmit=retransmit,
    )
    faults = [f.strip() for f in args.faults.split(",") if f.strip()]
    system = recovery_system(
        n,
        recovery,
        delay=net.deadline,
        believed=args.size,
        leaders=_ints(args.leaders, "`leaders`"),
        faults=faults,
    )
    timing = "untimed" if net.deadline is None else f"D = {net.deadline}"
    chosen = _ints(args.leaders, "`leaders`")
    return Built(
        system,
        recovery_properties(recovery.last, leader=chosen[0] if len(chosen) == 1 else None),
        f"hop-counted recovery, {args.reading} reading, {advance.value}, {n} modules, "
        f"{args.steps} steps, {timing}" + (f", faults {','.join(faults)}" if faults else ""),
    )


register(
    ModelSpec(
        "recovery",
        "hop-counted recovery of section 4 (leader and size given)",
        _build,
        RecoveryConfig,
        default_modules=3,
        min_modules=2,
        max_modules=6,
        too_big="the liveness phase grows fast: 6 modules take minutes",
    )
)
