"""The ``loop`` and ``ac`` models (`LoopConfig`, `AcConfig`) and the checks of ``rolltrack
topologies --check loop|ac`` (`TOPOLOGY_CHECKERS`, handed to the command by `sim.cli`).

Importing this module registers the two models (`specs.registry.register`); build them with
`specs.registry.build` (``build("loop", LoopConfig(modules=6))``), from Python as from the
command line, so both check the same properties (for a chain that may change, "no false
loop" is judged once settled, a `stabilises`).

``rolltrack check loop`` runs the paper's reading by default (``--protocol fixed`` for the
fixed one, ``--variant`` for a known-buggy one), with oracle connection types (``--ac P`` to
learn them from AC probes instead), on a chain of ``--modules`` that may close into a loop and
open again (``--changes``), or on ``--topology``. Unset parameters take the smallest values
that make the fixed reading correct (`specs.loop_params.LoopParams.smallest`).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from protocol.checker import check
from protocol.checker.properties import Property
from protocol.checker.timing import terminal_values
from protocol.commands.guard import cap
from protocol.commands.topologies import Checker, Verdict
from protocol.config import ConfigError, option, options_of
from protocol.groundtruth import rolling_loops
from protocol.system import System
from protocol.topology import Topology
from specs.config import MAX_TICKS, ModelConfig, network_of, topology_of
from specs.loop import (
    ac_ports,
    ac_properties,
    ac_system,
    chain,
    flags,
    hormone_system,
    loop_environment,
    loop_properties,
    stack_system,
    truth_of,
)
from specs.loop_params import (
    LoopParams,
    Reading,
    ac_lag,
    adaptive_communication,
    hormone,
    min_period,
    min_timeout,
)
from specs.loop_variants import Bug, buggy_hormone
from specs.registry import Built, ModelSpec, SpecError, build, register

C = TypeVar("C", bound=ModelConfig)

__all__ = [
    "TOPOLOGY_CHECKERS",
    "AcConfig",
    "LoopConfig",
    "build_ac",
    "build_loop",
    "check_ac_topology",
    "check_loop_topology",
    "loop_params",
    "topology_config",
]

MAX_NUMBERS = 64
"""The largest random range ``--numbers`` (R = 2 already shows every finding)."""


@dataclass(frozen=True, kw_only=True)
class LoopConfig(ModelConfig):
    """``rolltrack check loop``: NOTALOOP loop detection; unset timers at their smallest
    correct values (`specs.loop_params.LoopParams.smallest`)."""

    protocol: str | None = option(
        None,
        "the paper's reading (default) or the fixed one",
        choices=tuple(r.value for r in Reading),
    )
    period: int | None = option(None, "hormone period", short="-G", metavar="G")
    timeout: int | None = option(None, "notInLoopTimeout", short="-T", metavar="T")
    numbers: int = option(2, "random range", short="-R", metavar="R")
    memory: int = option(1, "numbers remembered", metavar="K")
    changes: int = option(2, "topology changes", metavar="K")
    anywhere: bool = option(False, "a closed chain may open at any of its links")
    ac: int | None = option(
        None, "learn connection types from AC probes every P ticks", metavar="P"
    )
    window: int | None = option(None, "AC's window (default P + D)", short="-W", metavar="W")
    capacity: int | None = option(None, "channel capacity bound", metavar="K")


@dataclass(frozen=True, kw_only=True)
class AcConfig(ModelConfig):
    """``rolltrack check ac``: Adaptive Communication probes on six ports."""

    period: int = option(1, "probe period", short="-P", metavar="P")
    window: int | None = option(None, "window (default P + D)", short="-W", metavar="W")
    changes: int = option(1, "link removals", metavar="K")
    oriented: bool = option(False, "probes name their port (the fix)")


def _delay(args: ModelConfig) -> int:
    net = network_of(args)
    delay = 1 if net.deadline is None else net.deadline
    if net.lossy or net.duplicating:
        raise SpecError("loop detection is checked on reliable channels (no lossy or dup)")
    return delay


def loop_params(args: LoopConfig, n: int, delay: int) -> LoopParams:
    """The parameters of ``args``, unset ones at their smallest correct values."""
    for name in ("period", "timeout", "numbers", "memory"):
        value = getattr(args, name, None)
        if value is not None and value < 1:
            raise SpecError(f"`{name}` must be at least 1, got {value}")
    cap("`numbers`", args.numbers, high=MAX_NUMBERS, why="every draw has that many outcomes")
    for flag in ("`period`", "`timeout`", "`memory`"):
        cap(
            flag,
            getattr(args, flag.strip("`"), None),
            high=MAX_TICKS,
            why="a counter a module keeps",
        )
    lag = ac_lag(args.ac, delay) if args.ac else 0
    period = args.period or min_period(n, delay, memory=args.memory, lag=lag)
    timeout = args.timeout or min_timeout(n, delay, period)
    return LoopParams(n, delay, period, timeout, args.numbers, args.memory)


def _properties(topology: Topology, *, changes: int, oriented: bool) -> list[Property]:
    props = loop_properties(cycles=not oriented)
    if changes:
        props[0] = _settled(props[0])
    # "A module declares a loop" is a non-vacuity witness: keep it only where the reading
    # should declare one -- a rolling loop (oriented) or any FRONT/BACK cycle (the paper's),
    # present at the start or made by a closing.
    closed = [topology.with_link(link) for link in loop_environment(topology, 1).attach]
    reachable = [topology, *closed] if changes else [topology]
    if oriented:
        loops = any(rolling_loops(t) for t in reachable)
    else:
        loops = any(any(truth_of(t).on_cycle) for t in reachable)
    return [p for p in props if loops or p.kind.value != "sometimes"]


def _settled(prop: Property) -> Property:
    from protocol.checker.properties import stabilises

    return stabilises(
        prop.name + " once settled",
        prop.predicate,
        "from some time after the last change on, no false loop (bound: docs/findings.md)",
    )


def build_loop(args: LoopConfig) -> Built:
    """The ``loop`` model of ``rolltrack check``."""
    topology = topology_of(args, chain(args.n))
    n, delay = topology.modules, _delay(args)
    if args.changes < 0:
        raise SpecError(f"`changes` must be >= 0, got {args.changes}")
    if args.ac is not None and args.ac < 1:
        raise SpecError(f"`ac` needs a probe period of at least 1, got {args.ac}")
    for flag in ("`ac`", "`window`", "`changes`", "`capacity`"):
        cap(
            flag,
            getattr(args, flag.strip("`"), None),
            high=MAX_TICKS,
            why="a counter the model keeps",
        )
    if args.ac and args.anywhere:
        raise SpecError("`anywhere` is for oracle types; with `ac` loops open where they closed")
    if args.window is not None and not args.ac:
        raise SpecError("`window` is AC's: give `ac` P too")
    params = loop_params(args, n, delay)
    reading = Reading(args.protocol or Reading.PAPER.value)
    bug = Bug(args.variant) if args.variant else None
    if bug is not None and args.protocol is not None:
        raise SpecError(
            f"`variant` {bug.value} is a known-buggy change of the fixed reading: "
            "it takes no `protocol`"
        )
    if bug is not None:
        reading = Reading.FIXED
    try:
        h = buggy_hormone(bug, params) if bug else hormone(reading, params)
    except ValueError as err:
        raise SpecError(str(err)) from None
    oriented = reading is Reading.FIXED
    system = _loop_system(args, topology, h, params, oriented=oriented)
    props = _properties(topology, changes=args.changes, oriented=oriented)
    where = "oracle types"
    if args.ac:
        window = args.window
        where = f"AC probes P={args.ac} W={args.ac + delay if window is None else window}"
    what = f"NOTALOOP hormone, {bug.value if bug else reading.value} reading, {where}"
    return Built(system, props, f"{what}, {topology}, {params}, {args.changes} changes")


def _loop_system(
    args: LoopConfig, topology: Topology, h: Any, params: LoopParams, *, oriented: bool
) -> System:
    if args.ac:
        ac = adaptive_communication(
            Reading.FIXED if oriented else Reading.PAPER,
            period=args.ac,
            delay=params.delay,
            window=args.window,
        )
        return stack_system(
            topology, ac, h, delay=params.delay, changes=args.changes, capacity=args.capacity
        )
    env = loop_environment(topology, args.changes, anywhere=args.anywhere)
    return hormone_system(
        topology,
        h,
        delay=params.delay,
        capacity=args.capacity,
        oriented=oriented,
        environment=env,
    )


def build_ac(args: AcConfig) -> Built:
    """The ``ac`` model of ``rolltrack check``."""
    topology = topology_of(args, chain(args.n))
    delay = _delay(args)
    if args.period < 1 or (args.window is not None and args.window < 0):
        raise SpecError("AC needs `period` >= 1 and `window` >= 0")
    for flag in ("`period`", "`window`"):
        cap(flag, getattr(args, flag.strip("`")), high=MAX_TICKS, why="a counter a module keeps")
    reading = Reading.FIXED if args.oriented else Reading.PAPER
    ac = adaptive_communication(reading, period=args.period, delay=delay, window=args.window)
    system = ac_system(topology, ac, delay=delay, changes=args.changes)
    return Built(
        system,
        ac_properties(ac),
        f"AC probes on six ports, {topology}, P={ac.period} W={ac.window} D={delay}, "
        f"{args.changes} link removals",
    )


# -- rolltrack topologies --check ------------------------------------------------------------------
def topology_config(
    cls: type[C], topology: Topology, params: Mapping[str, str], delay: int | None
) -> C:
    """The configuration of ``cls`` for one configuration of ``rolltrack topologies --check``:
    ``--param KEY=VALUE`` (text, converted to each field's type) over no topology changes."""
    fields = options_of(cls)
    values: dict[str, Any] = {"changes": 0}
    for key, raw in params.items():
        if key not in fields or key in _NOT_PARAMS:
            known = sorted(k for k in fields if k not in _NOT_PARAMS)
            raise SpecError(f"unknown `param` {key!r} (have: {', '.join(known)})")
        values[key] = _convert(key, raw, fields[key][0])
    if "variant" in values and "protocol" in values:
        raise SpecError("`param` variant is a buggy change of the fixed reading: no protocol")
    if values.get("changes"):
        raise SpecError(
            "topologies --check gives each configuration's verdict as it stands; "
            "check topology changes with rolltrack check loop|ac --topology TEXT --changes K"
        )
    values.update(topology=str(topology), modules=topology.modules, delay=delay)
    try:
        return cls(**values)
    except ConfigError as err:
        raise SpecError(f"`param` {err}") from None


_NOT_PARAMS = frozenset({"modules", "topology", "delay", "network"})
"""Fields ``topologies --check`` sets itself (each configuration, ``--delay``)."""


def _convert(key: str, raw: str, kind: type) -> Any:
    if kind is bool:
        if raw.lower() not in ("1", "true", "yes", "0", "false", "no"):
            raise SpecError(f"`param` {key} needs true or false, got {raw!r}")
        return raw.lower() in ("1", "true", "yes")
    if kind is int:
        try:
            return int(raw)
        except ValueError:
            raise SpecError(f"`param` {key} needs an integer, got {raw!r}") from None
    return raw


def _show(values: tuple[bool, ...]) -> str:
    members = [str(m) for m, v in enumerate(values) if v]
    return "in loop: " + (" ".join(members) if members else "none")


def check_loop_topology(
    topology: Topology, params: Mapping[str, str] | None = None, delay: int | None = None
) -> Verdict:
    """The loop protocol's verdict on one configuration against the ground truth."""
    built = build("loop", topology_config(LoopConfig, topology, params or {}, delay))
    result = check(built.system, built.properties)
    found: set[Hashable] = set()
    if result.exploration is not None and result.complete:
        found = terminal_values(result.exploration, flags)
    truth = truth_of(topology).in_loop
    shown = sorted(_show(v) for v in found if isinstance(v, tuple))
    concluded = shown[0] if len(shown) == 1 else "varies: " + "; ".join(shown) if shown else "?"
    violated = tuple(d.name for d in result.violations)
    return Verdict(
        correct=found == {truth},
        text=f"truth {_show(truth)} | protocol {concluded}",
        violations=violated,
        states=result.states,
    )


def check_ac_topology(
    topology: Topology, params: Mapping[str, str] | None = None, delay: int | None = None
) -> Verdict:
    """AC's verdict on one configuration: the ports it settles to against the links."""
    built = build("ac", topology_config(AcConfig, topology, params or {}, delay))
    result = check(built.system, built.properties)
    system = built.system
    ac = system.automaton
    read = ac_ports(ac)  # type: ignore[arg-type]
    found: set[Hashable] = set()
    if result.exploration is not None and result.complete:
        found = terminal_values(result.exploration, read)
    truth = truth_of(topology).ports
    return Verdict(
        correct=found == {truth},
        text="ports " + ("settle to the links" if found == {truth} else "do not settle"),
        violations=tuple(d.name for d in result.violations),
        states=result.states,
    )


register(
    ModelSpec(
        "loop",
        "NOTALOOP loop detection (Table 2): oracle or AC types, chains closing, loops opening",
        build_loop,
        LoopConfig,
        variants=tuple(b.value for b in Bug),
        default_modules=4,
        max_modules=12,
        too_big="states grow ~2.6x a module: 12 modules are ~5 million, minutes and gigabytes",
    )
)
register(
    ModelSpec(
        "ac",
        "Adaptive Communication probes on six ports: connected ports after settling",
        build_ac,
        AcConfig,
        default_modules=3,
        max_modules=5,
        too_big="states grow ~30x a module: 5 modules are ~2 million",
    )
)
TOPOLOGY_CHECKERS: dict[str, Checker] = {"loop": check_loop_topology, "ac": check_ac_topology}
"""The checks of ``rolltrack topologies --check`` (handed in by `sim.cli.build_parser`)."""
