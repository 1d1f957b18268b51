"""The configurations every checkable model shares: where it runs, and how it is checked.

- `ModelConfig`: the fields every model takes (size, topology, links, a known-buggy variant);
  each model's configuration derives from it and adds its own (`specs.loop_models.LoopConfig`,
  `specs.election.ElectionConfig`, ...). A field left at ``None`` takes the model's default.
- `CheckConfig`: the checker run (reductions, limits, safety only).

A model by name with its configuration and the check is a run (`specs.run.RunConfig`).

`network_of` and `topology_of` turn the text fields into the objects models are built on.

Examples
--------
>>> ModelConfig(modules=3, delay=2).to_mapping()
{'modules': 3, 'delay': 2}
>>> network_of(ModelConfig(delay=2)).deadline
2
>>> ModelConfig(delay=99)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
protocol.config.ConfigError: delay must be at most 64 (a message in flight carries its age, ...
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from protocol.checker.bfs import CORE, STORE
from protocol.checker.frontier import CORES
from protocol.checker.parallel import MAX_WORKERS
from protocol.checker.properties import Property
from protocol.checker.store import STORES
from protocol.config import Config, ConfigError, dump_toml, option
from protocol.network import Network, NetworkError
from protocol.topology import Topology

__all__ = [
    "MAX_DEADLINE",
    "MAX_TICKS",
    "CheckConfig",
    "ConfigError",
    "ModelConfig",
    "SpecError",
    "dump_toml",
    "network_of",
    "topology_of",
]

MAX_DEADLINE = 64
"""The largest delivery deadline D: a message in flight carries its age, 0..D."""

MAX_TICKS = 10_000
"""The largest timer a model takes (periods, timeouts, windows), in ticks."""


class SpecError(ValueError):
    """An unknown model or variant, or options a model cannot take."""


_LATE = "a message in flight carries its age, and the findings need D <= 3"


@dataclass(frozen=True, kw_only=True)
class ModelConfig(Config):
    """The fields every model takes; ``None`` is the model's own choice."""

    modules: int | None = option(
        None,
        "ring or chain size (default: the model's; with --topology, its size)",
        short="-n",
        metavar="N",
    )
    topology: str | None = option(
        None, 'a topology such as "0.B-1.F 1.B-2.F" (or its JSON)', metavar="TEXT"
    )
    delay: int | None = option(
        None,
        "discrete time with delivery deadline D",
        metavar="D",
        low=0,
        high=MAX_DEADLINE,
        why=_LATE,
    )
    network: str | None = option(
        None,
        "fifo | unordered, plus lossy, dup, drop-on-full, capacity=K, deadline=D",
        metavar="SPEC",
    )
    variant: str | None = option(None, "a known-buggy variant to run instead")

    @property
    def n(self) -> int:
        """``modules``, resolved (`specs.registry.build` fills in the model's default)."""
        if self.modules is None:
            raise ConfigError("modules is not resolved: build the model with specs.build")
        return self.modules


@dataclass(frozen=True, kw_only=True)
class CheckConfig(Config):
    """How a model is checked: reductions, limits, and which properties."""

    symmetry: bool = option(False, "reduce by the topology's automorphisms")
    reduction: str = option(
        "none",
        "por: partial-order reduction (safety only: refused with liveness properties)",
        choices=("none", "por"),
    )
    safety_only: bool = option(False, "check only the always, sometimes and deadlock properties")
    store: str = option(
        STORE,
        "where visited states are kept: flat (one byte array, ~46 B a state) or object (a dict)",
        choices=STORES,
    )
    core: str = option(
        CORE,
        "how states are expanded: numpy (a run of states as arrays: plain untimed FIFO systems, "
        "safety only), python (one at a time), auto (numpy where it applies)",
        choices=CORES,
    )
    workers: int = option(
        1,
        "worker processes of the search, states partitioned by hash (safety properties only)",
        low=1,
        high=MAX_WORKERS,
        metavar="K",
    )
    properties: tuple[str, ...] | None = option(
        None,
        "check only the property NAME (repeatable; default: every property of the model)",
        flag="--property",
        metavar="NAME",
    )
    max_states: int | None = option(None, "stop beyond K states", low=1, metavar="K")
    max_seconds: float | None = option(None, "stop beyond S seconds", metavar="S")
    max_memory: float | None = option(
        None,
        "stop with a partial report beyond MB of memory (default: 80%% of the machine's)",
        low=1,
        metavar="MB",
    )

    def validate(self) -> None:
        if self.max_seconds is not None and not self.max_seconds > 0:
            raise ConfigError(f"max_seconds must be positive, got {self.max_seconds}")
        if self.properties is not None and not self.properties:
            raise ConfigError("properties must name at least one property (or be left out)")

    def select(self, properties: Sequence[Property], *, model: str = "the model") -> list[Property]:
        """The properties this check decides, of a model's ``properties`` (in their order):
        the named ones when ``properties`` is set, the safety ones under ``safety_only``.

        A name the model does not have is refused with the names it has, and so is a named
        liveness property under ``safety_only`` (it would be dropped without a word)."""
        chosen = list(properties)
        if self.properties is not None:
            have = {p.name for p in chosen}
            unknown = [name for name in self.properties if name not in have]
            if unknown:
                names = ", ".join(repr(p.name) for p in chosen)
                raise ConfigError(
                    f"properties names {unknown[0]!r}, which {model} does not have "
                    f"(its properties: {names})"
                )
            wanted = set(self.properties)
            chosen = [p for p in chosen if p.name in wanted]
        if self.safety_only:
            live = [p.name for p in chosen if p.kind.liveness]
            if self.properties is not None and live:
                raise ConfigError(
                    f"properties names {live[0]!r}, a liveness property, and `safety_only` "
                    "checks none"
                )
            chosen = [p for p in chosen if not p.kind.liveness]
        return chosen


def network_of(config: ModelConfig, default: Network | None = None) -> Network:
    """The network of ``config.network`` (over ``default``) with ``delay`` as its deadline."""
    text = config.network or "fifo"
    net = Network.parse(text) if text != "fifo" or default is None else default
    if net.deadline is not None and net.deadline > MAX_DEADLINE:
        raise NetworkError(
            f"`network` deadline must be at most {MAX_DEADLINE} ({_LATE}), got {net.deadline:,}"
        )
    if config.delay is not None:
        if text != "fifo" and net.deadline not in (None, config.delay):
            raise NetworkError(
                f"`delay` {config.delay} and `network` deadline={net.deadline} disagree"
            )
        net = replace(net, deadline=config.delay)
    return net


def topology_of(config: ModelConfig, default: Topology) -> Topology:
    """``config.topology`` when given, else ``default`` (sizes checked by `specs.build`)."""
    text = config.topology
    if text is None:
        return default
    return parse_topology(text)


def parse_topology(text: str) -> Topology:
    """A topology's text (``"0.B-1.F ..."``) or JSON, with a line naming what is wrong."""
    if not text.strip():
        raise SpecError("`topology` is empty")
    if text.lstrip().startswith("{"):
        return Topology.from_json(text)
    return Topology.parse(text, multi=True)
