"""The whole module program under the checker: models, properties, ``check modes|controller``.

`controller_system` runs `protocol.controller.program` on every module of a topology in a
`specs.world.WorldSystem`: the loop's pose (falls, the rolling cycle), remote commands
broadcast to every module, and topology changes (a chain closing, a loop opening). Layers the
configuration marks `protocol.controller.Source.ORACLE` are replaced by the world's oracles.
A fallen loop stands up once every module on it has performed the plan's last step.

How commands reach the modules (the paper is silent): the robot has one remote, and every
module has its own receiver that hears each command at the same moment (one broadcast, as
`protocol.network.Environment` ``broadcast=True``). `check modes --receivers each` lets the
environment give a command to one module at a time instead, which shows why that choice is
needed (modes then disagree for ever).

Properties (`controller_properties`):

- *no gait on a fallen loop* (always): a module that senses it lies flat is in RECOVERY (or
  IDLE, off a loop): a fall is never ignored, nor overridden by a command;
- *a TURN command never interrupts a recovery* (always): no module turns while its
  recovery is under way or its loop lies flat;
- *recovery only with a known size and a leader* (always): no module performs a step
  without knowing N (the leader starts a sequence only when it leads and knows N: by
  construction, `protocol.recovery.Recovery.ready`);
- *RECOVERY only while in a loop* (always): only modules whose loop detection says
  ``isInLoop`` are in RECOVERY;
- *commands switch the gait only at a landing* (always): no module changes between ROLL,
  TURN and STOPPED while it tips over (section 5: steering must happen before a landing);
- *modes match the final topology* (stabilises): after the last change every module off a
  rolling loop is IDLE, and every module on one is upright and moving (ROLL, TURN) or
  STOPPED, as the last command says;
- *modes agree* (stabilises): every module of a rolling loop has the same mode;
- *a fall is recovered* (sometimes), *the loop rolls* (sometimes): not vacuous.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

from protocol.checker.properties import Property, always, sometimes, stabilises
from protocol.config import option
from protocol.controller import ControllerConfig, Source, program
from protocol.election import ElectionState, Status
from protocol.epoch import EpochState
from protocol.groundtruth import rolling_loops
from protocol.hormone import HormoneState
from protocol.modes import Mode, ModesState, Remote
from protocol.network import Environment, Network
from protocol.orientation import Orientation, Side
from protocol.recovery import Fault, RecoveryState
from protocol.system import View
from protocol.topology import Topology
from specs.config import ModelConfig, network_of, topology_of
from specs.loop import chain, loop_environment, truth_of
from specs.registry import Built, ModelSpec, SpecError, register
from specs.toys import ring
from specs.views import layers
from specs.world import World, WorldSystem, controller_oracles

__all__ = [
    "FAULTS",
    "ProgramConfig",
    "controller_properties",
    "controller_system",
    "modes_agree",
    "modes_of",
    "off_loop_idle",
    "resilience_properties",
    "stands_after",
]


def modes_of(view: View) -> tuple[Mode | None, ...]:
    """Every module's mode (None for a module not running)."""
    return tuple(None if s is None else s.mode for s in layers(view, ModesState))


def stands_after(last: int) -> Callable[[View], bool]:
    """The loop is upright again once every running module has performed step ``last``."""

    def stands(view: View) -> bool:
        steps = [r.step for r in layers(view, RecoveryState) if r is not None]
        return bool(steps) and all(s >= last for s in steps)

    return stands


def controller_system(
    topology: Topology,
    config: ControllerConfig,
    *,
    world: World | None = None,
    changes: int = 0,
    commands: Sequence[Remote] = (),
    command_budget: int = 0,
    broadcast: bool = True,
    fall_while_rolling: bool = False,
) -> WorldSystem:
    """The module program of ``config`` on ``topology`` (see the module docstring).

    ``fall_while_rolling`` lets the loop fall only while every module on it rolls or turns (a
    fall mid-roll), not at any moment; the exhaustive end-to-end models need it to stay small.
    """
    env = loop_environment(topology, changes)
    if commands:
        env = Environment(
            attach=env.attach,
            detach=env.detach,
            changes=env.changes,
            commands=tuple(commands),
            command_budget=command_budget,
            broadcast=broadcast,
        )
    last = min(p.last for p in config.plan_set().values())
    return WorldSystem(
        Topology(topology.modules, topology.links, multi=True),
        program(config),
        oracles=controller_oracles(config),
        world=world or World(),
        stands=stands_after(last),
        network=Network(deadline=config.delay),
        environment=env,
        wide=config.sizes is Source.PROTOCOL or config.types is Source.PROTOCOL,
        fall_window=_rolling if fall_while_rolling else None,
    )


def _rolling(view: View) -> bool:
    """Every module on a rolling loop rolls or turns (and there is such a module)."""
    truth = truth_of(view.topology).in_loop
    on_loop = [m for on, m in zip(truth, layers(view, ModesState), strict=True) if on]
    return bool(on_loop) and all(m is not None and m.mode.moving for m in on_loop)


# -- properties ----------------------------------------------------------------------------------
def _sensed_fallen(m: ModesState) -> bool:
    return m.orientation is not None and m.orientation.fallen


def _no_gait_when_fallen(view: View) -> bool:
    return all(
        m is None or not _sensed_fallen(m) or m.mode in (Mode.RECOVERY, Mode.IDLE)
        for m in layers(view, ModesState)
    )


def _no_turn_in_recovery(view: View) -> bool:
    for m, r in zip(layers(view, ModesState), layers(view, RecoveryState), strict=True):
        if m is None or r is None or m.mode is not Mode.TURN:
            continue
        if _sensed_fallen(m) or (r.step >= 0 and not r.ended):
            return False
    return True


def _known_inputs(view: View) -> bool:
    recoveries = layers(view, RecoveryState)
    return not any(r is not None and r.faults & Fault.UNSIZED for r in recoveries)


def _landing_switches(view: View) -> bool:
    return not any(m is not None and m.late for m in layers(view, ModesState))


def _recovery_in_loop(view: View) -> bool:
    for m, h in zip(layers(view, ModesState), layers(view, HormoneState), strict=True):
        if m is not None and m.mode is Mode.RECOVERY and not (h is not None and h.is_in_loop):
            return False
    return True


def _wanted(command: Remote | None) -> tuple[Mode, ...]:
    if command is Remote.TURN:
        return (Mode.TURN,)
    if command is Remote.STOP:
        return (Mode.STOPPED,)
    return (Mode.ROLL,)


def _final_modes(view: View) -> bool:
    truth = truth_of(view.topology).in_loop
    upright = view.vec[view.system.world_slot] == list(Orientation).index(Orientation.UPRIGHT)
    for on_loop, m in zip(truth, layers(view, ModesState), strict=True):
        if m is None:
            return False
        if not on_loop:
            if m.mode is not Mode.IDLE:
                return False
        elif not upright or m.mode not in _wanted(m.command):
            return False
    return True


def off_loop_idle(view: View) -> bool:
    """Every module off a rolling loop is IDLE."""
    truth = truth_of(view.topology).in_loop
    modes = layers(view, ModesState)
    return all(on or m is None or m.mode is Mode.IDLE for on, m in zip(truth, modes, strict=True))


def modes_agree(view: View) -> bool:
    """Every module of a rolling loop has the same mode."""
    truth = truth_of(view.topology).in_loop
    modes = {m.mode for on, m in zip(truth, layers(view, ModesState), strict=True) if on and m}
    return len(modes) <= 1


def _recovered(view: View) -> bool:
    return any(r is not None and r.ended and r.terminations for r in layers(view, RecoveryState))


def _leaders_per_epoch(view: View) -> bool:
    seen: dict[int | None, int] = {}
    for e, el in zip(layers(view, EpochState), layers(view, ElectionState), strict=True):
        if el is not None and el.status is Status.LEADER:
            key = None if e is None else e.epoch
            seen[key] = seen.get(key, 0) + 1
    return all(count <= 1 for count in seen.values())


def _one_side(view: View) -> bool:
    sides = {r.plan_side for r in _under_way(view)}
    return len(sides) <= 1


def _under_way(view: View) -> list[RecoveryState]:
    return [r for r in layers(view, RecoveryState) if r is not None and r.step >= 0 and not r.ended]


def _right_size(view: View) -> bool:
    """Every module with a sequence under way knows the size of the loop it lies on."""
    sizes: dict[int, int] = {}
    for loop in rolling_loops(view.topology):
        sizes.update(dict.fromkeys(loop.modules, len(loop.modules)))
    return all(
        r is None or r.step < 0 or r.ended or r.size < 2 or r.size == sizes.get(m)
        for m, r in enumerate(layers(view, RecoveryState))
    )


def resilience_properties() -> list[Property]:
    """The fault-tolerant program's safety properties (``check controller --resilient``)."""
    return [
        always("never two leaders in one epoch", _leaders_per_epoch),
        always("never steps from both sides", _one_side),
        always("no recovery step with a wrong size", _right_size),
    ]


def controller_properties() -> list[Property]:
    """The named properties of the module program (see the module docstring)."""
    return [
        always("no gait on a fallen loop", _no_gait_when_fallen),
        always("a TURN command never interrupts a recovery", _no_turn_in_recovery),
        always("recovery only with a known size and a leader", _known_inputs),
        always("RECOVERY only while in a loop", _recovery_in_loop),
        always("commands switch the gait only at a landing", _landing_switches),
        stabilises("modes match the final topology", _final_modes),
        stabilises("modes agree", modes_agree),
        sometimes("a fall is recovered", _recovered),
        sometimes("the loop rolls", lambda v: Mode.ROLL in modes_of(v)),
    ]


# -- rolltrack check modes|controller ----------------------------------------------------------
MAX_BUDGET = 9

FAULTS = ("loss", "dup", "restart", "restart-leader")
"""What ``check controller --faults`` may inject, one of each: a lost message, a duplicated
one, a reboot of module 1, a reboot of any module (so of whichever module leads)."""
"""The largest --falls, --tips, --command-budget and --steps."""


@dataclass(frozen=True, kw_only=True)
class WorldConfig(ModelConfig):
    """What the world may do to the loop, shared by ``modes`` and ``controller``."""

    falls: int = option(1, "falls the world may make", metavar="K")
    sides: str = option("left", "sides it falls on", choices=("left", "right", "both"))
    tips: int = option(0, "tip-over/landing moves", metavar="K")
    commands: str | None = option(None, "remote commands: TURN, ROLL, STOP", metavar="C,C")
    command_budget: int | None = option(
        None, "remote commands the checker sends (default 1; needs --commands)", metavar="K"
    )
    steps: int = option(2, "steps of the toy table", metavar="K")


@dataclass(frozen=True, kw_only=True)
class ModesConfig(WorldConfig):
    """``rolltrack check modes``: Pseudocode 1 on a ring (loop, size and leader given)."""

    reading: str = option(
        "paper",
        "Pseudocode 1 literally (paper), with all fixes, or one fix at a time",
        choices=("paper", "fixed", "no-fallthrough", "no-override", "wait-for-size"),
    )
    receivers: str | None = option(
        None,
        "every module hears each command at once (one broadcast, the default) or one at a time",
        choices=("one", "each"),
    )
    landing: bool = option(False, "commands wait for a landing")


@dataclass(frozen=True, kw_only=True)
class ProgramConfig(WorldConfig):
    """``rolltrack check controller``: the whole module program."""

    start: str = option(
        "chain",
        "a chain that closes into the loop (default) or the loop itself",
        choices=("chain", "ring"),
    )
    open: bool = option(False, "the loop may also open again")
    sources: str = option(
        "oracle",
        "protocol layers to run instead of oracles: none (oracle), ac, size, leader, all",
        metavar="LAYERS",
    )
    ids: int = option(2, "ring-size ids", metavar="R")
    fall_anytime: bool = option(
        False, "the loop may fall at any moment (default: only while it rolls)"
    )
    paper: bool = option(False, "the paper's program as written")
    resilient: bool = option(
        False, "the fault-tolerant program: membership epochs, progress kept across reboots"
    )
    faults: str = option("", f"inject faults, one of each: {', '.join(FAULTS)}", metavar="F,F")
    flat: bool = option(False, "the ring lies flat at power-up (with --start ring)")


def _sides(text: str) -> tuple[Side, ...]:
    return (Side.LEFT, Side.RIGHT) if text == "both" else (Side(text),)


def _commands(text: str) -> tuple[Remote, ...]:
    out = []
    for word in (w.strip().upper() for w in text.split(",") if w.strip()):
        try:
            out.append(Remote(word))
        except ValueError:
            raise SpecError(f"`commands` takes TURN, ROLL, STOP, got {word!r}") from None
    return tuple(out)


def _world(args: WorldConfig) -> World:
    from protocol.commands.guard import OptionError

    needs = [("`command_budget`", "it bounds the remote commands the checker sends")]
    if isinstance(args, ModesConfig):
        needs.append(("`receivers`", "it says who hears the remote commands"))
    for flag, why in needs:
        if getattr(args, flag.strip("`")) is not None and args.commands is None:
            raise OptionError(f"{flag} needs `commands`: {why}")
    for flag in ("falls", "tips", "command_budget", "steps"):
        value = getattr(args, flag) or 0
        if value < 0:
            raise SpecError(f"`{flag}` must be at least 0")
        if value > MAX_BUDGET:
            raise SpecError(
                f"`{flag}` must be at most {MAX_BUDGET} (each one more "
                f"multiplies the states), got {value:,}"
            )
    if not 1 <= args.steps <= 9:
        raise SpecError(f"`steps` must be 1..9, got {args.steps}")
    world = World(falls=args.falls, sides=_sides(args.sides), tips=args.tips)
    if isinstance(args, ProgramConfig):
        world = _faulty(world, args)
    return world


def _faulty(world: World, args: ProgramConfig) -> World:
    faults = {f.strip() for f in args.faults.split(",") if f.strip()}
    unknown = faults - set(FAULTS)
    if unknown:
        raise SpecError(f"unknown faults {sorted(unknown)} (faults: {', '.join(FAULTS)})")
    n = args.n
    victims = tuple(range(n)) if "restart-leader" in faults else (1 % n,)
    start = Orientation.FALLEN_LEFT if args.start == "ring" and args.flat else world.start
    return replace(
        world,
        start=start,
        losses=int("loss" in faults),
        duplicates=int("dup" in faults),
        reboot=victims if {"restart", "restart-leader"} & faults else (),
        reboots=1 if {"restart", "restart-leader"} & faults else 0,
    )


def _delay(args: ModelConfig) -> int:
    net = network_of(args, Network(deadline=1))
    if net.lossy or net.duplicating or net.capacity is not None or net.order.value != "fifo":
        raise SpecError("the module program is checked on reliable FIFO links: `delay` D only")
    return 1 if net.deadline is None else net.deadline


def _modes_build(args: ModesConfig) -> Built:
    from protocol.plan import Plan

    _world(args)  # --steps and the budgets, before the toy plan is built
    if args.topology:
        raise SpecError("modes run on a ring of `modules` N; it takes no `topology`")
    n, delay = args.n, _delay(args)
    if n < 2:
        raise SpecError(f"`modules` must be at least 2, got {n}")
    reading = args.reading
    literal = ("fallthrough", "command_overrides", "roll_before_size")
    fixed_one = {
        "paper": None,
        "fixed": "all",
        "no-fallthrough": "fallthrough",
        "no-override": "command_overrides",
        "wait-for-size": "roll_before_size",
    }[reading]
    readings: dict[str, Any] = {
        k: fixed_one is None or fixed_one not in ("all", k) for k in literal
    }
    config = ControllerConfig(
        modules=n,
        delay=delay,
        plans=Plan.toy(modules=n, steps=args.steps),
        types=Source.ORACLE,
        sizes=Source.ORACLE,
        leaders=Source.ORACLE,
        switch_at_landing=args.landing,
        **readings,
    )
    system = controller_system(
        ring(n),
        config,
        world=_world(args),
        commands=_commands(args.commands or ""),
        command_budget=_budget(args),
        broadcast=args.receivers in (None, "one"),
    )
    return Built(
        system,
        controller_properties(),
        f"Pseudocode 1 ({reading}) on a ring of {n}, D = {delay}, "
        "loop detection, size and leader verified separately (oracles)",
    )


def _sources(text: str) -> dict[str, Source]:
    words = {w.strip() for w in text.split(",") if w.strip()}
    known = {"oracle", "none", "ac", "size", "leader", "all"}
    if not words or words - known:
        raise SpecError(f"`sources` takes {', '.join(sorted(known))}, got {text!r}")
    every = "all" in words
    return {
        "types": Source.PROTOCOL if every or "ac" in words else Source.ORACLE,
        "sizes": Source.PROTOCOL if every or "size" in words else Source.ORACLE,
        "leaders": Source.PROTOCOL if every or "leader" in words else Source.ORACLE,
    }


def _budget(args: WorldConfig) -> int:
    return 1 if args.command_budget is None else args.command_budget


def _controller_build(args: ProgramConfig) -> Built:
    from protocol.plan import Plan

    _world(args)  # --steps and the budgets, before the toy plan is built
    n, delay = args.n, _delay(args)
    if n < 2:
        raise SpecError(f"`modules` must be at least 2, got {n}")
    start = chain(n) if args.start == "chain" else ring(n)
    topology = topology_of(args, start)
    n = topology.modules
    options: dict[str, Any] = {
        "modules": n,
        "delay": delay,
        "plans": Plan.toy(modules=n, steps=args.steps),
        "ids": args.ids,
        **_sources(args.sources),
    }
    if args.ids < 1:
        raise SpecError(f"`ids` must be at least 1, got {args.ids}")
    if args.paper and args.resilient:
        raise SpecError("`paper` and `resilient` are two programs: give one")
    if args.resilient:
        options["epochs"] = True
    config = (
        ControllerConfig.paper(**options)
        if args.paper
        else ControllerConfig(**{**options, "check": args.ids >= 2})
    )
    changes = (1 if args.start == "chain" else 0) + (1 if args.open else 0)
    system = controller_system(
        topology,
        config,
        world=_world(args),
        changes=changes,
        commands=_commands(args.commands or ""),
        command_budget=_budget(args),
        fall_while_rolling=not args.fall_anytime,
    )
    running = [k for k, v in _sources(args.sources).items() if v is Source.PROTOCOL]
    properties = controller_properties()
    if args.resilient or args.faults:
        properties += resilience_properties()
    kind = "paper" if args.paper else "resilient" if args.resilient else "fixed"
    return Built(
        system,
        properties,
        f"the module program ({kind}) on {topology}, D = {delay}"
        + (f", protocols for {', '.join(running)}" if running else ", lower layers as oracles"),
    )


register(
    ModelSpec(
        "modes",
        "mode switching of Pseudocode 1 (loop, size and leader given)",
        _modes_build,
        ModesConfig,
        default_modules=3,
        min_modules=2,
        max_modules=100,
        too_big="states grow linearly, but a step costs N^2: 100 modules take seconds",
    )
)
register(
    ModelSpec(
        "controller",
        "the whole module program: detection, size, election, recovery, modes",
        _controller_build,
        ProgramConfig,
        default_modules=3,
        min_modules=2,
        max_modules=10,
        too_big="states grow ~2.3x a module: 10 modules are ~500,000",
    )
)
