"""Checkable models registered by name: a protocol on a topology, with its named properties.

Each `ModelSpec` names its typed configuration (a `specs.config.ModelConfig`) and a builder
from that configuration to a `Built` (the model and the properties); `build` is the one way
to a model, from Python as from ``rolltrack check NAME`` (whose flags are generated from the
configuration), so both check the same properties. Registration is explicit: each module
that defines models hands them to `register`, and `models` imports `MODEL_MODULES` (a fixed
list, in the order ``rolltrack check --help`` shows them) before answering.

Examples
--------
>>> from specs.loop_models import LoopConfig
>>> built = build("loop", LoopConfig(modules=3, protocol="fixed"))
>>> built.system.n, [p.name for p in built.properties][:1]
(3, ['no false loop once settled'])
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from protocol.checker.properties import Property
from protocol.commands.guard import cap
from protocol.network import Network
from protocol.system import System
from specs.config import ModelConfig, SpecError, network_of, parse_topology

__all__ = [
    "MAX_STATES",
    "MODEL_MODULES",
    "Built",
    "ModelSpec",
    "SpecError",
    "build",
    "draws_fit",
    "get",
    "models",
    "register",
    "require_affordable",
]

MAX_STATES = 1_000_000
"""Default state budget of the randomised models' guard (`require_affordable`)."""

MODEL_MODULES: tuple[str, ...] = (
    "specs.toys",
    "specs.loop_models",
    "specs.ringsize",
    "specs.election",
    "specs.recovery",
    "specs.controller",
)
"""Modules whose import registers models, in the order ``rolltrack check --help`` lists them."""


def draws_fit(n: int, ids: int, max_states: int | None) -> bool:
    """Whether the first draws of ``n`` modules from ``1..ids`` fit in ``max_states`` (default
    `MAX_STATES`): every module draws at once, so even up to rotation there are at least
    ``ids^n / n`` distinct states, and building them would exhaust memory before any budget
    is checked (`require_affordable` refuses them)."""
    import math

    budget = max(max_states if max_states is not None else MAX_STATES, 1)
    return not (n >= 1 and ids >= 1 and n * math.log(ids) > math.log(budget * n))


def require_affordable(n: int, ids: int, max_states: int | None) -> None:
    """Refuse before exploring when ``n`` modules drawing from ``1..ids`` outgrow the budget
    (`draws_fit`)."""
    budget = max(max_states if max_states is not None else MAX_STATES, 1)
    if not draws_fit(n, ids, max_states):
        raise SpecError(
            f"{n} modules drawing from 1..{ids} give {ids}^{n} first draws, more than "
            f"`max_states` {budget:,} allows; choose a smaller ring or id range"
        )


@dataclass
class Built:
    """A model ready to check: the system, its properties, and a line saying what it is."""

    system: System
    properties: list[Property]
    description: str = ""


@dataclass(frozen=True)
class ModelSpec:
    """A named, checkable model."""

    name: str
    summary: str
    build: Callable[[Any], Built]
    """The builder, from a resolved configuration of type ``config`` (use `build`)."""
    config: type[ModelConfig] = ModelConfig
    """The model's configuration: the common fields and its own."""
    draws: Callable[[Any], tuple[int, int]] | None = None
    """For randomised models: the modules and the id range of the first draws, refused
    before building when they outgrow the state budget (`require_affordable`)."""
    variants: tuple[str, ...] = field(default=())
    default_modules: int = 3
    min_modules: int = 1
    max_modules: int = 12
    """The largest ``--modules`` (or ``--topology`` size) checked; larger ones are refused up
    front, with ``too_big`` as the reason (state spaces grow exponentially with the modules)."""
    too_big: str = "states grow exponentially with the modules: beyond, they do not fit in memory"


_REGISTRY: dict[str, ModelSpec] = {}


def register(spec: ModelSpec) -> ModelSpec:
    """Add ``spec`` to the registry (a later spec of the same name replaces it)."""
    _REGISTRY[spec.name] = spec
    return spec


def models() -> dict[str, ModelSpec]:
    """Every registered model, importing the defining modules first."""
    for name in MODEL_MODULES:
        importlib.import_module(name)
    return dict(_REGISTRY)


def get(name: str) -> ModelSpec:
    found = models().get(name)
    if found is None:
        raise SpecError(f"unknown model {name!r} (models: {', '.join(models())})")
    return found


def build(
    name: str | ModelSpec,
    config: ModelConfig | None = None,
    *,
    command: str = "check",
    max_states: int | None = None,
) -> Built:
    """The model ``name`` configured by ``config`` (its defaults if None), with its properties.

    The size is checked against the model's range and the topology's, the configuration is
    resolved (``modules`` at the model's default) and built; then every field that was set but
    the built model does not use (a ``modules``, ``topology``, ``network`` or ``delay`` it
    fixes itself) is refused, so nothing asked for is silently ignored.
    """
    spec = name if isinstance(name, ModelSpec) else get(name)
    config = spec.config() if config is None else config
    if not isinstance(config, spec.config):
        raise SpecError(
            f"{spec.name} takes a {spec.config.__name__}, not a {type(config).__name__}"
        )
    if config.variant is not None and config.variant not in spec.variants:
        known = ", ".join(spec.variants) or "none"
        raise SpecError(f"{spec.name} has no variant {config.variant!r} (variants: {known})")
    n = spec.default_modules if config.modules is None else config.modules
    cap("`modules`", n, low=spec.min_modules, high=spec.max_modules, why=spec.too_big)
    topology = None if config.topology is None else parse_topology(config.topology)
    if topology is not None:
        cap("`topology` size", topology.modules, high=spec.max_modules, why=spec.too_big)
        if config.modules is not None and config.modules != topology.modules:
            raise SpecError(
                f"`modules` {config.modules} but `topology` has {topology.modules} modules "
                f"(prefix it with n={config.modules} to add unlinked ones)"
            )
    network_of(config)  # the links' text is valid even for models that fix their own
    resolved = replace(config, modules=n)
    if spec.draws is not None:
        require_affordable(*spec.draws(resolved), max_states)
    built: Built = spec.build(resolved)
    _honoured(f"{command} {spec.name}", config, built, topology)
    return built


def _honoured(name: str, config: ModelConfig, built: Built, topology: Any) -> None:
    """Refuse a ``modules``, ``topology``, ``network`` or ``delay`` the built model ignores."""
    system = built.system
    if config.modules is not None and system.n != config.modules:
        raise SpecError(f"{name} runs {system.n} modules: it takes no `modules` {config.modules}")
    if topology is not None and system.topology != topology:
        raise SpecError(f"{name} runs on {system.topology}: it takes no `topology`")
    asked: dict[str, Any] = {}
    if config.network is not None:
        parsed, default = Network.parse(config.network), Network()
        asked = {f: getattr(parsed, f) for f in default.__dataclass_fields__}
        asked = {f: v for f, v in asked.items() if v != getattr(default, f)}
    if config.delay is not None:
        asked["deadline"] = config.delay
    for field_name, value in asked.items():
        if getattr(system.network, field_name) != value:
            by_delay = field_name == "deadline" and config.delay is not None
            flag = f"`delay` {config.delay}" if by_delay else f"`network` {config.network}"
            raise SpecError(
                f"{name} fixes its own links ({_describe(system.network)}): it does not take {flag}"
            )


def _describe(net: Network) -> str:
    words = [net.order.value] + [
        w for w, on in (("lossy", net.lossy), ("dup", net.duplicating)) if on
    ]
    if net.capacity is not None:
        words.append(f"capacity={net.capacity}")
    if net.deadline is not None:
        words.append(f"deadline={net.deadline}")
    return ",".join(words)
