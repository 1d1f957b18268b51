"""Connection sensing on a lossy link: how often AC flips a present link, how fast it sees a break.

One docked link, module 0's FRONT to module 1's BACK, both modules running the real
`protocol.ac.AdaptiveCommunication` (oriented probes, period P, window W, hysteresis k), each
probe lost on receipt with probability ``loss`` (`specs.recovery_analysis.LossyReceipt`). The
checker explores it (`lossy_link`), `protocol.checker.markov` answers on the explored chain,
and `storm_check` asks Storm the same questions of the same model exported as DRN.

With ``delay = 0`` every probe arrives in the tick it is sent: the same gaps between arrivals
as any *fixed* hop time, which is what the simulator's links are (a hop takes ceil(latency /
period) ticks, every time), so this is a Markov chain (the schedulers only order receipts in
one instant, which commute: min = max). With ``delay = D > 0`` a scheduler picks every hop's
time in 0..D: min and max over schedulers.

The questions (each module's watcher, `LinkWatch`, records the stages of its link):

- *one decision*: after a probe arrived, does the next arrive before the window runs out? The
  probability it does not, ``P(flip)``: a present link read missing (a false open). Closed
  form with a fixed hop time: ``p^r`` with ``r = floor(W / P)`` (`protocol.bounds.loss_run`);
  with hops of 0..D ticks, between ``p^floor((W + D) / P)`` and ``p^floor((W - D) / P)``;
- the expected ticks from the first connect to the first false open, ``E[T]``. Closed form:
  the expected probe slots to a run of ``r`` losses, ``E[N] = (1 - p^r) / ((1 - p) p^r)``,
  then ``E[T] = P (E[N] - r) + W + 1`` (the run's first loss came ``r`` slots before its last,
  and the port reads missing ``W + 1`` ticks after the probe before it);
- the expected ticks from a false open back to connected, ``E[R]``, and so the long-run false
  opens per link end ``1 / (E[T] + E[R])`` a tick (each reconnect starts the same cycle over),
  twice that per link (its two ends are independent);
- *false close* (a port that is not linked reads connected) and *wrong type* (a connection type
  that is neither the true one nor none): probability 0, since only a probe makes a port read
  connected and oriented probes name the port they leave from. A wrong type otherwise is a
  false open: the link's FT or BK drops to none;
- *detecting a break*: the environment may remove the link once, at any moment; the expected
  ticks from the break until module 0 reads its port missing, over the worst moment (the
  largest over schedulers) are ``W + 1``: the checker's settling time (every loss pattern and
  schedule, no probabilities, `worst_detection`) says the same.

Examples
--------
>>> from fractions import Fraction
>>> n = link_numbers(Fraction(1, 10), period=1, window=2)
>>> n.flips, n.open_ticks, closed_form(Fraction(1, 10), period=1, window=2).open_ticks
((Fraction(1, 100), Fraction(1, 100)), (Fraction(111, 1), Fraction(111, 1)), Fraction(111, 1))
>>> n.detect_ticks, n.false_close, n.misread, worst_detection(period=1, window=2)
(Fraction(3, 1), Fraction(0, 1), Fraction(0, 1), 3)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, NamedTuple

from protocol.ac import ACState, AdaptiveCommunication
from protocol.automaton import Automaton, Event, Outcome, Outcomes, Receive
from protocol.bounds import ac_removal_lag, loss_run, min_window
from protocol.checker import Bounds, explore
from protocol.checker.markov import Chain, Choice, chain_of, expected_reward, probability
from protocol.checker.model import Action
from protocol.checker.timing import settling_time
from protocol.groundtruth import ConnectionType
from protocol.network import Environment, Network
from protocol.system import System, View
from protocol.topology import End, Link, Port, Topology
from specs.loop import truth_of
from specs.recovery_analysis import LossyReceipt
from specs.registry import SpecError

__all__ = [
    "HOUR_TICKS",
    "LINK",
    "LOSSES",
    "STORM_TOLERANCE",
    "AcLossAnalysis",
    "ClosedForm",
    "Curve",
    "LinkNumbers",
    "LinkWatch",
    "Watched",
    "ac_of",
    "analyse_ac_loss",
    "closed_form",
    "draw_tradeoff",
    "flips_per_1000_hours",
    "link_numbers",
    "lossy_link",
    "run_slots",
    "storm_check",
    "tradeoff",
    "worst_detection",
]

LOSSES = (
    Fraction(0),
    Fraction(1, 100),
    Fraction(2, 100),
    Fraction(5, 100),
    Fraction(1, 10),
    Fraction(1, 5),
)
"""The loss probabilities of the findings' table (issue 26)."""

HOUR_TICKS = 3600 * 30
"""Ticks in an hour at the simulator's control period (30 Hz: 33.3 ms a tick)."""

LINK = Link(End(0, Port.FRONT), End(1, Port.BACK))
"""The docked link: module 0's FRONT to module 1's BACK (module 0 reads FT, module 1 BK)."""

Number = Fraction | float


# -- the watcher ---------------------------------------------------------------------------------
class Watched(NamedTuple):
    """A module's AC state and what its watcher recorded of its link.

    ``stage``: 0 never connected, 1 connected since, 2 read missing after that (the first
    false open on a present link), 3 connected again (saturates). ``first``: the outcome of
    the first decision after the first connect: 0 open, 1 the next probe came in time, 2 the
    port read missing first.
    """

    ac: ACState
    stage: int = 0
    first: int = 0


class LinkWatch(Automaton[Watched]):
    """``ac`` with a watcher of its FRONT port (module 0's end of `LINK`; module 1's FRONT
    is free, so its watcher stays at stage 0 and adds no states).

    The watcher only reads the AC's state and the events it is given (it is outside the
    loss wrapper's view: the probes it sees are the ones that arrived); it changes nothing AC
    does or publishes.
    """

    def __init__(self, ac: AdaptiveCommunication) -> None:
        self.ac, self.name = ac, ac.name

    def _up(self, state: ACState) -> bool:
        return self.ac.is_connected(state, Port.FRONT)

    def initial(self) -> Watched:
        return Watched(self.ac.initial())

    def publish(self, state: Watched) -> Hashable:
        return self.ac.publish(state.ac)

    def describe(self, state: Watched) -> str:
        return f"{self.ac.describe(state.ac)} stage {state.stage}"

    def step(self, state: Watched, event: Event) -> Outcomes[Watched]:
        out = []
        for o in self.ac.step(state.ac, event):
            before, after = self._up(state.ac), self._up(o.state)
            stage, first = state.stage, state.first
            if stage == 1 and first == 0 and before and after and isinstance(event, Receive):
                first = 1  # the next probe arrived while the link read connected
            if stage in (0, 2) and after:
                stage += 1
            elif stage == 1 and not after:
                stage, first = 2, first or 2
            out.append(Outcome(o.probability, Watched(o.state, stage, first), o.effects))
        return tuple(out)


def _module0(view: View) -> Watched:
    state = view.modules[0]
    if not isinstance(state, Watched):
        raise SpecError(f"module 0 is not running a watched AC: {state!r}")
    return state


def _ac_of(state: Any) -> ACState | None:
    return state.ac if isinstance(state, Watched) else state if isinstance(state, ACState) else None


def _stage(at_least: int) -> Callable[[View], bool]:
    def reached(view: View) -> bool:
        return _module0(view).stage >= at_least

    return reached


def _first_flip(view: View) -> bool:
    return _module0(view).first == 2


def _false_close(ac: AdaptiveCommunication) -> Callable[[View], bool]:
    """Some port that is not linked reads connected."""

    def closes(view: View) -> bool:
        linked = truth_of(view.topology).ports
        for state, ports in zip(view.modules, linked, strict=True):
            s = _ac_of(state)
            if s is not None and ac.connected_ports(s) - ports:
                return True
        return False

    return closes


def _misread(ac: AdaptiveCommunication) -> Callable[[View], bool]:
    """Some module's connection type is neither the true (oriented) one nor none."""

    def wrong(view: View) -> bool:
        truth = truth_of(view.topology).oriented_types
        for state, kind in zip(view.modules, truth, strict=True):
            s = _ac_of(state)
            if s is not None and ac.connection_type(s) not in (kind, ConnectionType.NONE):
                return True
        return False

    return wrong


def _missing(ac: AdaptiveCommunication) -> Callable[[View], bool]:
    """Module 0 reads no port connected (after a break: the break is detected)."""

    def missing(view: View) -> bool:
        s = _ac_of(view.modules[0])
        return s is not None and not ac.connected_ports(s)

    return missing


def _tick(view: View, action: Action) -> int:
    return 1 if action.kind == "tick" else 0


def _in_stage(stage: int) -> Callable[[View, Action], int]:
    """Ticks taken while module 0's watcher is in ``stage``."""

    def pay(view: View, action: Action) -> int:
        return 1 if action.kind == "tick" and _module0(view).stage == stage else 0

    return pay


def _after_break(view: View, action: Action) -> int:
    return 1 if action.kind == "tick" and not view.topology.links else 0


# -- the models ------------------------------------------------------------------------------------
def _check(loss: Fraction, period: int, window: int, confirm: int, delay: int) -> None:
    if not 0 <= loss < 1:
        raise SpecError(f"loss must be at least 0 and below 1, got {loss}")
    if period < 1 or confirm < 1 or delay < 0:
        raise SpecError(
            f"AC needs P >= 1, k >= 1 and D >= 0, got P={period}, k={confirm}, D={delay}"
        )
    if window < min_window(period, delay):
        raise SpecError(
            f"window {window} is below P + D = {min_window(period, delay)}: a present link "
            "would read missing without any loss"
        )


def ac_of(period: int, window: int, confirm: int = 1) -> AdaptiveCommunication:
    """The AC of the study: oriented probes (the fixed reading), P, W, k."""
    return AdaptiveCommunication(period=period, window=window, oriented=True, confirm=confirm)


def lossy_link(
    loss: Fraction,
    *,
    period: int,
    window: int,
    confirm: int = 1,
    delay: int = 0,
    breaks: bool = False,
    both: bool = False,
    max_states: int = 1_000_000,
) -> tuple[Chain, AdaptiveCommunication]:
    """The explored link as a chain (an MDP: see the module docstring), and its AC.

    Probes are lost on their way to module 0's FRONT, the end measured; with ``both`` on the
    way back too. The numbers are the same (`tests/specs/test_ac_loss.py` checks it): AC is
    port-separable and a module's probes depend on its phase alone
    (`tests/specs/test_ac_composition.py`), so what module 1 hears cannot change what module
    0 hears; without ``both`` module 1's counter does not multiply the states.
    ``breaks``: the environment may remove the link once, at any moment it chooses.
    """
    _check(loss, period, window, confirm, delay)
    ac = ac_of(period, window, confirm)
    watched = LinkWatch(ac)
    program = LossyReceipt(watched, loss, port=None if both else Port.FRONT)
    topology = Topology(2, [LINK])
    env = Environment(detach=(LINK,), changes=1) if breaks else Environment()
    system = System(topology, program, network=Network(deadline=delay), environment=env)
    exp = explore(system, bounds=Bounds(max_states=max_states))
    if not exp.complete:
        raise SpecError(f"the lossy link model outgrew {max_states:,} states")
    return chain_of(exp), ac


def worst_detection(*, period: int, window: int, confirm: int = 1, delay: int = 0) -> int | None:
    """The checker's worst-case ticks from a break to module 0 reading its port missing, over
    every loss pattern (a lossy network: any probe may be lost), every moment of the break and
    every schedule (`protocol.checker.timing.settling_time` from the states without the link;
    None: some run never reads it missing)."""
    _check(Fraction(0), period, window, confirm, delay)
    ac = ac_of(period, window, confirm)
    system = System(
        Topology(2, [LINK]),
        ac,
        network=Network(deadline=delay, lossy=True),
        environment=Environment(detach=(LINK,), changes=1),
    )
    exp = explore(system, edges=True)
    missing = _missing(ac)

    def read(view: View) -> bool:  # while the link is there, anything goes (losses flap it)
        return bool(view.topology.links) or missing(view)

    return settling_time(exp, read).bound


# -- the numbers -----------------------------------------------------------------------------------
Pair = tuple[Number, Number]
"""(min, max) over schedulers (equal with a fixed hop time)."""

INFINITE: Pair = (float("inf"), float("inf"))


@dataclass(frozen=True)
class LinkNumbers:
    """What the Markov engine says of one (loss, P, W, k, D), exactly: (min, max) pairs over
    schedulers (equal with a fixed hop time). The scheduler that favours false opens has the
    largest ``flips`` and the smallest ``open_ticks``."""

    loss: Fraction
    period: int
    window: int
    confirm: int
    delay: int
    states: int
    flips: Pair
    """P(one decision flips a present link to missing: a false open)."""
    open_ticks: Pair
    """Expected ticks from the first connect to the first false open (inf: never)."""
    reconnect_ticks: Pair
    """Expected ticks from that false open until the link reads connected again."""
    false_close: Number
    """P(a port that is not linked ever reads connected), the worst scheduler."""
    misread: Number
    """P(a connection type ever neither the true one nor none), the worst scheduler."""
    detect_ticks: Number | None
    """Expected ticks from a break to reading it, the worst moment (None: not asked)."""
    break_states: int

    @property
    def per_1000_hours(self) -> float:
        """False opens per link (both ends) per 1,000 hours, the scheduler that favours them."""
        return flips_per_1000_hours(self.open_ticks[0], self.reconnect_ticks[0])


def flips_per_1000_hours(open_ticks: Number, reconnect_ticks: Number) -> float:
    """False opens per link (two ends) in 1,000 hours at 30 ticks a second: each end flips
    once per cycle of ``E[T] + E[R]`` ticks.

    >>> flips_per_1000_hours(1080 * 10**5, 0)
    2.0
    """
    cycle = float(open_ticks) + float(reconnect_ticks)
    return 0.0 if math.isinf(cycle) else 2 * 1000 * HOUR_TICKS / cycle


def _pair(
    chain: Chain, target: frozenset[int], reward: Callable[[View, Action], int]
) -> tuple[Number, Number]:
    sure = probability(chain, target, objective="min", exact=True)
    if sure != 1:  # some scheduler (or every one: no loss) never gets there
        return INFINITE
    low = expected_reward(chain, target, reward, objective="min", exact=True)
    high = expected_reward(chain, target, reward, objective="max", exact=True)
    return low, high


def link_numbers(
    loss: Fraction,
    *,
    period: int,
    window: int,
    confirm: int = 1,
    delay: int = 0,
    detect: bool = True,
    both: bool = False,
    max_states: int = 1_000_000,
) -> LinkNumbers:
    """Every number of the study for one point, from the Markov engine (exact fractions);
    ``detect``: also the expected ticks to read a break (a second model, with the break);
    ``both``: probes lost both ways (`lossy_link`)."""
    chain, ac = lossy_link(
        loss,
        period=period,
        window=window,
        confirm=confirm,
        delay=delay,
        both=both,
        max_states=max_states,
    )
    opened, again = (chain.states_where(_stage(s)) for s in (2, 3))
    first = chain.states_where(_first_flip)
    flips = (
        probability(chain, first, objective="min", exact=True),
        probability(chain, first, objective="max", exact=True),
    )
    open_ticks = _pair(chain, opened, _in_stage(1))
    reconnect = _pair(chain, again, _in_stage(2)) if loss else INFINITE
    false_close = probability(
        chain, chain.states_where(_false_close(ac)), objective="max", exact=True
    )
    misread = probability(chain, chain.states_where(_misread(ac)), objective="max", exact=True)
    found: tuple[Number | None, int] = (None, 0)
    if detect:
        found = _detection(loss, period, window, confirm, delay, max_states=max_states)
    return LinkNumbers(
        loss,
        period,
        window,
        confirm,
        delay,
        chain.states,
        flips,
        open_ticks,
        reconnect,
        false_close,
        misread,
        *found,
    )


def _seen(ac: AdaptiveCommunication) -> Callable[[View], bool]:
    """Module 0 reads its port missing after its first connect, or once the link is gone."""
    missing = _missing(ac)

    def seen(view: View) -> bool:
        return missing(view) and (_module0(view).stage >= 1 or not view.topology.links)

    return seen


def _detection(
    loss: Fraction, period: int, window: int, confirm: int, delay: int, *, max_states: int
) -> tuple[Number, int]:
    """The expected ticks from a break to reading it, the worst moment (max over schedulers).

    The target is `_seen` (a break read, or a false open first: then no tick after a break
    is paid). Without loss no false open ends a run that never breaks, so the question is
    asked of the lossless chain from each state where the link is gone, the worst kept
    (`worst_detection` covers every loss pattern).
    """
    chain, ac = lossy_link(
        loss,
        period=period,
        window=window,
        confirm=confirm,
        delay=delay,
        breaks=True,
        max_states=max_states,
    )
    seen = _seen(ac)
    if loss:
        target = chain.states_where(seen)
        worst = expected_reward(chain, target, _after_break, objective="max", exact=True)
        return worst, chain.states
    broken = [i for i, k in enumerate(chain.keys) if not chain.model.view(k).topology.links]
    worst = Fraction(0)
    for i in broken:
        start = _from(chain, i)
        value = expected_reward(start, start.states_where(seen), _after_break, exact=True)
        worst = max(worst, Fraction(value))
    return worst, chain.states


def _from(chain: Chain, start: int) -> Chain:
    """The part of ``chain`` reachable from state ``start``, started there."""
    index = {start: 0}
    order = [start]
    for i in order:
        for choice in chain.choices[i]:
            for _, j in choice.outcomes:
                if j not in index:
                    index[j] = len(order)
                    order.append(j)
    choices = [
        [
            Choice(c.action, tuple((p, index[j]) for p, j in c.outcomes), c.fairness)
            for c in chain.choices[i]
        ]
        for i in order
    ]
    return Chain(chain.model, [chain.keys[i] for i in order], choices, [(Fraction(1), 0)])


# -- the closed form -------------------------------------------------------------------------------
def run_slots(loss: Fraction, run: int) -> Fraction | float:
    """Expected probe slots until ``run`` probes in a row are lost: ``(1 - p^r) / ((1 - p) p^r)``
    (infinite without loss).

    >>> run_slots(Fraction(1, 2), 1), run_slots(Fraction(1, 2), 2)
    (Fraction(2, 1), Fraction(6, 1))
    """
    if loss == 0:
        return float("inf")
    p = Fraction(loss)
    return (1 - p**run) / ((1 - p) * p**run)


@dataclass(frozen=True)
class ClosedForm:
    """The closed forms: with a fixed hop time (``delay = 0``) every number; with a deadline
    D, the run the worst schedule needs and what it gives."""

    run: int
    flips: tuple[Fraction, Fraction]
    """P(one decision flips), the kindest and the worst schedule."""
    open_ticks: Fraction | float | None
    """E[ticks to the first false open] on the worst schedule (None: no closed form)."""
    detect_ticks: int


def closed_form(loss: Fraction, *, period: int, window: int, delay: int = 0) -> ClosedForm:
    """With a fixed hop time: ``r = floor(W / P)``, ``P(flip) = p^r``,
    ``E[T] = P (E[N] - r) + W + 1``, a break read ``W + 1`` ticks after it at worst.

    With a deadline D the schedule may deliver the probe before a run D ticks early and the
    one after it D ticks late: the worst needs ``r = floor((W - D) / P)`` losses in a row, the
    kindest ``floor((W + D) / P)``, and at P = 1 the worst expects ``E[T](W - D) + D`` ticks
    (the checker agrees for D = 1, 2: `tests/specs/test_ac_loss.py`; other P: no closed form).

    >>> c = closed_form(Fraction(1, 10), period=1, window=2)
    >>> c.run, c.flips, c.open_ticks, c.detect_ticks
    (2, (Fraction(1, 100), Fraction(1, 100)), Fraction(111, 1), 3)
    """
    p = Fraction(loss)
    worst, kind = loss_run(period, window - delay), loss_run(period, window + delay)

    def ticks(w: int) -> Fraction | float:
        r = loss_run(period, w)
        slots = run_slots(p, r)
        return slots if isinstance(slots, float) else period * (slots - r) + w + 1

    expected: Fraction | float | None = ticks(window) if not delay else None
    if delay and period == 1:
        found = ticks(window - delay)
        expected = found + delay if isinstance(found, Fraction) else found
    return ClosedForm(worst, (p**kind, p**worst), expected, ac_removal_lag(window))


# -- Storm -----------------------------------------------------------------------------------------
STORM_TOLERANCE = 0
"""Storm and our engine both answer in exact rational arithmetic here: they must be equal."""


def storm_check(numbers: LinkNumbers) -> list[tuple[str, Number, Number, bool]]:
    """Storm's answers next to ours, on the same models exported as DRN: (question, ours,
    Storm's, equal). Both sides are exact: equal means the same fraction."""
    from protocol.checker.export import export
    from specs.export import Query, Study, compare

    n = numbers
    args: dict[str, Any] = {
        "period": n.period,
        "window": n.window,
        "confirm": n.confirm,
        "delay": n.delay,
    }
    chain, ac = lossy_link(n.loss, **args)
    labels = {
        "first_flip": chain.states_where(_first_flip),
        "opened": chain.states_where(_stage(2)),
        "false_close": chain.states_where(_false_close(ac)),
        "misread": chain.states_where(_misread(ac)),
    }
    queries = [
        Query("P(one decision flips) (min)", 'Pmin=? [F "first_flip"]', n.flips[0]),
        Query("P(one decision flips) (max)", 'Pmax=? [F "first_flip"]', n.flips[1]),
        Query("P(a false close) (max)", 'Pmax=? [F "false_close"]', n.false_close),
        Query("P(a wrong type) (max)", 'Pmax=? [F "misread"]', n.misread),
    ]
    if n.loss:
        for m, value in zip(("min", "max"), n.open_ticks, strict=True):
            formula = f'R{{"connected_ticks"}}{m}=? [F "opened"]'
            queries.append(Query(f"E[ticks to a false open] ({m})", formula, value))
    title = f"AC on a lossy link, loss {n.loss}, P={n.period}, W={n.window}, k={n.confirm}"
    model = export(chain, labels, {"connected_ticks": _in_stage(1)})
    out = [(q.name, q.ours, t, ok) for q, t, ok in compare(Study(title, model, tuple(queries)))]
    if n.loss and n.detect_ticks is not None:
        broken, bac = lossy_link(n.loss, breaks=True, **args)
        model = export(broken, {"seen": broken.states_where(_seen(bac))}, {"after": _after_break})
        query = Query(
            "E[ticks from a break to reading it] (max)",
            'R{"after"}max=? [F "seen"]',
            n.detect_ticks,
        )
        for q, t, ok in compare(Study(title + ", breaks", model, (query,))):
            out.append((q.name, q.ours, t, ok))
    return out


# -- the study ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Curve:
    """One loss's trade-off: for each window, (W, seconds to read a break at worst, false
    flips per link per 1,000 hours)."""

    loss: Fraction
    points: tuple[tuple[int, float, float], ...]


@dataclass(frozen=True)
class AcLossAnalysis:
    """``rolltrack analyze ac-loss``: a row per loss, the closed forms, the checker's worst
    detection, Storm's answers (when asked) and the trade-off curves (when plotted)."""

    rows: tuple[LinkNumbers, ...]
    closed: tuple[ClosedForm, ...]
    worst_detection: int | None
    tick: float
    storm: tuple[tuple[str, Number, Number, bool], ...] | None = None
    curves: tuple[Curve, ...] = ()
    plot: Path | None = None

    @property
    def agrees(self) -> bool:
        """Storm agrees on every number (True when it was not asked)."""
        return self.storm is None or all(ok for *_, ok in self.storm)


def analyse_ac_loss(
    losses: Sequence[Fraction],
    *,
    period: int,
    window: int,
    confirm: int,
    delay: int,
    tick: float,
    storm: bool = False,
    plot: Path | None = None,
    windows: Sequence[int] = (),
    max_states: int = 1_000_000,
) -> AcLossAnalysis:
    """The study: `link_numbers` and `closed_form` for each loss, `worst_detection`, Storm on
    each row, and with ``plot`` the curves over ``windows`` drawn to it."""
    rows = tuple(
        link_numbers(
            p, period=period, window=window, confirm=confirm, delay=delay, max_states=max_states
        )
        for p in losses
    )
    closed = tuple(closed_form(p, period=period, window=window, delay=delay) for p in losses)
    worst = worst_detection(period=period, window=window, confirm=confirm, delay=delay)
    checked = tuple(x for row in rows for x in storm_check(row)) if storm else None
    curves: tuple[Curve, ...] = ()
    if plot is not None:
        curves = tuple(
            tradeoff(p, period=period, confirm=confirm, delay=delay, windows=windows, tick=tick)
            for p in losses
            if p
        )
        draw_tradeoff(plot, curves, chosen=window, tick=tick, period=period, delay=delay)
    return AcLossAnalysis(rows, closed, worst, tick, checked, curves, plot)


def tradeoff(
    loss: Fraction,
    *,
    period: int,
    confirm: int,
    delay: int,
    windows: Sequence[int],
    tick: float,
) -> Curve:
    """The engine's false flips per link per 1,000 hours for each window, against the
    checker's worst ticks to read a break (in seconds at ``tick``)."""
    points = []
    for w in windows:
        n = link_numbers(loss, period=period, window=w, confirm=confirm, delay=delay, detect=False)
        seen = worst_detection(period=period, window=w, confirm=confirm, delay=delay)
        if seen is None:
            raise SpecError(f"a break is never read with P={period}, W={w}, D={delay}")
        points.append((w, seen * tick, n.per_1000_hours))
    return Curve(Fraction(loss), tuple(points))


def draw_tradeoff(
    path: Path,
    curves: Sequence[Curve],
    *,
    chosen: int,
    tick: float,
    period: int,
    delay: int,
) -> Path:
    """False flips per link per 1,000 hours (log) against seconds to read a break, one curve
    per loss, the chosen window marked on each; the 1-flip and 1-second targets dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    marked = False
    for curve in curves:
        shown = [(s, f) for _, s, f in curve.points if f > 0]
        if not shown:
            continue
        (line,) = ax.plot(
            *zip(*shown, strict=True), marker=".", label=f"loss {float(curve.loss):.0%}"
        )
        for w, s, f in curve.points:
            if w == chosen and f > 0:
                ax.plot(
                    [s], [f], marker="*", markersize=14, color=line.get_color(), markeredgecolor="k"
                )
                marked = True
    ax.axhline(1, color="grey", linestyle="--", linewidth=1)
    ax.axvline(1, color="grey", linestyle=":", linewidth=1)
    ax.set_yscale("log")
    ax.set_ylim(1e-12, None)
    ax.set_xlabel(f"worst time to read a real break, s (W + 1 ticks of {tick * 1000:.1f} ms)")
    ax.set_ylabel("false flips per link per 1,000 h")
    how = "every hop the same time" if not delay else f"worst schedule, hops 0..{delay} ticks"
    star = f"; ★ W = {chosen}" if marked else ""
    ax.set_title(f"AC on a lossy link: P = {period}, {how}{star}", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(True, which="major", alpha=0.3)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
