"""The module program: every protocol of the paper in one `Stack`, with one typed configuration.

Each module of the robot runs the same program, lowest layer first::

    ac        Adaptive Communication probes: which ports are connected (protocol.ac)
    hormone   NOTALOOP loop detection: isInLoop (protocol.hormone, Table 2)
    ringsize  Itai-Rodeh ring size, run while isInLoop (protocol.ringsize, gated)
    election  Itai-Rodeh leader election on the learned size (protocol.election)
    recovery  the hop-counted recovery sequence (protocol.recovery, section 4)
    modes     mode switching (protocol.modes, Pseudocode 1)

``modes`` asks ``recovery`` to run (a feedback update down the stack) and hears when it has
ended. `ControllerConfig` holds every parameter; its defaults are the safe values the
verification derived (`protocol.bounds`, ``docs/findings.md``) for a loop of up to
``modules`` modules and a delivery deadline of ``delay`` ticks, and it refuses, with the
reason, a combination that breaks one of them (`ControllerError`). `ControllerConfig.paper`
is the paper's program as written, for the checker to judge; it is not checked.

For fast exhaustive models a lower layer can be replaced by an oracle of the checker
(`Source.ORACLE`): connection types (no ``ac`` layer; the hormone hears ``"oracle"``), the
size (``ringsize`` becomes a `protocol.layers.Given` told by ``"size-oracle"``), the leader
(``election`` told by ``"leader-oracle"``); like the protocols they replace, the two last
publish only while ``isInLoop``. Each replaced layer is verified on its own; the layers
above run unchanged. The simulator runs the protocols.

Examples
--------
>>> config = ControllerConfig(modules=6, delay=1)
>>> config.hormone_period, config.timeout, config.quiet
(8, 13, 7)
>>> program(config).name
'ac+hormone+ringsize+election+recovery+modes'
>>> try:
...     ControllerConfig(modules=6, delay=1, timeout=5)
... except ControllerError as err:
...     print(err)
timeout 5 is below 13, the smallest with no false loop for 6 modules at D = 1 (G + (n - 2)·D + 1)
"""

from __future__ import annotations

import enum
from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

from protocol.ac import AdaptiveCommunication
from protocol.automaton import Automaton, Stack
from protocol.bounds import (
    LOSSY_CONFIRM,
    ac_lag,
    lossy_window,
    min_period,
    min_quiet,
    min_timeout,
    min_window,
)
from protocol.election import Election, Rounds
from protocol.epoch import Epoched, Epochs
from protocol.hormone import Forward, Hormone
from protocol.layers import Gated, Given
from protocol.modes import Mode, Modes, ModesState
from protocol.orientation import Side
from protocol.plan import Plan
from protocol.recovery import Advance, Recovery
from protocol.ringsize import RingSize

__all__ = [
    "LAYERS",
    "ControllerConfig",
    "ControllerError",
    "Source",
    "layer_state",
    "mode_of",
    "program",
]

LAYERS = ("ac", "hormone", "ringsize", "election", "recovery", "modes")
"""The layers of the program, lowest first (``ac`` is absent with oracle types)."""

SIZE_ORACLE, LEADER_ORACLE, TYPE_ORACLE = "size-oracle", "leader-oracle", "oracle"
"""The names of the checker's oracles (`Update` sources from outside the stack)."""


class ControllerError(ValueError):
    """A configuration that breaks a derived bound, or is malformed (names the field)."""


class Source(enum.Enum):
    """Where a layer's value comes from: its protocol, or an oracle of the checker."""

    PROTOCOL = "protocol"
    ORACLE = "oracle"


@dataclass(frozen=True)
class ControllerConfig:
    """Every parameter of the module program (ticks unless said otherwise).

    ``None`` fields take the safe default derived for ``modules`` and ``delay``.

    Attributes
    ----------
    modules
        The largest loop the program must handle: the bounds are taken for it.
    delay
        D, the delivery deadline the bounds assume (ticks from a send to its receipt).
    plans
        The recovery table: one `Plan` or one per `Side` (default: a toy table of 3 steps).
    probe_period, probe_window, probe_confirm
        AC's P, W and k (`protocol.ac`): W defaults to P + D, the smallest that never
        reports a present link missing; k (probes before a missing port reads connected
        again) to 1, the paper's AC. A new link is reported within k·P + D ticks (the lag
        the hormone period allows for), a removed one within W + 1. `ControllerConfig.lossy`
        is the profile for lossy links (docs/findings.md, *Faults*).
    hormone_period, timeout, numbers
        NOTALOOP's G (default: the smallest live one with AC's lag), T (default: the
        smallest with no false loop) and R (3: fresh numbers need R > 1).
    ids, quiet
        Ring size: ids from 1..ids (8: under 1% wrong for 6 modules, findings) and the quiet
        period Q before a module decides (default N·D + 1).
    election_ids, rounds
        Election ids from 1..K (default: ``modules``), and whether election messages carry
        round numbers: not by default, since IR links are FIFO and on FIFO links the
        variant without them explores exactly the same states (findings, *Ring size and
        leader election*); `Rounds.NUMBERS` makes the rounds unbounded.
    advance, step_period, settle, retransmit
        When the leader starts the next step, the timer of `Advance.TIMER`, the joints'
        settle time, the retransmission period (default: ``circuit + 1`` ticks).
    sequence, announce, check_size, hold
        Recovery's fixes (`protocol.recovery`), on by default.
    fallthrough, command_overrides, roll_before_size, switch_at_landing
        The readings of Pseudocode 1 (`protocol.modes.Modes`): the first three are the text
        read literally (off by default), the last the fix that times commands to landings.
    fixed_detection
        Loop detection with the fixes of the findings (fresh numbers, flag cleared off a
        loop, oriented connection types); off is the paper's Table 2.
    epochs, rejoin
        The fault-tolerant program's membership epochs (`protocol.epoch`, off by default):
        ring size, election and recovery run inside numbered runs, a module without an epoch
        (it rebooted) asks to be let in every ``rejoin`` ticks (default: ``circuit + 1``), a
        change of the loop starts a new run, and recovery keeps its progress across reboots
        and epochs (`protocol.recovery.Recovery` ``persist``). Needs every protocol layer
        (no oracles for size and leader) and a recovery that advances on returns.
    types, sizes, leaders
        `Source` of the connection types, the size and the leader.
    check
        Refuse combinations that break a bound (`ControllerConfig.paper` turns it off).
    """

    modules: int = 6
    delay: int = 1
    plans: Plan | Mapping[Side, Plan] | None = field(default=None, compare=False)
    probe_period: int = 1
    probe_window: int | None = None
    probe_confirm: int = 1
    hormone_period: int | None = None
    timeout: int | None = None
    numbers: int = 3
    ids: int = 8
    quiet: int | None = None
    election_ids: int | None = None
    rounds: Rounds = Rounds.NONE
    advance: Advance = Advance.SETTLE
    step_period: int = 1
    settle: int = 1
    retransmit: int | None = None
    sequence: bool = True
    announce: bool = True
    check_size: bool = True
    hold: bool = True
    fallthrough: bool = False
    command_overrides: bool = False
    roll_before_size: bool = False
    switch_at_landing: bool = True
    fixed_detection: bool = True
    epochs: bool = False
    rejoin: int | None = None
    types: Source = Source.PROTOCOL
    sizes: Source = Source.PROTOCOL
    leaders: Source = Source.PROTOCOL
    check: bool = True

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, int) and not isinstance(value, bool) and value < 0:
                raise ControllerError(f"{f.name} must not be negative, got {value}")
        if self.modules < 2:
            raise ControllerError(f"modules must be at least 2, got {self.modules}")
        if self.advance is Advance.TIMER and self.retransmit is not None:
            raise ControllerError("retransmit needs advance RETURN or SETTLE (a return is the ack)")
        if self.epochs and (self.advance is Advance.TIMER or not self.sequence):
            raise ControllerError(
                "epochs resume a recovery by resending its step: they need advance RETURN or "
                "SETTLE and sequence numbers"
            )
        if self.epochs and Source.ORACLE in (self.sizes, self.leaders):
            raise ControllerError(
                "epochs rerun ring size and election: sizes and leaders must "
                "be the protocols, not oracles"
            )
        defaults = self._defaults()
        for name, value in defaults.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        if self.plans is None:
            object.__setattr__(self, "plans", Plan.toy(modules=self.modules, steps=3))
        if self.check:
            self._refuse_unsafe()

    def _defaults(self) -> dict[str, int | None]:
        n, d = self.modules, self.delay
        period = self.hormone_period or min_period(n, d, lag=self._ac_lag())
        return {
            "probe_window": min_window(self.probe_period, d),
            "hormone_period": period,
            "timeout": min_timeout(n, d, period),
            "quiet": min_quiet(n, d),
            "election_ids": n,
            "retransmit": self.circuit + 1 if self.advance is not Advance.TIMER else None,
            "rejoin": self.circuit + 1,
        }

    def _ac_lag(self) -> int:
        """Ticks AC may take to report a new link (0 with oracle types): ``k·P + D``."""
        if self.types is not Source.PROTOCOL:
            return 0
        return ac_lag(self.probe_period, self.delay, confirm=max(1, self.probe_confirm))

    @property
    def circuit(self) -> int:
        """Ticks a message may take round a loop of ``modules``: ``modules * delay``."""
        return self.modules * self.delay

    def _refuse_unsafe(self) -> None:
        n, d = self.modules, self.delay
        g, t, q = self.hormone_period, self.timeout, self.quiet
        assert g is not None and t is not None and q is not None
        lag = self._ac_lag()
        if g < min_period(n, d, lag=lag):
            raise ControllerError(
                f"hormone_period {g} is below {min_period(n, d, lag=lag)}, the smallest with "
                f"which hormones cannot circulate a closed loop of {n} at D = {d} for ever"
                + (f" (AC's lag k·P + D = {lag})" if self.probe_confirm > 1 else "")
            )
        if t < min_timeout(n, d, g):
            raise ControllerError(
                f"timeout {t} is below {min_timeout(n, d, g)}, the smallest with no false loop "
                f"for {n} modules at D = {d} (G + (n - 2)·D + 1)"
            )
        if q < min_quiet(n, d):
            raise ControllerError(
                f"quiet {q} is below {min_quiet(n, d)}: a module may decide a ring size that "
                f"later grows (N·D + 1 for N = {n}, D = {d})"
            )
        if self.numbers < 2:
            raise ControllerError(
                f"numbers must be at least 2 for fresh numbers, got {self.numbers}"
            )
        if self.ids < 2 and self.sizes is Source.PROTOCOL:
            raise ControllerError(f"ids {self.ids}: with one id every ring beyond 2 is sized wrong")
        if self.probe_window is not None and self.probe_window < min_window(self.probe_period, d):
            raise ControllerError(
                f"probe_window {self.probe_window} is below P + D = {self.probe_period + d}: a "
                "present link would be reported missing"
            )
        if self.probe_period < 1:
            raise ControllerError(
                f"probe_period {self.probe_period} is below 1: AC probes every P >= 1 ticks"
            )
        if self.probe_confirm < 1:
            raise ControllerError(
                f"probe_confirm {self.probe_confirm} is below 1: a port must hear at least one "
                "probe before it reads connected"
            )
        for side, plan in self.plan_set().items():
            if plan.modules != n:
                raise ControllerError(
                    f"the {side.value} plan {plan.name!r} is for {plan.modules} modules, not {n}"
                )

    # -- variants -----------------------------------------------------------------------------
    @classmethod
    def resilient(cls, **changes: Any) -> ControllerConfig:
        """The fault-tolerant program: every fix, with membership epochs (see ``epochs``)."""
        return cls(**{"epochs": True, **changes})

    @classmethod
    def paper(cls, **changes: Any) -> ControllerConfig:
        """The paper's program as written (Table 2, Pseudocode 1, section 4 on a timer)."""
        options: dict[str, Any] = {
            "advance": Advance.TIMER,
            "sequence": False,
            "announce": False,
            "check_size": False,
            "hold": False,
            "fallthrough": True,
            "command_overrides": True,
            "roll_before_size": True,
            "switch_at_landing": False,
            "fixed_detection": False,
            "check": False,
        }
        options.update(changes)
        return cls(**options)

    @classmethod
    def lossy(cls, **changes: Any) -> ControllerConfig:
        """The profile for lossy links: AC's window ``W = 12·P + D`` (`protocol.bounds.
        lossy_window`: 12 probes lost in a row before a present link reads missing, on the
        worst schedule) and ``k = 2`` probes to read a link again. At P = D = 1: under one
        false flip per link per 1,000 hours up to 20% loss, a break read within 14 ticks
        (0.47 s at 30 Hz), a new link within k·P + D = 3 (docs/findings.md, *Faults*).

        >>> c = ControllerConfig.lossy(modules=6, delay=1)
        >>> c.probe_window, c.probe_confirm, c.hormone_period
        (13, 2, 9)
        """
        given: dict[str, Any] = {f.name: f.default for f in fields(cls)} | changes
        options: dict[str, Any] = {
            "probe_window": lossy_window(int(given["probe_period"]), int(given["delay"])),
            "probe_confirm": LOSSY_CONFIRM,
        }
        options.update(changes)
        return cls(**options)

    def but(self, **changes: Any) -> ControllerConfig:
        """A copy with some fields changed (derived defaults are kept unless changed)."""
        return replace(self, **changes)

    def plan_set(self) -> dict[Side, Plan]:
        """The plan for each side."""
        plans = self.plans
        assert plans is not None
        if isinstance(plans, Plan):
            return dict.fromkeys(Side, plans)
        found = dict(plans)
        if not found:
            raise ControllerError("plans is empty")
        for side in Side:
            found.setdefault(side, next(iter(found.values())))
        return found

    def as_dict(self) -> dict[str, Hashable]:
        """The configuration as plain values (plans by name), for JSON summaries."""
        out: dict[str, Hashable] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "plans":
                out[f.name] = ",".join(sorted({p.name for p in self.plan_set().values()}))
            else:
                out[f.name] = value.value if isinstance(value, enum.Enum) else value
        return out


# -- building the program -------------------------------------------------------------------------
def program(config: ControllerConfig) -> Stack:
    """The `Stack` every module runs under ``config``."""
    layers: list[Automaton[Any]] = []
    fixed = config.fixed_detection
    if config.types is Source.PROTOCOL:
        assert config.probe_window is not None
        layers.append(
            AdaptiveCommunication(
                period=config.probe_period,
                window=config.probe_window,
                oriented=fixed,
                confirm=config.probe_confirm,
            )
        )
    assert config.hormone_period is not None and config.timeout is not None
    layers.append(
        Hormone(
            period=config.hormone_period,
            timeout=config.timeout,
            numbers=config.numbers,
            fresh=fixed,
            clear_off_loop=fixed,
            forward=Forward.OPPOSITE,
            source="ac" if config.types is Source.PROTOCOL else TYPE_ORACLE,
        )
    )
    if config.epochs:
        assert config.rejoin is not None
        layers.append(Epochs(retry=config.rejoin))
    size_protocol = RingSize(ids=config.ids, quiet=config.quiet)
    if config.epochs:
        layers.append(Epoched(size_protocol, restart="gate"))
    elif config.sizes is Source.PROTOCOL:
        layers.append(Gated(size_protocol, gate="hormone"))
    else:
        layers.append(Given("ringsize", source=SIZE_ORACLE, gate="hormone"))
    if config.leaders is Source.PROTOCOL:
        election = Election(
            size=None,
            ids=config.election_ids,
            rounds=config.rounds,
            hop_limit=config.modules + 2,
        )
        layers.append(Epoched(election, restart="fresh") if config.epochs else election)
    else:
        layers.append(Given("election", source=LEADER_ORACLE, gate="hormone"))
    recovery = Recovery(
        config.plan_set(),
        advance=config.advance,
        period=config.step_period,
        settle=config.settle,
        sequence=config.sequence,
        retransmit=config.retransmit,
        announce=config.announce,
        check_size=config.check_size,
        hold=config.hold,
        persist=config.epochs,
        start_wait=config.circuit + 1 if config.epochs else 0,
    )
    layers.append(Epoched(recovery, restart="keep") if config.epochs else recovery)
    layers.append(
        Modes(
            fallthrough=config.fallthrough,
            command_overrides=config.command_overrides,
            roll_before_size=config.roll_before_size,
            switch_at_landing=config.switch_at_landing,
        )
    )
    return Stack(layers, feedback=[("modes", "recovery")])


def layer_state(stack: Stack, state: Any, name: str) -> Any:
    """The state of layer ``name`` in a module state of ``stack`` (None if absent or not
    running); a gated layer's inner state (None while its gate is closed)."""
    if not isinstance(state, tuple) or len(state) != len(stack.layers):
        return None
    for layer, s in zip(stack.layers, state, strict=True):
        if layer.name == name:
            if isinstance(layer, Gated):
                return s[1] if s[0] else None
            if isinstance(layer, Epoched):
                return None if layer.restart == "gate" and s[0] is None else s[1]
            return s
    return None


def mode_of(stack: Stack, state: Any) -> Mode | None:
    """The mode of a module state of the program (None if it is not running)."""
    found = layer_state(stack, state, "modes")
    return found.mode if isinstance(found, ModesState) else None
