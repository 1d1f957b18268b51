"""``rolltrack sweep report OUT``: a sweep's results as the table its study needs, and its plot.

- ``timeout-table``: the table of docs/findings.md (n, D, G, smallest T, the formula,
  configurations, states, CPU seconds and wall seconds) and a heat map over n x D (colour:
  seconds, text: T);
- ``loop-verdicts``: how many configurations each reading settles right per (n, D), of how
  many run and how many are not run yet; what a cell cost (CPU seconds, states, peak memory);
  then per (n, D) the same by kind of configuration, and as a verdict grid (readings x kinds);
- ``ac-pass``: per (n, P, D, W, oriented), configurations settled and the worst settling time;
- ``ringsize-sampling`` and ``recover``: rates pooled over seeds with Wilson 95% intervals,
  plotted as points with their intervals;
- ``faults``: per group of cells (every field that varies but the seed and the side), the
  stand rate pooled over seeds and sides with its Wilson 95% interval, the times to stand
  (from power-up, and from the fault), the messages sent until the loop stood, relapses, and
  wall and CPU seconds a run; plotted as the rate against the loss or the reboot moment;
- ``calibrate``: cells, seconds per cell and cells per worker.

Cells stopped by a limit or failed are counted under the table, with the first reason.
"""

from __future__ import annotations

import statistics
from collections import Counter, defaultdict
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sweep.studies import READING_NAMES, Study

__all__ = ["fault_groups", "plot", "render", "verdict_costs", "verdict_summary", "wilson"]

Row = dict[str, Any]
Z95 = 1.959963984540054


def wilson(successes: int, trials: int) -> tuple[float, float]:
    """Wilson's 95% score interval (as `specs.ringsize_sampling.wilson`)."""
    from specs.ringsize_sampling import wilson as score

    return score(successes, trials, Z95)


def _ok(rows: Sequence[Row]) -> list[Row]:
    return [r for r in rows if r["status"] == "ok"]


def _by(rows: Sequence[Row], *keys: str) -> dict[tuple[Any, ...], list[Row]]:
    groups: dict[tuple[Any, ...], list[Row]] = defaultdict(list)
    for row in rows:
        groups[tuple(row.get(k) for k in keys)].append(row)
    return dict(sorted(groups.items(), key=lambda kv: tuple(_sortable(v) for v in kv[0])))


def _sortable(value: object) -> tuple[int, Any]:
    if value is None:
        return (0, 0)
    if isinstance(value, int | float):
        return (1, value)
    return (2, str(value))


def _seconds(rows: Sequence[Row]) -> float:
    return sum(float(r.get("seconds") or 0.0) for r in rows)


def render(study: Study, rows: Sequence[Row]) -> str:
    """The study's table (Markdown) and a line on cells not answered."""
    table = _TABLES[study.plot if study.name != "calibrate" else "calibrate"](study, _ok(rows))
    return table + _unanswered(rows)


def _unanswered(rows: Sequence[Row]) -> str:
    counts = Counter(r["status"] for r in rows if r["status"] != "ok")
    if not counts:
        return ""
    first = next(r for r in rows if r["status"] != "ok")
    what = ", ".join(f"{n} {status}" for status, n in sorted(counts.items()))
    return f"\n\nnot answered: {what} (first: {first['key']}: {first.get('error') or '?'})"


def _timeouts(study: Study, rows: Sequence[Row]) -> str:
    lines = [
        "| n | D | G | smallest T (checker) | G + (n-2)D + 1 | configurations | states | "
        "CPU s | s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (n, d, _), (r, *_) in _by(rows, "modules", "delay", "period").items():
        formula = str(r["formula"]) if n >= 3 else "1 (no FT&BK off a loop)"
        lines.append(
            f"| {n} | {d} | {r['used_period']} | {r['found']} | {formula} | "
            f"{r['configurations']} | {r['states']:,} | {_cpu(r):.1f} | "
            f"{float(r['seconds']):.1f} |"
        )
    return "\n".join(lines)


def _cpu(row: Row) -> float:
    return float(row.get("cpu_seconds") or 0.0)


def _configurations(study: Study, n: int) -> int | None:
    """How many configurations a (n, ...) cell of the study's index field has."""
    index = study.field("configuration")
    if index is None or index.count is None:
        return None
    return index.count({"modules": n})


def verdict_summary(study: Study, rows: Sequence[Row]) -> str:
    """Per reading and (n, D): how many configurations settle right, of how many run, and how
    many of the enumeration are not run yet (the table of docs/findings.md, Sweeps)."""
    answered = _ok(rows)
    groups = _by(answered, "modules", "delay")
    head = " | ".join(f"n = {n}, D = {d}" for n, d in groups)
    lines = [f"| reading | {head} |", "|---" * (len(groups) + 1) + "|"]
    for reading, name in READING_NAMES.items():
        cells = []
        for (n, _), group in groups.items():
            mine = [r for r in group if r["reading"] == reading]
            total = _configurations(study, int(n))
            right = sum(bool(r["right"]) for r in mine)
            if not mine:
                cells.append(f"not run ({total})")
            elif total is None or len(mine) == total:
                cells.append(f"{right} of {len(mine)}")
            else:
                cells.append(f"{right} of {len(mine)} run; {total - len(mine)} not run")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def verdict_costs(rows: Sequence[Row]) -> str:
    """Per (n, D, reading): cells answered, CPU seconds a cell (mean, largest), the largest
    search and the worker's peak resident memory."""
    lines = [
        "| n | D | reading | cells | CPU s a cell | largest CPU s | largest states | peak MB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    answered = _ok(rows)
    order = list(READING_NAMES)
    for (n, d), group in _by(answered, "modules", "delay").items():
        by_reading = sorted(_by(group, "reading").items(), key=lambda kv: order.index(kv[0][0]))
        for (reading,), mine in by_reading:
            cpu = [_cpu(r) for r in mine]
            lines.append(
                f"| {n} | {d} | {READING_NAMES[reading]} | {len(mine)} | "
                f"{sum(cpu) / len(cpu):.2f} | {max(cpu):.1f} | "
                f"{max(int(r['states'] or 0) for r in mine):,} | "
                f"{max(float(r['peak_mb'] or 0.0) for r in mine):,.0f} |"
            )
    return "\n".join(lines)


def _kinds(rows: Sequence[Row]) -> list[str]:
    return sorted({str(r["kind"]) for r in rows})


def _verdicts(study: Study, rows: Sequence[Row]) -> str:
    out = [verdict_summary(study, rows), "", verdict_costs(rows), ""]
    for (n, d), group in _by(rows, "modules", "delay").items():
        kinds = _kinds(group)
        checked = len({r["configuration"] for r in group})
        out.append(f"n = {n}, D = {d}: {checked} configurations checked under some reading")
        out.append("")
        out.append("| reading | settles right | " + " | ".join(kinds) + " | states | s |")
        out.append("|---" * (len(kinds) + 4) + "|")
        for reading in READING_NAMES:
            mine = [r for r in group if r["reading"] == reading]
            if not mine:
                continue
            right = Counter(str(r["kind"]) for r in mine if r["right"])
            seen = Counter(str(r["kind"]) for r in mine)
            cells = " | ".join(f"{right[k]}/{seen[k]}" for k in kinds)
            states = sum(int(r["states"] or 0) for r in mine)
            out.append(
                f"| {READING_NAMES[reading]} | {sum(right.values())} of {len(mine)} | {cells} | "
                f"{states:,} | {_seconds(mine):.1f} |"
            )
        out.append("")
    return "\n".join(out).rstrip()


def _ac(study: Study, rows: Sequence[Row]) -> str:
    lines = [
        "| n | P | D | W | oriented | configurations | settled | worst (ticks) | states | s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    keys = ("modules", "period", "delay", "window", "oriented")
    for (n, p, d, w, oriented), group in _by(rows, *keys).items():
        worsts = [r["worst"] for r in group]
        worst = "never" if any(x is None for x in worsts) else str(max(worsts))
        lines.append(
            f"| {n} | {p} | {d} | {w if w is not None else 'P + D'} | {oriented} | {len(group)} | "
            f"{sum(bool(r['settled']) for r in group)} | {worst} | "
            f"{sum(int(r['states'] or 0) for r in group):,} | {_seconds(group):.1f} |"
        )
    return "\n".join(lines)


def _rates(study: Study, rows: Sequence[Row]) -> str:
    if study.name == "ringsize-sampling":
        lines = [
            "| N | R | wrong runs | P(wrong) | 95% interval | mean steps | seeds | s |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for (n, ids), group in _by(rows, "modules", "ids").items():
            runs = sum(int(r["runs"]) for r in group)
            wrong = sum(int(r["wrong"]) for r in group)
            lo, hi = wilson(wrong, runs)
            steps = sum(float(r["mean_steps"]) * int(r["runs"]) for r in group) / runs
            lines.append(
                f"| {n} | {ids} | {wrong} / {runs} | {wrong / runs:.4f} | [{lo:.4f}, {hi:.4f}] | "
                f"{steps:.0f} | {len(group)} | {_seconds(group):.1f} |"
            )
        return "\n".join(lines)
    lines = [
        "| modules | table | side | leader | torque | runs | stood up | rate | 95% interval "
        "| stood at (median, range) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, group in _recover_groups(rows).items():
        n, table, side, elected, torque = key
        runs, ok = len(group), sum(bool(r["success"]) for r in group)
        lo, hi = wilson(ok, runs)
        stands = [float(r["time_to_stand"]) for r in group if r["success"] and r["time_to_stand"]]
        at = (
            f"{statistics.median(stands):.1f} s ({min(stands):.1f}-{max(stands):.1f})"
            if stands
            else "--"
        )
        lines.append(
            f"| {n} | {table or 'default'} | {side} | {elected} | {torque or 'default'} | "
            f"{runs} | {ok} | {ok / runs:.2f} | [{lo:.2f}, {hi:.2f}] | {at} |"
        )
    return "\n".join(lines)


def _recover_groups(rows: Sequence[Row]) -> dict[tuple[Any, ...], list[Row]]:
    marked = [{**r, "leader_kind": "elected" if r["leader"] is None else "oracle"} for r in rows]
    return _by(marked, "modules", "table", "side", "leader_kind", "torque")


_POOLED = ("seed", "side")
"""What the faults table pools over: the replicates of a cell group."""


def fault_groups(study: Study, rows: Sequence[Row]) -> tuple[list[str], dict[Any, list[Row]]]:
    """The faults study's cell groups: by ``modules`` and every other field (but the seed
    and the side) that takes more than one value in ``rows``."""
    keys = [
        f.name
        for f in study.fields
        if f.name not in _POOLED
        and (f.name == "modules" or len({_sortable(r.get(f.name)) for r in rows}) > 1)
    ]
    return keys, _by(rows, *keys)


def _spread(values: Sequence[float]) -> str:
    if not values:
        return "--"
    return f"{statistics.median(values):.1f} s ({min(values):.1f}-{max(values):.1f})"


def _faults_table(study: Study, rows: Sequence[Row]) -> str:
    keys, groups = fault_groups(study, rows)
    head = " | ".join(keys)
    lines = [
        f"| {head} | runs | stood and rolled | rate | 95% interval | stood at (median, range) "
        "| after the fault | messages until it stood (median) | relapses (mean) | wall s a run "
        "| CPU s a run |",
        "|---" * (len(keys) + 10) + "|",
    ]
    for key, group in groups.items():
        runs, ok = len(group), sum(bool(r["success"]) for r in group)
        lo, hi = wilson(ok, runs)
        won = [r for r in group if r["success"]]
        stood = [float(r["stood_at"]) for r in won if r["stood_at"] is not None]
        after = [float(r["stand_after_fault"]) for r in won if r["stand_after_fault"] is not None]
        sent = [int(r["messages_sent"]) for r in won if r["messages_sent"] is not None]
        relapses = [int(r["relapses"] or 0) for r in group]
        values = " | ".join("default" if v is None else str(v) for v in key)
        lines.append(
            f"| {values} | {runs} | {ok} | {ok / runs:.2f} | [{lo:.2f}, {hi:.2f}] | "
            f"{_spread(stood)} | {_spread(after)} | "
            f"{f'{statistics.median(sent):,.0f}' if sent else '--'} | "
            f"{sum(relapses) / runs:.1f} | {_seconds(group) / runs:.1f} | "
            f"{sum(_cpu(r) for r in group) / runs:.1f} |"
        )
    return "\n".join(lines)


def _calibrate(study: Study, rows: Sequence[Row]) -> str:
    workers = Counter(str(r["worker"]) for r in rows)
    mean = _seconds(rows) / len(rows) if rows else 0.0
    each = ", ".join(f"{w}: {n}" for w, n in sorted(workers.items()))
    return f"{len(rows)} cells, {mean:.3f} s per cell on its worker; cells per worker: {each}"


_TABLES: dict[str, Callable[[Study, Sequence[Row]], str]] = {
    "heatmap": _timeouts,
    "verdicts": _verdicts,
    "ac": _ac,
    "rates": _rates,
    "faults": _faults_table,
    "calibrate": _calibrate,
    "none": _calibrate,
}


def plot(study: Study, rows: Sequence[Row], path: Path) -> Path | None:
    """Draw the study's plot of the answered cells to ``path``; None when it has none."""
    answered = _ok(rows)
    if study.plot == "none" or not answered:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = _PLOTS[study.plot](plt, study, answered)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _heatmap(plt: Any, study: Study, rows: Sequence[Row]) -> Any:
    import numpy as np

    ns = sorted({int(r["modules"]) for r in rows})
    ds = sorted({int(r["delay"]) for r in rows})
    grid = np.full((len(ns), len(ds)), np.nan)
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * len(ds), 1.2 + 0.55 * len(ns)))
    for r in rows:
        i, j = ns.index(int(r["modules"])), ds.index(int(r["delay"]))
        seconds = max(float(r["seconds"]), 0.01)
        grid[i, j] = np.log10(seconds)
        mark = "" if r["matches"] else " (!)"
        ax.text(
            j, i, f"T={r['found']}{mark}\n{seconds:.1f} s", ha="center", va="center", fontsize=8
        )
    image = ax.imshow(grid, cmap="YlOrRd", aspect="auto")
    ax.set_xticks(range(len(ds)), [f"D={d}" for d in ds])
    ax.set_yticks(range(len(ns)), [f"n={n}" for n in ns])
    fig.colorbar(image, ax=ax, label="log10 seconds per cell")
    ax.set_title("smallest timeout T (text) and cost (colour)")
    return fig


def _verdict_grid(plt: Any, study: Study, rows: Sequence[Row]) -> Any:
    import numpy as np

    groups = _by(rows, "modules", "delay")
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 2.6 * len(groups)), squeeze=False)
    for ax, ((n, d), group) in zip(axes[:, 0], groups.items(), strict=True):
        kinds = _kinds(group)
        readings = [x for x in READING_NAMES if any(r["reading"] == x for r in group)]
        grid = np.full((len(readings), len(kinds)), np.nan)
        for i, reading in enumerate(readings):
            for j, kind in enumerate(kinds):
                mine = [r for r in group if r["reading"] == reading and r["kind"] == kind]
                if mine:
                    right = sum(bool(r["right"]) for r in mine)
                    grid[i, j] = right / len(mine)
                    ax.text(j, i, f"{right}/{len(mine)}", ha="center", va="center", fontsize=8)
        ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
        ax.set_xticks(range(len(kinds)), [k.replace(", ", ",\n") for k in kinds], fontsize=7)
        ax.set_yticks(range(len(readings)), readings, fontsize=8)
        ax.set_title(f"n = {n}, D = {d}: configurations whose isInLoop settles right", fontsize=9)
    fig.tight_layout()
    return fig


def _ac_plot(plt: Any, study: Study, rows: Sequence[Row]) -> Any:
    keys = ("modules", "period", "delay", "window", "oriented")
    groups = _by(rows, *keys)
    labels, worst, notes = [], [], []
    for (n, p, d, w, oriented), group in groups.items():
        labels.append(f"n={n} P={p} D={d}{' W=' + str(w) if w else ''}{' or.' if oriented else ''}")
        values = [r["worst"] for r in group]
        worst.append(0 if any(v is None for v in values) else max(values))
        notes.append(f"{sum(bool(r['settled']) for r in group)}/{len(group)}")
    fig, ax = plt.subplots(figsize=(1.5 + 0.7 * len(labels), 3.5))
    bars = ax.bar(range(len(labels)), worst, color="tab:blue")
    for bar, note in zip(bars, notes, strict=True):
        ax.text(
            bar.get_x() + bar.get_width() / 2,
            bar.get_height(),
            note,
            ha="center",
            va="bottom",
            fontsize=7,
        )
    ax.set_xticks(range(len(labels)), labels, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("worst settling time (ticks)")
    ax.set_title("AC after a link removal: settled / configurations")
    return fig


def _rate_plot(plt: Any, study: Study, rows: Sequence[Row]) -> Any:
    fig, ax = plt.subplots(figsize=(7, 4))
    if study.name == "ringsize-sampling":
        for n, group in _by(rows, "modules").items():
            xs, ps, los, his = [], [], [], []
            for (ids,), mine in _by(group, "ids").items():
                runs = sum(int(r["runs"]) for r in mine)
                wrong = sum(int(r["wrong"]) for r in mine)
                lo, hi = wilson(wrong, runs)
                xs.append(ids)
                ps.append(wrong / runs)
                los.append(wrong / runs - lo)
                his.append(hi - wrong / runs)
            ax.errorbar(xs, ps, yerr=[los, his], marker="o", capsize=3, label=f"N = {n[0]}")
        ax.set_xscale("log", base=2)
        ids = sorted({int(r["ids"]) for r in rows})
        ax.set_xticks(ids, [str(i) for i in ids])
        ax.minorticks_off()
        ax.set_xlabel("id range R")
        ax.set_ylabel("P(final estimate wrong), 95% interval")
        ax.legend()
    else:
        groups = _recover_groups(rows)
        for i, group in enumerate(groups.values()):
            ok = sum(bool(r["success"]) for r in group)
            lo, hi = wilson(ok, len(group))
            p = ok / len(group)
            ax.errorbar(
                [i], [p], yerr=[[p - lo], [hi - p]], marker="o", capsize=4, color="tab:green"
            )
        ax.set_xticks(
            range(len(groups)),
            [f"{k[0]} {k[1] or ''} {k[2]} {k[3]}" for k in groups],
            rotation=45,
            ha="right",
            fontsize=7,
        )
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("stood up, 95% interval")
    ax.set_title(study.summary, fontsize=9)
    return fig


def _fault_plot(plt: Any, study: Study, rows: Sequence[Row]) -> Any:
    keys, _ = fault_groups(study, rows)
    x = next((k for k in ("loss", "at") if k in keys), None)
    series = [k for k in keys if k != x]
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, group in _by(rows, *series).items():
        points = _by(group, x) if x is not None else {(0,): group}
        xs, ps, los, his = [], [], [], []
        for (value,), mine in points.items():
            ok = sum(bool(r["success"]) for r in mine)
            lo, hi = wilson(ok, len(mine))
            p = ok / len(mine)
            xs.append(0.0 if value is None else float(value))
            ps.append(p)
            los.append(p - lo)
            his.append(hi - p)
        pairs = zip(series, label, strict=True)
        name = ", ".join(f"{k} {'default' if v is None else v}" for k, v in pairs)
        ax.errorbar(xs, ps, yerr=[los, his], marker="o", capsize=3, label=name)
    ax.set_xlabel({"loss": "loss probability", "at": "reboot at, s"}.get(x or "", ""))
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("stood and rolled, 95% interval")
    ax.legend(fontsize=7)
    ax.set_title(study.summary, fontsize=9)
    return fig


_PLOTS: dict[str, Callable[[Any, Study, Sequence[Row]], Any]] = {
    "heatmap": _heatmap,
    "verdicts": _verdict_grid,
    "ac": _ac_plot,
    "rates": _rate_plot,
    "faults": _fault_plot,
}
