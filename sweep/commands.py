"""``rolltrack sweep run|report|studies``: sweep files on Dask, their tables and plots.

``sweep run SWEEP.toml [--scheduler ADDRESS] [--workers K] [--out DIR]`` runs the cells not yet
in ``DIR/results.csv`` (default ``out/sweeps/<file name>``) on a ``LocalCluster`` of K worker
processes (default 2; 0 runs them one by one in this process, without Dask) or on the
scheduler at ADDRESS. Progress on stderr; a summary on stdout. Exit 0 when every cell has an
answer, 3 when some were stopped by their limits (now, or in an earlier run under the same
limits), 4 when some failed (the ``error`` column says why), 130 on Ctrl-C (the file keeps
every finished cell; run again to resume). A bad sweep file is one line naming the field,
exit 2, before any cell runs.

``sweep report OUT [--plot FILE]`` prints the study's table and draws its plot (default
``OUT/plot.png``). ``sweep studies`` lists the studies and their fields.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from protocol.commands.guard import cap, check_output_folder, check_outputs, given, refuse_together
from sim.errors import EXIT_INTERNAL, EXIT_OK, EXIT_STOPPED
from sweep.errors import SweepError

__all__ = ["INPUT_ERRORS", "MAX_WORKERS", "register"]

INPUT_ERRORS: tuple[type[Exception], ...] = (SweepError,)

MAX_WORKERS = 64
"""The most local worker processes (each is a Python process of ~100 MB)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a sweep file's cells on Dask; report its table and plot",
        description="Sweeps: a study over a grid of configurations, one Dask task per cell, "
        "streamed to a results file and resumable.",
    )
    cmds = p.add_subparsers(dest="sweep_command", metavar="COMMAND", parser_class=type(p))
    cmds.required = True
    run = cmds.add_parser(
        "run",
        help="run the cells not yet in the output",
        description="Run the cells of SWEEP.toml not yet answered in --out.",
    )
    run.add_argument("sweep", type=Path, metavar="SWEEP.toml")
    run.add_argument(
        "--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:8786)"
    )
    run.add_argument(
        "--workers",
        type=int,
        default=2,
        metavar="K",
        help="local worker processes (default 2; 0: one by one in this process, no Dask)",
    )
    run.add_argument(
        "--out", type=Path, metavar="DIR", help="output folder (default out/sweeps/NAME)"
    )
    run.set_defaults(handler=_run)
    report = cmds.add_parser(
        "report",
        help="print a sweep's table and draw its plot",
        description="Print the table of the results in OUT and draw the study's plot.",
    )
    report.add_argument("out", type=Path, metavar="OUT")
    report.add_argument("--plot", type=Path, metavar="FILE", help="default OUT/plot.png")
    report.add_argument("--format", choices=("text", "json"), default="text")
    report.set_defaults(handler=_report)
    studies = cmds.add_parser("studies", help="list the studies and their fields")
    studies.set_defaults(handler=_studies)


def _run(args: argparse.Namespace) -> int:
    from sweep.runner import run_sweep
    from sweep.store import read_rows
    from sweep.sweepfile import load

    refuse_together(args, "--scheduler", "--workers", "the scheduler's cluster has its own workers")
    cap("--workers", args.workers, low=0, high=MAX_WORKERS, why="each is a Python process")
    sweep = load(args.sweep)
    out = args.out if args.out is not None else Path("out") / "sweeps" / args.sweep.stem
    check_output_folder("--out", out)
    total = len(sweep.cells())
    try:
        summary = run_sweep(
            sweep,
            out,
            workers=0 if args.scheduler is None and args.workers == 0 else args.workers,
            scheduler=args.scheduler,
        )
    except KeyboardInterrupt:
        print(
            f"sweep: interrupted; the finished cells are in {out / 'results.csv'} "
            f"(of {total}): run again to resume",
            flush=True,
        )
        raise
    print(
        f"{summary.cells} cells: {summary.finished} run now, {summary.skipped} done before; "
        f"{summary.stopped} stopped by a limit{_before(summary.stopped_before)}, "
        f"{summary.failed} failed; "
        f"{summary.wall:.1f} s ({summary.cell_seconds:.1f} s of cells) -> {out / 'results.csv'}"
    )
    if summary.lost:
        print(
            f"sweep: the scheduler went away: {summary.lost} cells not run; the "
            f"{len(read_rows(out))} finished are in {out / 'results.csv'}: run again to resume",
            file=sys.stderr,
        )
    if summary.failed:
        return EXIT_INTERNAL
    if summary.lost:
        return EXIT_STOPPED
    return EXIT_STOPPED if summary.stopped or summary.stopped_before else EXIT_OK


def _before(count: int) -> str:
    """The cells stopped in an earlier run under the same limits (not run again)."""
    return f" (and {count} before, not run again under the same limits)" if count else ""


def _report(args: argparse.Namespace) -> int:
    from sweep.report import plot, render
    from sweep.store import read_rows, study_of

    if not args.out.is_dir():
        raise SweepError(f"{args.out}: no such folder (give the --out of a sweep run)")
    path = args.plot if args.plot is not None else args.out / "plot.png"
    check_outputs([("--plot", path)])
    study = study_of(args.out)
    rows = read_rows(args.out)
    if args.format == "json":
        json.dump(rows, sys.stdout, indent=1, default=str)
        print()
    else:
        print(render(study, rows))
    drawn = plot(study, rows, path)
    if drawn is not None and (args.format == "text" or given(args, "--plot")):
        print(f"plot: {drawn}", file=sys.stderr)
    return EXIT_OK


def _studies(args: argparse.Namespace) -> int:
    from sweep.studies import STUDIES

    for study in STUDIES.values():
        seeded = ", seeded" if study.seeded else ""
        print(f"{study.name} ({study.kind}{seeded}): {study.summary}")
        for f in study.fields:
            print(f"    {f.describe()}")
    return EXIT_OK
