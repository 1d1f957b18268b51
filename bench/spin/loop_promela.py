"""A Promela twin of the registered ``loop`` model (NOTALOOP, `protocol.hormone`) on a static
topology, generated from our own model object so that both tools check the same parameters.

``python -m bench.spin.loop_promela chain:3 [--protocol paper|fixed|VARIANT] [--delay D]
[--numbers R] [--memory K] [--property P] [--capacity C] [--mutation M]`` prints the model
(``ring:N``, ``chain:N`` or a topology text such as ``"0.B-1.F 1.B-2.F"``). `model` builds
ours exactly as ``rolltrack check loop --topology T --changes 0`` does
(`specs.registry.build`), and `promela` reads everything from that `specs.loop.OracleSystem`:
the links and channel numbering (its `Wiring`), the connection type the oracle tells each
module (oriented in the fixed reading), the hormone's ``G``, ``T``, ``R``, memory, fresh
draws, forwarding port and reset rule, and the delivery deadline ``D``.

One Promela process runs the whole system, as `protocol.system.System` does: each option of
its loop is one of our actions, as one ``atomic`` sequence --

- *deliver on channel c*: take c's head and run the receiving module's `Receive` step
  (forwarding at most one hormone);
- *tick*: enabled only while no message has waited ``D`` ticks; ages every message and
  advances every module's ``phase`` and FT&BK countdown (one ``d_step``: it is certain), then
  lets each BK module whose phase is back at 0 emit, its number drawn by a nondeterministic
  choice (our weighted outcomes), then asserts the property.

Properties are those our checker states for this model: ``no false loop`` (`always`: the
assertion fails where a module off every loop holds ``isInLoop``) and ``a module declares a
loop`` (`sometimes`: ``assert(!someone)``, whose violation is the witness). Only ticks raise a
flag (a receipt only lowers one), so asserting after each tick sees every state where a flag
rose. What stays different is in ``bench/spin/README.md``.
"""

from __future__ import annotations

import argparse
import sys

import specs.loop_models  # noqa: F401  (registers the ``loop`` model)
from protocol.checker.properties import Property
from protocol.groundtruth import ConnectionType
from protocol.hormone import Forward, Hormone, Reset
from protocol.topology import Port, Topology
from specs.loop import NO_FALSE_LOOP, OracleSystem, chain, ring, truth_of
from specs.loop_models import LoopConfig
from specs.loop_variants import Bug
from specs.registry import Built, build

__all__ = [
    "DECLARES",
    "MUTATIONS",
    "PROPERTIES",
    "READINGS",
    "model",
    "parse_topology",
    "promela",
    "property_of",
    "system_of",
]

DECLARES = "a module declares a loop"
"""Our `sometimes` property (non-vacuity, kept where a loop exists)."""

PROPERTIES = {"no-false-loop": NO_FALSE_LOOP, "declares-loop": DECLARES}
"""The twin's property options, by our property names."""

READINGS = ("paper", "fixed", *(b.value for b in Bug if b is not Bug.NO_NUMBER))
"""The readings and the known-buggy variants (`specs.loop_variants`) with a twin.
``no-number`` shows only on a chain that closes (topology changes): no static twin."""

MUTATIONS = ("forward-repeats", "late-deadline")
"""Deliberately wrong twins, for the test that the comparison can fail: ``forward-repeats``
forwards a hormone whose number the module already sent (the paper's bug mechanism removed);
``late-deadline`` lets a tick happen while a message has waited ``D`` ticks."""

NONE = 255
"""An empty slot of the ``sent`` memory (numbers are < 64 = `specs.loop_models.MAX_NUMBERS`)."""


def parse_topology(text: str) -> Topology:
    """``ring:N``, ``chain:N`` (`specs.loop.ring`, `specs.loop.chain`) or a topology text."""
    kind, _, size = text.partition(":")
    if kind in ("ring", "chain") and size.isdigit():
        return ring(int(size)) if kind == "ring" else chain(int(size))
    return Topology.parse(text)


def model(
    topology: Topology, reading: str = "paper", *, delay: int = 1, numbers: int = 2, memory: int = 1
) -> Built:
    """Our ``loop`` model of ``topology`` with no topology changes and its properties, as
    ``rolltrack check loop`` builds them: ``reading`` is ``paper``, ``fixed`` or a known-buggy
    variant of the fixed reading (`READINGS`); ``numbers`` is ``R``, ``memory`` how many of
    its last numbers a module remembers (``G`` and ``T`` follow, at their smallest)."""
    if reading not in READINGS:
        raise ValueError(f"unknown reading {reading!r} (have: {', '.join(READINGS)})")
    variant = None if reading in ("paper", "fixed") else reading
    config = LoopConfig(
        modules=topology.modules,
        topology=str(topology),
        changes=0,
        delay=delay,
        numbers=numbers,
        memory=memory,
        protocol=None if variant else reading,
        variant=variant,
    )
    return build("loop", config)


def property_of(built: Built, prop: str) -> Property:
    """Our property that the twin asserts as ``prop`` (a key of `PROPERTIES`); our model keeps
    ``a module declares a loop`` only where a loop exists, so on a chain there is none."""
    name = PROPERTIES[prop]
    found = [p for p in built.properties if p.name == name]
    if not found:
        raise ValueError(f"our model states no {name!r} here ({built.description})")
    return found[0]


def system_of(built: Built) -> OracleSystem:
    """The `OracleSystem` of a built ``loop`` model without AC."""
    if not isinstance(built.system, OracleSystem):
        raise ValueError("the twin is of the oracle-typed hormone model (no AC)")
    return built.system


class _Twin:
    """The Promela text of one module's steps, read off our system (see `promela`)."""

    def __init__(self, system: OracleSystem, mutation: str | None) -> None:
        h = system.automaton
        assert isinstance(h, Hormone)
        self.h, self.wiring, self.mutation = h, system.wiring, mutation
        truth = truth_of(system.topology)
        self.kinds = truth.oriented_types if system.oriented else truth.types
        self.mem = h.memory if h.numbers is not None else 0
        self.route = dict(system.wiring.routes)

    def send(self, m: int, port: Port, value: str) -> list[str]:
        """Module ``m`` sends ``value`` out of ``port`` (nothing where no link is)."""
        ch = self.route.get((m, int(port)))
        if ch is None:
            return []  # no link on that port: the hormone goes nowhere, as in ours
        return [f"assert(nfull(c{ch})); c{ch}!{value}, 0"]

    def in_sent(self, m: int, value: str) -> str:
        """Whether ``value`` is among the numbers module ``m`` sent last."""
        slots = range(m * self.mem, (m + 1) * self.mem)
        return " || ".join(f"sent[{j}] == {value}" for j in slots) or "false"

    def remember(self, m: int, value: str) -> list[str]:
        """``sent = (value, *sent)[:memory]`` (`Hormone._remember`)."""
        if self.h.numbers is None:
            return []
        base = m * self.mem
        shift = [f"sent[{base + j}] = sent[{base + j - 1}]" for j in range(self.mem - 1, 0, -1)]
        return [*shift, f"sent[{base}] = {value}"]

    def out_port(self, arrival: Port) -> Port:
        """Where a forwarded hormone goes (`Hormone._out_port`)."""
        if self.h.forward is Forward.ARRIVAL:
            return arrival
        if self.h.forward is Forward.OPPOSITE and arrival is Port.BACK:
            return Port.FRONT
        return Port.BACK

    def receive(self, ch: int) -> list[str]:
        """The receiving module's step on the head ``x`` of channel ``ch`` (`Hormone._receive`)."""
        dst = self.wiring.dst[ch]
        m, kind = dst.module, self.kinds[dst.module]
        if kind is not ConnectionType.FT_BK:
            return [f"isInLoop[{m}] = 0  /* {kind}: dropped */"]
        accept = [*self.remember(m, "x"), f"isInLoop[{m}] = 0"]
        if self.h.reset is Reset.RECEIPT:
            accept.append(f"notInLoopTimeout[{m}] = T")
        accept += self.send(m, self.out_port(dst.port), "x")
        if self.h.numbers is None or self.mutation == "forward-repeats":
            return accept
        return [f"if :: {self.in_sent(m, 'x')} -> skip :: else -> {'; '.join(accept)} fi"]

    def emit(self, m: int) -> list[str]:
        """A BK module's emission out of BACK, its number a nondeterministic choice."""
        if self.h.numbers is None:
            return self.send(m, Port.BACK, "0")
        options = [
            f":: !({self.in_sent(m, str(v))}) -> x = {v}" if self.h.fresh else f":: x = {v}"
            for v in range(self.h.numbers)
        ]
        return [f"if {' '.join(options)} fi", *self.remember(m, "x"), *self.send(m, Port.BACK, "x")]

    def tick(self, m: int) -> list[str]:
        """The certain part of module ``m``'s tick (`Hormone._tick`): phase and countdown."""
        body = [f"phase[{m}] = (phase[{m}] + 1) % G"]
        if self.kinds[m] is ConnectionType.FT_BK:
            body += [
                f"if :: notInLoopTimeout[{m}] > 0 -> notInLoopTimeout[{m}]-- :: else -> skip fi",
                f"if :: notInLoopTimeout[{m}] == 0 -> isInLoop[{m}] = 1 :: else -> skip fi",
            ]
        return body

    def emission(self, m: int) -> list[str]:
        """The rest of a BK module's tick: its emission when the phase is back at 0."""
        if self.kinds[m] is not ConnectionType.BK:
            return []
        return [f"if :: phase[{m}] == 0 -> {'; '.join(self.emit(m))} :: else -> skip fi"]


def _refuse(system: OracleSystem, prop: str | None, mutation: str | None) -> None:
    """Raise ValueError for a system or option the twin does not cover."""
    net = system.network
    if not isinstance(system.automaton, Hormone):
        raise ValueError("the twin is of the NOTALOOP hormone alone (oracle types, no AC)")
    if not system.wiring.static or not system.environment.quiet:
        raise ValueError("the twin has no topology changes or other environment actions")
    if net.deadline is None or net.lossy or net.duplicating or net.capacity is not None:
        raise ValueError("the twin needs a timed, reliable, unbounded FIFO network")
    if net.order.value != "fifo":
        raise ValueError("the twin's channels are FIFO")
    if prop is not None and prop not in PROPERTIES:
        raise ValueError(f"unknown property {prop!r} (have: {', '.join(PROPERTIES)})")
    if mutation is not None and mutation not in MUTATIONS:
        raise ValueError(f"unknown mutation {mutation!r} (have: {', '.join(MUTATIONS)})")


def promela(
    system: OracleSystem,
    prop: str | None = "no-false-loop",
    *,
    capacity: int | None = None,
    mutation: str | None = None,
) -> str:
    """The Promela twin of ``system`` (a static `OracleSystem` running `Hormone` on a timed,
    reliable FIFO network), asserting ``prop`` (a key of `PROPERTIES`; None asserts nothing:
    for comparing whole state spaces).

    Our channels are unbounded; the twin's hold ``capacity`` messages (default: the number of
    modules) and every send is preceded by ``assert(nfull(c))``: a run that fails it says the
    capacity was too small, not a verdict.
    """
    _refuse(system, prop, mutation)
    twin = _Twin(system, mutation)
    h, n, wiring, deadline = twin.h, system.n, system.wiring, system.network.deadline or 0
    truth = truth_of(system.topology)
    present = [ch for ch in range(wiring.channels) if ch // 2 in wiring.initial]
    flags = {
        "no-false-loop": [m for m in range(n) if not truth.in_loop[m]],
        "declares-loop": list(range(n)),
    }.get(prop or "", [])
    check = [f"assert(!({' || '.join(f'isInLoop[{m}]' for m in flags)}))"] if flags else []
    due = "D" if mutation != "late-deadline" else str(deadline + 1)  # a poll takes constants
    ready = " && ".join(f"!(c{ch}?[x, {due}])" for ch in present) or "true"
    memory = [f"byte sent[{n * twin.mem}] = {NONE};  /* last numbers sent, newest first */"]
    memory = memory if twin.mem else []  # no numbers: nothing remembered
    described = "; ".join(
        f"{m}: {twin.kinds[m]}{'' if truth.in_loop[m] else ' (off loop)'}" for m in range(n)
    )
    lines = [
        f"/* NOTALOOP loop detection on {system.topology}, D={deadline} G={h.period} "
        f"T={h.timeout} R={h.numbers} memory={h.memory}",
        f"   fresh={h.fresh} forward={h.forward.value} reset={h.reset.value} "
        f"oriented={system.oriented}; property: {PROPERTIES[prop] if prop else 'none'}"
        + (f"; MUTATION {mutation}" if mutation else ""),
        f"   types: {described}",
        "   Generated by bench/spin/loop_promela.py: edit the generator, not this file. */",
        f"#define N {n}",
        f"#define D {deadline}",
        f"#define G {h.period}",
        f"#define T {h.timeout}",
        "",
        "/* c<ch>: directed channel ch of our Wiring; entries are (number, age in ticks) */",
        *(
            f"chan c{ch} = [{capacity or n}] of {{ byte, byte }};  "
            f"/* {wiring.src[ch]} -> {wiring.dst[ch]} */"
            for ch in present
        ),
        "/* per module, with the paper's names */",
        "bit isInLoop[N];",
        "byte notInLoopTimeout[N] = T;",
        "byte phase[N];  /* ticks since start, modulo G */",
        *memory,
        "",
        "/* One tick later: every message one tick older (a full turn of the FIFO). */",
        "inline age(C) {",
        "  k = len(C);",
        "  do",
        "  :: k > 0 -> C?x, a; C!x, a + 1; k--",
        "  :: else -> break",
        "  od",
        "}",
        "",
        "active proctype system() {",
        "  byte x, a, k;  /* scratch: zeroed after every step, not part of the state */",
        "  do",
    ]
    for ch in present:
        lines += [
            f"  :: atomic {{ c{ch}?x, a ->  /* deliver {wiring.src[ch]} -> {wiring.dst[ch]} */",
            *(f"       {s};" for s in twin.receive(ch)),
            "       x = 0; a = 0",
            "     }",
        ]
    lines += [
        f"  :: atomic {{ ({ready}) ->  /* tick: no message has waited D ticks */",
        "       d_step {  /* the certain part, one transition: ages, phases, countdowns */",
        *(f"         age(c{ch});" for ch in present),
        *(f"         {s};" for m in range(n) for s in twin.tick(m)),
        "         skip",
        "       };",
        *(f"       {s};" for m in range(n) for s in twin.emission(m)),
        *(f"       {s};" for s in check),
        "       x = 0; a = 0; k = 0",
        "     }",
        "  od",
        "}",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.spin.loop_promela", description=__doc__)
    parser.add_argument("topology", help="ring:N, chain:N or a topology text")
    parser.add_argument("--protocol", default="paper", choices=READINGS, help="or a variant")
    parser.add_argument("--delay", type=int, default=1, metavar="D", help="deadline (default 1)")
    parser.add_argument("--numbers", type=int, default=2, metavar="R", help="random range R")
    parser.add_argument("--memory", type=int, default=1, metavar="K", help="numbers remembered")
    parser.add_argument("--property", default="no-false-loop", choices=tuple(PROPERTIES))
    parser.add_argument("--capacity", type=int, metavar="C", help="channel capacity (default N)")
    parser.add_argument("--mutation", choices=MUTATIONS, help="a deliberately wrong twin")
    args = parser.parse_args(argv)
    built = model(
        parse_topology(args.topology),
        args.protocol,
        delay=args.delay,
        numbers=args.numbers,
        memory=args.memory,
    )
    system = system_of(built)
    text = promela(system, args.property, capacity=args.capacity, mutation=args.mutation)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
