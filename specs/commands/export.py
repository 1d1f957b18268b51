"""``rolltrack export STUDY``: a model behind an exact finding, written for PRISM, Storm, Graphviz.

    rolltrack export election -n 3 --ids 2 --format drn --out election.drn
    rolltrack export ringsize -n 3 --ids 2 --links unordered --format prism --out ringsize
    rolltrack export loop --numbers 3 --storm

``--format drn`` (Storm's explicit format, exact fractions; the default), ``prism`` (``.tra``,
``.sta``, ``.lab`` and one ``.<reward>.trew`` per reward model, beside ``--out``), ``dot``
or ``json``; without ``--out`` a single-file format goes to stdout. ``--storm`` asks Storm
(the optional ``stormpy``) every question the study states and prints its answer beside
ours; exit 1 if any differs. The studies are `specs.export`'s.

Each study's flags are generated from its configuration (`specs.export_config`), the output
flags from `Output`; ``--config FILE`` reads the study's configuration from a file (flags
typed beside it win) and ``--save-config FILE`` writes it (``study`` and the fields).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

from protocol.checker.export import ExportError, to_dot, to_drn, to_json, to_prism
from protocol.checker.storm import StormError
from protocol.commands.guard import check_outputs
from protocol.commands.options import config_from, save_config
from protocol.config import Config, ConfigError, option
from specs.commands.studies import add_study, study_config
from specs.export_config import EXPORTS, ExportConfig

__all__ = ["INPUT_ERRORS", "Output", "register"]

INPUT_ERRORS: tuple[type[Exception], ...] = (ExportError, StormError, ConfigError)

FORMATS = ("drn", "prism", "dot", "json")

_HELP = {
    "election": "Itai-Rodeh election: rounds, P(within L rounds)",
    "ringsize": "Itai-Rodeh ring size: P(final estimate wrong)",
    "loop": "NOTALOOP on a chain of 3: a false loop, how soon",
    "recovery": "recovery under random loss: expected ticks",
}


@dataclass(frozen=True, kw_only=True)
class Output(Config):
    """Where and how ``export`` writes the model (not part of the study's configuration)."""

    format: str = option(
        "drn",
        "drn (Storm, exact), prism (.tra .sta .lab .trew beside --out), dot or json",
        choices=FORMATS,
    )
    out: Path | None = option(  # noqa: RUF009 (a Path is immutable)
        None, "file (prism: the base name of its files)", metavar="PATH"
    )
    storm: bool = option(False, "check every number with Storm")

    def validate(self) -> None:
        if self.format == "prism" and self.out is None:
            raise ConfigError("format prism writes several files: give `out` BASE")

    def files(self) -> list[Path]:
        """The files the format writes (none: stdout), checked before the model is built."""
        out = self.out
        if out is None:
            return []
        if self.format == "prism":
            return [out.with_name(out.name + s) for s in (".tra", ".sta", ".lab")]
        return [out]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "export",
        help="write a model behind an exact finding for PRISM, Storm or Graphviz",
        description="Write the explored Markov chain or MDP of a study, with labels for its "
        "targets and reward models for what it counts; --storm checks our numbers with Storm.",
    )
    studies = p.add_subparsers(dest="study", metavar="STUDY", parser_class=type(p))
    studies.required = True
    for name, cls in EXPORTS.configs.items():
        s = studies.add_parser(name, help=_HELP[name])
        add_study(s, cls, Output)
        s.set_defaults(handler=_export)


def _export(args: argparse.Namespace) -> int:
    from specs.export import compare, study_of

    config = study_config(EXPORTS, args.study, args)
    assert isinstance(config, ExportConfig)
    output = config_from(Output, args)
    save = getattr(args, "save_config", None)
    check_outputs([*(("--out", path) for path in output.files()), ("--save-config", save)])
    study = study_of(config)
    model, out = study.model, output.out
    if output.format == "prism":
        assert out is not None  # Output.validate
        files = to_prism(model)
        for suffix, text in files.items():
            out.with_name(out.name + suffix).write_text(text)
        written = ", ".join(out.name + s for s in files)
    else:
        writer = {"drn": lambda m: to_drn(m, study.title), "dot": to_dot, "json": to_json}
        text = writer[output.format](model)
        if out is None:
            sys.stdout.write(text)
            written = "stdout"
        else:
            out.write_text(text)
            written = str(out)
    save_config(save, EXPORTS.record(config))
    kind = "Markov chain" if model.is_dtmc else "MDP"
    say = sys.stderr if out is None and output.format != "prism" else sys.stdout
    print(
        f"{study.title}: {kind}, {model.states:,} states, {model.choices:,} choices, "
        f"{model.transitions:,} transitions -> {written}",
        file=say,
    )
    if not output.storm:
        return 0
    differ = 0
    for query, theirs, agrees in compare(study):
        differ += not agrees
        mark = "=" if agrees else "DIFFERS"
        print(f"{query.name}: ours {query.ours}, Storm {theirs}  {mark}", file=say)
    print(f"Storm agrees on {len(study.queries) - differ} of {len(study.queries)}", file=say)
    return 1 if differ else 0
