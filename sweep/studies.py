"""The studies a sweep can run, by registered name: their fields, figures and one cell's run.

Each `Study` runs one cell of its grid on a worker (``run(config) -> (figures, states)``)
and says which plot `sweep.report` draws. A study over something with a typed configuration
(issue 16) reads its fields from that configuration and builds every cell into it
(`sweep.configured.Configured`: the configuration's ranges and cross-field refusals are the
sweep file's); the loop studies wrap `specs.loop_sweeps`' functions, which have none, so
their fields are those functions' parameters, with the CLI's ranges:

- ``timeout-table`` (a check): `specs.loop_sweeps.smallest_timeout` for one (n, D[, G]);
- ``loop-verdicts`` (a check): what ``isInLoop`` settles to on one FRONT/BACK configuration
  under one reading (`specs.loop_sweeps.READINGS`), as ``verdicts`` counts them (the flags of
  all modules as a string of T and F, `bits`);
- ``ac-pass`` (a check): AC on one six-port configuration, a link removed
  (`specs.loop_sweeps.ac_sweep`, one configuration per cell);
- ``ringsize-sampling`` (an analysis): ``rolltrack analyze ringsize --sample RUNS --seed K``,
  a `specs.analysis_config.RingSizeAnalysisConfig` run by `specs.analyses.ringsize`
  (its ``sample`` is the sweep's ``runs``);
- ``recover`` (a sim scenario): `sim.scenarios.recover.run` of a
  `sim.scenarios.configs.RecoverConfig` (the long tests of `tests/sim/test_recover_sweep.py`
  run their grids through it too);
- ``faults`` (a sim scenario): `sim.scenarios.faults.run` of a
  `sim.scenarios.configs.FaultsConfig` (issue 26: loss rates, reboot moments and modules);
  its ``program`` is text, ``"FIELD=VALUE,..."`` (`program_fields`), the fields of the
  module program's ``ControllerConfig`` that ``sim faults --program`` sets, so one sweep
  file reruns on another program; a reboot moment outside the run is refused with the rest
  (`sim.scenarios.faults.reboot_refusal`; that check loads pybullet, once);
- ``calibrate``: spins a core for ``busy`` seconds (the scheduler's overhead; failure injection).

Heavy modules are imported inside the runs, on the worker (the configurations load without
them).
"""

from __future__ import annotations

import functools
import os
import re
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

from protocol.config import ConfigError
from sim.scenarios.configs import FaultsConfig, RecoverConfig
from specs.analysis_config import RingSizeAnalysisConfig
from sweep.configured import Configured
from sweep.errors import SweepError
from sweep.fields import Field

__all__ = [
    "READING_NAMES",
    "STUDIES",
    "Figures",
    "Study",
    "bits",
    "faults_config",
    "get",
    "program_fields",
]

Figures = tuple[dict[str, Any], int | None]
"""What a cell's run returns: its figures by column, and the states it explored (or None)."""

Plot = Literal["heatmap", "verdicts", "rates", "ac", "faults", "none"]


@dataclass(frozen=True)
class Study:
    """A registered study: what a sweep file names."""

    name: str
    kind: str
    summary: str
    fields: tuple[Field, ...]
    figures: tuple[str, ...]
    run: Callable[[Mapping[str, Any]], Figures]
    plot: Plot
    seeded: bool = False
    validate: Callable[[Mapping[str, Any]], str | None] | None = None
    """A cross-field check of one cell: the reason it is refused, or None."""
    imports: tuple[str, ...] = ()
    """Modules a worker imports before it times its first cell."""

    def field(self, name: str) -> Field | None:
        return next((f for f in self.fields if f.name == name), None)

    @property
    def columns(self) -> tuple[str, ...]:
        """The configuration columns (the seed last, when seeded)."""
        return tuple(f.name for f in self.fields) + (("seed",) if self.seeded else ())


MAX_DELAY = 8
"""The largest D a loop study takes (the findings need D <= 3; each D multiplies states)."""

READING_NAMES: dict[str, str] = {
    "paper": "paper",
    "fresh": "paper + fresh numbers",
    "fresh-oriented": "paper + fresh numbers + oriented types",
    "fixed": "fixed",
}
"""``loop-verdicts`` readings: their sweep-file names and `specs.loop_sweeps.READINGS` keys."""


@functools.cache
def _front_back(n: int) -> tuple[Any, ...]:
    from protocol.enumerate import configurations

    return tuple(configurations(n, "F,B"))


@functools.cache
def _six_port(n: int) -> tuple[Any, ...]:
    from protocol.enumerate import configurations

    return tuple(configurations(n))


def _timeout(c: Mapping[str, Any]) -> Figures:
    from specs.loop_sweeps import smallest_timeout

    row = smallest_timeout(c["modules"], c["delay"], c["period"])
    figures = {
        "used_period": row.period,
        "found": row.found,
        "formula": row.formula,
        "matches": row.found == row.formula,
        "configurations": row.configurations,
    }
    return figures, row.states


def _verdict(c: Mapping[str, Any]) -> Figures:
    from protocol.checker import explore
    from protocol.checker.timing import terminal_values
    from specs.loop import flags, hormone_system, truth_of
    from specs.loop_params import LoopParams, Reading, hormone
    from specs.loop_sweeps import READINGS, kind_of

    n, delay = c["modules"], c["delay"]
    topology = _front_back(n)[c["configuration"]]
    options = dict(READINGS[READING_NAMES[c["reading"]]])
    oriented = bool(options.pop("oriented", False))
    params = LoopParams.smallest(n, delay=delay)
    system = hormone_system(
        topology, hormone(Reading.PAPER, params, **options), delay=delay, oriented=oriented
    )
    # What the state space settles to needs its edges, not the loop properties: deciding them
    # (labels on every state, two searches for fair components) cost more than half a cell.
    exploration = explore(system, (), edges=True)
    settles = terminal_values(exploration, flags)
    truth = truth_of(topology).in_loop
    figures = {
        "topology": str(topology),
        "kind": kind_of(topology),
        "truth": bits(truth),
        "settles_to": "|".join(sorted(bits(v) for v in settles)),
        "right": settles == {truth},
    }
    return figures, len(exploration.graph)


def bits(flags: object) -> str:
    """Every module's ``isInLoop`` (a tuple of booleans) as one letter, module 0 first: ``T``
    true, ``F`` false (``truth`` and each value ``settles_to`` lists, ``|`` between them).

    >>> bits((True, False, False))
    'TFF'
    """
    if not isinstance(flags, tuple):
        raise TypeError(f"isInLoop flags are a tuple, got {flags!r}")
    return "".join("T" if flag else "F" for flag in flags)


def _ac(c: Mapping[str, Any]) -> Figures:
    from protocol.checker import check
    from protocol.checker.timing import settling_time
    from specs.loop import AC_KINDS, AC_TYPES, ac_properties, ac_system
    from specs.loop_params import Reading
    from specs.loop_params import adaptive_communication as make_ac

    topology = _six_port(c["modules"])[c["configuration"]]
    reading = Reading.FIXED if c["oriented"] else Reading.PAPER
    ac = make_ac(reading, period=c["period"], delay=c["delay"], window=c["window"])
    system = ac_system(topology, ac, delay=c["delay"], changes=1 if topology.links else 0)
    result = check(system, ac_properties(ac))
    worst: int | None = 0
    for name in (AC_TYPES, AC_KINDS):
        bound = settling_time(result.exploration, name).bound  # type: ignore[arg-type]
        worst = None if bound is None or worst is None else max(worst, bound)
    figures = {"topology": str(topology), "settled": bool(result.ok), "worst": worst}
    return figures, result.states


_RINGSIZE = Configured(RingSizeAnalysisConfig, renamed={"runs": "sample"})
_RECOVER = Configured(RecoverConfig)


def _ringsize(c: Mapping[str, Any]) -> Figures:
    from specs.analyses import ringsize
    from specs.ringsize_sampling import ErrorSample

    e = ringsize(_RINGSIZE.build(c))
    assert isinstance(e, ErrorSample)  # sample is given: the sampled estimate
    low, high = e.interval
    figures = {
        "wrong": e.wrong,
        "estimate": e.estimate,
        "low": low,
        "high": high,
        "mean_steps": e.mean_steps,
    }
    return figures, None


def _recover(c: Mapping[str, Any]) -> Figures:
    from sim.scenarios.recover import run

    result = run(_RECOVER.build(c)).to_json()
    return {name: result.get(source) for name, source in _RECOVER_FIGURES.items()}, None


_RECOVER_FIGURES = {
    "success": "success",
    "elected": "elected",
    "led_by": "leader",
    "plan": "table",
    "used_torque": "torque",
    "terminated": "terminated",
    "time_to_stand": "time_to_stand",
    "time_to_roll": "time_to_roll",
    "final_tilt": "final_tilt",
    "toppled": "toppled",
    "tracking_error": "tracking_error",
    "overlaps": "overlaps",
    "idle_relapses": "idle_relapses",
    "real_time_factor": "real_time_factor",
}
"""The recover study's figures, by column, and the `RecoverResult` field each is: the module
that led, the plan and the joint torque actually used (the configuration's ``leader``,
``table`` and ``torque`` may be None: elected, or the default), the times (``terminated``:
the leader's sequence ended), and what the findings check beside success (the loop's tilt at
the end, when it toppled, the worst joint lag, ramps overtaken, relapses to IDLE, the
real-time factor)."""


_FAULTS = Configured(FaultsConfig, renamed={"bound": "seconds"})
"""``bound`` is the configuration's ``seconds``: a results file's ``seconds`` is a cell's
wall time (`sweep.store.TAIL`)."""


def program_fields(text: object) -> dict[str, int | bool] | None:
    """The ``program`` text of a ``faults`` cell as `ControllerConfig` fields (None: none).

    >>> program_fields("epochs=true, probe_window=9")
    {'epochs': True, 'probe_window': 9}
    >>> program_fields(None) is None and program_fields("") is None
    True
    >>> program_fields("window")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    protocol.config.ConfigError: program takes FIELD=VALUE,... (...), got 'window'
    """
    if text is None or (isinstance(text, str) and not text.strip()):
        return None
    if not isinstance(text, str):
        raise ConfigError(f"program takes FIELD=VALUE,... as text, got {text!r}")
    fields: dict[str, int | bool] = {}
    for item in text.split(","):
        name, sep, raw = (part.strip() for part in item.partition("="))
        value: int | bool | None = None
        if raw.lower() in ("true", "false"):
            value = raw.lower() == "true"
        elif re.fullmatch(r"[+-]?\d+", raw):
            value = int(raw)
        if not sep or not name.isidentifier() or value is None or name in fields:
            raise ConfigError(
                f"program takes FIELD=VALUE,... (an integer or true/false), got {item.strip()!r}"
            )
        fields[name] = value
    return fields


def faults_config(c: Mapping[str, Any]) -> FaultsConfig:
    """The `FaultsConfig` of a ``faults`` cell (its ``program`` text read, ``bound`` as
    ``seconds``); `ConfigError` naming the sweep's field when it is refused."""
    return _FAULTS.build({**c, "program": program_fields(c.get("program"))})


def _faults_refusal(c: Mapping[str, Any]) -> str | None:
    from sim.scenarios.faults import fault_setup, reboot_refusal

    try:
        config = faults_config(c)
        refused = reboot_refusal(config, fault_setup(config))  # the program's fields, too
    except ConfigError as err:
        refused = str(err)
    return None if refused is None else refused.replace("`seconds`", "bound").replace("`", "")


def _faults(c: Mapping[str, Any]) -> Figures:
    from sim.scenarios.faults import run

    result = run(faults_config(c))
    data = result.to_json()
    data["recover"] = result.recover.to_json()
    figures = {name: data.get(source) for name, source in _FAULTS_FIGURES.items()}
    for name, source in _FAULTS_RECOVER.items():
        figures[name] = data["recover"].get(source)
    figures["leaders_after"] = "|".join(map(str, result.leaders_after)) or None
    figures["messages_by_layer"] = (
        ";".join(f"{k}:{v}" for k, v in result.messages_by_layer.items()) or None
    )
    return figures, None


_FAULTS_FIGURES = {
    "success": "success",
    "stood": "stood",
    "fired": "fired",
    "rebooted": "module",
    "led_before": "led_before",
    "leaders_after": "leaders_after",
    "stood_at": "stood_at",
    "stand_after_fault": "stand_after_fault",
    "rolled_at": "rolled_at",
    "run_seconds": "run_seconds",
    "messages_sent": "messages_sent",
    "messages_by_layer": "messages_by_layer",
    "messages_total": "messages_total",
    "relapses": "relapses",
    "relapses_after": "relapses_after",
    "retransmissions": "retransmissions",
    "as_claimed": "as_claimed",
}
"""The faults study's figures from the `sim.scenarios.faults.FaultResult` field each is (the
module rebooted, the leader before the fault and the modules leading at the end as ``1|3``,
the times from power-up, ``stand_after_fault`` from the fault, the messages sent until the
loop stood after it and by layer as ``ac:8682;recovery:63``, whether the checker's claim held)."""
_FAULTS_RECOVER = {
    "terminated": "terminated",
    "final_tilt": "final_tilt",
    "toppled": "toppled",
    "messages_lost": "messages_lost",
    "used_torque": "torque",
    "real_time_factor": "real_time_factor",
}
"""Figures from the run's `sim.scenarios.recover.RecoverResult`."""


def _calibrate(c: Mapping[str, Any]) -> Figures:
    from protocol.guard import checkpoint

    if c["fail"]:
        raise RuntimeError(f"calibrate cell {c['index']} fails as asked")
    start = time.perf_counter()
    spins = 0
    while time.perf_counter() - start < c["busy"]:
        spins += 1
        if spins % 1000 == 0:
            checkpoint(spins, unit="spins")
    return {"value": c["index"] * c["index"], "pid": os.getpid()}, spins


def _n_fb(c: Mapping[str, Any]) -> int:
    return len(_front_back(c["modules"]))


def _n_six(c: Mapping[str, Any]) -> int:
    return len(_six_port(c["modules"]))


_MODULES_FB = Field(
    "modules",
    "int",
    "modules of the FRONT/BACK configurations",
    low=2,
    high=10,
    why="10 modules have 590 configurations; beyond, a cell takes days",
)
_DELAY = Field(
    "delay",
    "int",
    "delivery deadline D (each hop takes 0 to D ticks)",
    low=1,
    high=MAX_DELAY,
    why="the findings need D <= 3 and each D multiplies the states",
)

STUDIES: dict[str, Study] = {
    s.name: s
    for s in (
        Study(
            "timeout-table",
            "check",
            "the smallest timeout T with no false loop over every FRONT/BACK configuration",
            (
                _MODULES_FB,
                _DELAY,
                Field(
                    "period",
                    "int",
                    "hormone period G",
                    low=1,
                    high=10_000,
                    words={"smallest": None},
                    default=None,
                ),
            ),
            ("used_period", "found", "formula", "matches", "configurations"),
            _timeout,
            "heatmap",
            imports=("specs.loop_sweeps",),
        ),
        Study(
            "loop-verdicts",
            "check",
            "what isInLoop settles to on one FRONT/BACK configuration under one reading",
            (
                _MODULES_FB,
                _DELAY,
                Field(
                    "reading", "choice", "paper, or the fixes added", choices=tuple(READING_NAMES)
                ),
                Field(
                    "configuration",
                    "index",
                    "a FRONT/BACK configuration, in enumeration order",
                    default="all",
                    count=_n_fb,
                ),
            ),
            ("topology", "kind", "truth", "settles_to", "right"),
            _verdict,
            "verdicts",
            imports=("specs.loop_sweeps",),
        ),
        Study(
            "ac-pass",
            "check",
            "AC on one six-port configuration, a link removed: settles, and within how long",
            (
                Field(
                    "modules",
                    "int",
                    "modules",
                    low=1,
                    high=3,
                    why="AC is port-separable: two modules cover every size, three are the "
                    "brute-force check (5,050 configurations)",
                ),
                Field("period", "int", "AC period P", low=1, high=10_000),
                _DELAY,
                Field(
                    "window",
                    "int",
                    "AC window W",
                    low=1,
                    high=10_000,
                    words={"default": None},
                    default=None,
                ),
                Field("oriented", "bool", "the orientation fix", default=False),
                Field(
                    "configuration",
                    "index",
                    "a six-port configuration, in enumeration order",
                    default="all",
                    count=_n_six,
                ),
            ),
            ("topology", "settled", "worst"),
            _ac,
            "ac",
            imports=("specs.loop_sweeps",),
        ),
        Study(
            "ringsize-sampling",
            "analysis",
            "P(the final ring-size estimate is wrong), from seeded random runs",
            (
                _RINGSIZE.field("modules"),
                _RINGSIZE.field("ids"),
                _RINGSIZE.field("runs", help="seeded random runs per cell", required=True),
            ),
            ("wrong", "estimate", "low", "high", "mean_steps"),
            _ringsize,
            "rates",
            seeded=True,
            validate=_RINGSIZE.refusal,
            imports=("specs.analyses", "specs.ringsize_sampling"),
        ),
        Study(
            "recover",
            "sim scenario",
            "a loop lying flat stood up by the module program in pybullet",
            (
                _RECOVER.field("modules"),
                _RECOVER.field("table", words={"default": None}),
                _RECOVER.field("side"),
                _RECOVER.field(
                    "leader",
                    help="the oracle's leader, or elected",
                    words={"elected": None},
                    count=lambda c: int(c["modules"]),
                ),
                _RECOVER.field("torque", words={"default": None}),
                _RECOVER.field("one_table"),
            ),
            tuple(_RECOVER_FIGURES),
            _recover,
            "rates",
            seeded=True,
            validate=_RECOVER.refusal,
            imports=("sim.scenarios.recover",),
        ),
        Study(
            "faults",
            "sim scenario",
            "a recovery with one fault (loss, a reboot at a moment) in pybullet: stood and rolled?",
            (
                _FAULTS.field("modules"),
                _FAULTS.field("table", words={"default": None}),
                _FAULTS.field("side"),
                _FAULTS.field("fault", required=True),
                _FAULTS.field("loss"),
                _FAULTS.field("at", words={"default": None}),
                _FAULTS.field("victim", words={"default": None}),
                _FAULTS.field(
                    "leader",
                    help="the oracle's leader, or elected",
                    words={"elected": None},
                    count=lambda c: int(c["modules"]),
                ),
                _FAULTS.field("torque", words={"default": None}),
                _FAULTS.field("bound", words={"default": None}),
                Field(
                    "program",
                    "text",
                    "fields of the module program's ControllerConfig, FIELD=VALUE,... "
                    '(e.g. "probe_window=9"; default: none)',
                    default=None,
                ),
            ),
            (*_FAULTS_FIGURES, *_FAULTS_RECOVER),
            _faults,
            "faults",
            seeded=True,
            validate=_faults_refusal,
            imports=("sim.scenarios.faults",),
        ),
        Study(
            "calibrate",
            "calibration",
            "spin one core for some seconds: the scheduler's overhead per cell",
            (
                Field("busy", "float", "busy seconds per cell", low=0, high=600),
                Field("index", "int", "a cell number", low=0, high=1_000_000),
                Field("fail", "bool", "raise instead (a failing cell)", default=False),
            ),
            ("value", "pid"),
            _calibrate,
            "none",
        ),
    )
}
"""Every study, by the name a sweep file gives."""


def get(name: object) -> Study:
    """The study named ``name``, or a one-line refusal listing them."""
    if not isinstance(name, str) or name not in STUDIES:
        raise SweepError(f"unknown study {name!r} (studies: {', '.join(STUDIES)})")
    return STUDIES[name]
