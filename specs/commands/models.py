"""A registered model's flags, generated from its configuration, and the model they build.

``rolltrack check``, ``simulate`` and ``replay`` build models the same way: the common fields
(`specs.config.ModelConfig`) and the model's own, one flag each (`add_model_options`), read
back into the model's configuration (`model_config`) and built by `specs.registry.build`.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from protocol.commands.guard import read_text
from protocol.commands.options import add_options, config_from
from specs.config import ModelConfig
from specs.registry import Built, ModelSpec, build

__all__ = ["add_model_options", "build_model", "model_config"]


def add_model_options(parser: argparse.ArgumentParser, spec: ModelSpec) -> None:
    """The flags of ``spec``'s configuration (``--variant`` only if it has variants)."""
    add_options(
        parser,
        spec.config,
        skip=() if spec.variants else ("variant",),
        choices={"variant": spec.variants},
    )


def model_config(
    args: argparse.Namespace, spec: ModelSpec, base: Mapping[str, Any] | None = None
) -> ModelConfig:
    """The configuration typed on the command line (over ``base``, from a ``--config`` file:
    what was typed wins); ``--topology -`` reads standard input."""
    given = getattr(args, "given_flags", None) if base is not None else None
    config = config_from(spec.config, args, base=base, given=given)
    if config.topology == "-":
        config = replace(config, topology=read_text(config.topology, "--topology"))
    return config


def build_model(
    args: argparse.Namespace, command: str = "check", base: Mapping[str, Any] | None = None
) -> Built:
    """The model of a ``check``/``simulate`` command line (``args.spec``), built and checked
    for flags it ignores (``command`` words the refusals)."""
    config = model_config(args, args.spec, base)
    args.model_config = config
    return build(args.spec, config, command=command, max_states=getattr(args, "max_states", None))
