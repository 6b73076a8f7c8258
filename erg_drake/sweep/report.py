"""Summary of a sweep folder: worst runs first, counts, and plots.

  erg-drake sweep-report DIR [--by METRIC] [--top N] [--no-plots]
                          [--group-by COLUMN[,COLUMN...] [--markdown FILE]]

Reads DIR/results.jsonl (complete even for a sweep that is still running or was killed)
and DIR/sweep.json, prints the worst runs first (by violation depth, then torque usage,
or by METRIC), the counts of ok, failed and violating runs, the worst value of every
metric, and writes PNG plots into DIR/report/: a histogram of each main metric and, for
grid sweeps, every main metric against each grid parameter.

Runs judged by erg_drake.judge.promises add the promises' table: per promise, the runs
that make it, how many broke it, a one-sided 95 % Clopper–Pearson upper bound on the rate,
the worst value and its run, the task done and the median task time (--markdown FILE
without --group-by writes it as Markdown).

--group-by summarises the runs per value of the given row columns (variant axes, grid
paths, random.seed): runs, failed runs, runs violating a constraint their controller
enforces (and which), the worst enforced violation depth and usage, and the smallest
joint-range margin and obstacle clearance. --markdown also writes that table to FILE.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import typing
from pathlib import Path

from erg_drake.files import atomic_write
from erg_drake.sweep.journal import JOURNAL, META, current_results, read_results

REPORT = "report"
MAIN_METRICS = ("violation_depth", "torque_usage", "joint_speed_usage", "ee_linear_speed_usage",
                "ee_angular_speed_usage", "joint_range_margin", "wall_clearance",
                "sphere_clearance", "cylinder_clearance", "max_kinetic_energy",
                "max_kinetic_energy_in_contact", "realtime_factor", "erg_compute_median_s",
                "erg_compute_p99_s")
# Short table headings.
HEADINGS = {"violation_depth": "depth", "torque_usage": "tau", "joint_speed_usage": "qd",
            "ee_linear_speed_usage": "ee_v", "ee_angular_speed_usage": "ee_w",
            "joint_range_margin": "q_marg", "wall_clearance": "wall", "sphere_clearance": "sphere",
            "cylinder_clearance": "cyl", "max_kinetic_energy": "KE_max", "realtime_factor": "rtf"}
TABLE_METRICS = ("violation_depth", "torque_usage", "joint_speed_usage", "ee_linear_speed_usage",
                 "ee_angular_speed_usage", "joint_range_margin", "wall_clearance",
                 "sphere_clearance", "cylinder_clearance", "max_kinetic_energy", "realtime_factor")


LOWER_IS_WORSE = ("_margin", "_clearance", "realtime_factor")


def worst_first(rows: list[dict], by: typing.Optional[str] = None) -> list[dict]:
    """Finished rows, worst first: by `by`, else by violation depth then torque usage.

    Margins, clearances and the real-time factor are worse when low, everything else
    when high; rows without the metric go last.
    """
    def number(row, key):
        value = row.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
            return None
        return float(value)

    def badness(row, key):
        value = number(row, key)
        if value is None:
            return (1, 0.0)
        return (0, value if key.endswith(LOWER_IS_WORSE) else -value)

    keys = [by] if by else ["violation_depth", "torque_usage"]
    ok = [r for r in rows if r.get("status") == "ok"]
    return sorted(ok, key=lambda r: tuple(badness(r, k) for k in keys))


def _number(value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value)


def _finite(rows, key):
    values = [_number(r.get(key)) for r in rows]
    return [v for v in values if v is not None and math.isfinite(v)]


def _cell(value) -> str:
    if value is None or value == "":
        return "-"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "inf" if value == math.inf else f"{value:.4g}"
    return str(value)


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    return "\n".join(lines)


def _meta(out: Path) -> dict:
    try:
        return json.loads((out / META).read_text())
    except (OSError, ValueError):
        return {}


def _higher_is_worse(metric: str) -> bool:
    return not metric.endswith(("_margin", "_clearance", "realtime_factor"))


def sweep_report(out_dir, *, by: str | None = None, top: int = 15, plots: bool = True,
                 group_by: list[str] | None = None, markdown=None) -> str:
    """The report as text; writes the plots into DIR/report/ when `plots`, and the
    per-group table to `markdown` (a path) when given with `group_by`."""
    out = Path(out_dir)
    if not (out / JOURNAL).exists():
        raise FileNotFoundError(f"{out}: no {JOURNAL} (not a sweep folder?)")
    journal = read_results(out)
    rows = current_results(out, journal)
    stale = len(journal) - len(rows)
    meta = _meta(out)
    parameters = meta.get("parameters", [])
    ok = [r for r in rows if r.get("status") == "ok"]
    failed = [r for r in rows if r.get("status") != "ok"]
    violating = [r for r in ok if r.get("violation_count")]
    expected = meta.get("cases")
    if expected is not None and meta.get("limit"):
        expected = min(expected, meta["limit"])
    title = f"sweep {meta.get('spec', out)}"
    lines = [title + (f": {meta['description']}" if meta.get("description") else ""),
             f"{len(rows)} runs" + (f" of {expected} cases" if expected is not None else "")
             + f": {len(ok)} ok, {len(failed)} failed, {len(violating)} violating a constraint"]
    if stale:
        lines.append(f"({stale} journal rows of cases no longer in the sweep file left out)")

    if by and ok and not any(_number(r.get(by)) is not None for r in ok):
        known = sorted({k for r in ok for k, v in r.items() if _number(v) is not None})
        raise ValueError(f"--by: unknown metric {by!r} (known: {', '.join(known)})")
    ranked = worst_first(rows, by)
    metrics = list(TABLE_METRICS)
    if by and by not in metrics:
        metrics.insert(0, by)
    metrics = [m for m in metrics if any(_number(r.get(m)) is not None for r in ok)]
    header = ["#", "id"] + parameters + [HEADINGS.get(m, m) for m in metrics] + ["violations"]
    body = [[str(i + 1), r["id"]] + [_cell(r.get(p)) for p in parameters]
            + [_cell(r.get(m)) for m in metrics] + [r.get("violations") or "-"]
            for i, r in enumerate(ranked[:top])]
    order = f"by {by}" if by else "by violation depth, then torque usage"
    lines += ["", f"worst {min(top, len(ranked))} runs ({order}):", _table(header, body)]

    if failed:
        body = [[r["id"]] + [_cell(r.get(p)) for p in parameters] + [_shorten(r.get("error", ""))]
                for r in failed[:top]]
        lines += ["", f"failed runs ({len(failed)}):", _table(["id"] + parameters + ["error"], body)]

    body = []
    for metric in MAIN_METRICS:
        candidates = [r for r in ok if _number(r.get(metric)) is not None
                      and math.isfinite(_number(r.get(metric)))]
        if not candidates:
            continue
        sign = 1 if _higher_is_worse(metric) else -1
        worst = max(candidates, key=lambda r: sign * r[metric])
        values = _finite(candidates, metric)
        median = sorted(values)[len(values) // 2] if values else math.nan
        body.append([metric, _cell(float(worst[metric])), worst["id"], _cell(median)])
    if body:
        lines += ["", "worst value of each metric over the ok runs:",
                  _table(["metric", "worst", "run", "median"], body)]

    if any(k.startswith("promise_") for r in ok for k in r):
        lines += ["", "promises (erg_drake.judge.promises; judged on the real hulls and the "
                  "true people):", certification_table(rows)]
        if markdown is not None and not group_by:
            atomic_write(Path(markdown), text=True,
                         write=lambda f: f.write(certification_table(rows, markdown=True)))
            lines += [f"table: {markdown}"]
        broken_ids = [i for c in certification(rows) for i in c["broken runs"]]
        if broken_ids:
            lines.append(f"runs breaking a promise: {', '.join(broken_ids[:top])}"
                         + (" ..." if len(broken_ids) > top else ""))

    warm = [r for r in ok if r.get("warm", True)]
    if warm:
        wall = sorted(_finite(warm, "wall_time_s"))
        rtf = sorted(_finite(warm, "realtime_factor"))
        if wall and rtf:
            lines += ["", f"timing of {len(warm)} warm runs: median wall time "
                      f"{wall[len(wall) // 2]:.3g} s, median real-time factor {rtf[len(rtf) // 2]:.3g}"]

    if group_by:
        unknown = [c for c in group_by if not any(c in r for r in rows)]
        if unknown:
            raise ValueError(f"--group-by: no column {', '.join(map(repr, unknown))} in the "
                             f"rows (parameters: {', '.join(parameters) or 'none'})")
        columns = list(group_by) + list(GROUP_COLUMNS)
        body = [summary_cells(g, columns) for g in group_summary(rows, group_by)]
        lines += ["", f"by {', '.join(group_by)} (violations of enforced constraints):",
                  _table(columns, body)]
        if markdown is not None:
            atomic_write(Path(markdown), text=True, write=lambda f: f.write(group_markdown(rows, group_by)))
            lines += [f"table: {markdown}"]

    if plots and ok:
        paths = write_plots(out / REPORT, ok, meta.get("variants", []) + meta.get("grid", []))
        lines += ["", f"plots: {len(paths)} PNG files in {out / REPORT}"]
    return "\n".join(lines)


CONFIDENCE = 0.95


def clopper_pearson_upper(broken: int, runs: int, confidence: float = CONFIDENCE) -> float:
    """One-sided upper confidence bound on a rate from `broken` of `runs` (Clopper–Pearson:
    the p at which P(X <= broken | runs, p) = 1 − confidence); 0 of n gives 1 − 0.05^(1/n)
    ≈ 3/n."""
    from scipy.stats import beta

    if runs <= 0:
        return math.nan
    if broken >= runs:
        return 1.0
    return float(beta.ppf(confidence, broken + 1, runs - broken))


def certification(rows: list[dict]) -> list[dict]:
    """Per promise (erg_drake.judge.promises) over the ok runs that make it: runs, broken,
    the upper bound on the rate, the worst value and its run, its limit, the task done and
    the median task time."""
    from erg_drake.judge.promises import PROMISES, broken

    ok = [r for r in rows if r.get("status") == "ok"]
    out = []
    for name in PROMISES:
        key = f"promise_{name}"
        runs = [r for r in ok if _number(r.get(key)) is not None]
        if not runs:
            continue
        bad = [r for r in runs if broken(r[key], r[f"{key}_limit"])]
        worst = max(runs, key=lambda r: r[key] if math.isfinite(r[key]) else math.inf)
        times = sorted(_finite(runs, "task_time"))
        out.append({"promise": name, "runs": len(runs), "broken": len(bad),
                    "upper": clopper_pearson_upper(len(bad), len(runs)),
                    "worst": worst[key], "worst run": worst["id"],
                    "limit": worst[f"{key}_limit"],
                    "task done": len(times), "task time": times[len(times) // 2] if times else math.nan,
                    "broken runs": [r["id"] for r in bad]})
    return out


def certification_table(rows: list[dict], markdown: bool = False) -> str:
    from erg_drake.judge.promises import UNITS

    header = ["promise", "runs", "broken", f"rate ≤ ({CONFIDENCE:.0%}, one-sided)", "worst",
              "limit", "unit", "worst run", "task done", "median task time [s]"]
    body = [[c["promise"], str(c["runs"]), str(c["broken"]), f"{c['upper']:.2e}",
             f"{c['worst']:.4g}", f"{c['limit']:g}", UNITS[c["promise"]], c["worst run"],
             f"{c['task done']} of {c['runs']}", _cell(c["task time"])]
            for c in certification(rows)]
    if markdown:
        return "\n".join(["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                         + ["| " + " | ".join(r) + " |" for r in body]) + "\n"
    return _table(header, body)


GROUP_COLUMNS = ("runs", "failed", "violating", "violated constraints", "worst depth",
                 "worst usage", "min joint margin [rad]", "min clearance [m]")


def _enforced_count(row) -> int:
    # Journals written before the enforced columns existed count every violation.
    return int(row.get("enforced_violation_count", row.get("violation_count") or 0) or 0)


def group_summary(rows: list[dict], by: list[str]) -> list[dict]:
    """One summary per distinct value of the `by` columns, in first-appearance order."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(_cell(row.get(c)) for c in by), []).append(row)
    summaries = []
    for key, members in groups.items():
        ok = [r for r in members if r.get("status") == "ok"]
        violated: dict[str, int] = {}
        for r in ok:
            names = r.get("enforced_violations", r.get("violations")) or ""
            for name in filter(None, names.split(";")):
                violated[name] = violated.get(name, 0) + 1
        clearances = [v for k in ("wall_clearance", "sphere_clearance", "cylinder_clearance")
                      for v in _finite(ok, k)]
        depth = _finite(ok, "enforced_violation_depth") or _finite(ok, "violation_depth")
        summaries.append({
            **dict(zip(by, key)), "runs": len(members), "failed": len(members) - len(ok),
            "violating": sum(_enforced_count(r) > 0 for r in ok),
            "violated constraints": ", ".join(f"{n} ({c})" for n, c in violated.items()) or "-",
            "worst depth": max(depth, default=math.nan),
            "worst usage": max(_finite(ok, "enforced_usage"), default=math.nan),
            "min joint margin [rad]": min(_finite(ok, "joint_range_margin"), default=math.nan),
            "min clearance [m]": min(clearances, default=math.inf)})
    return summaries


def summary_cells(summary: dict, columns: list[str]) -> list[str]:
    cells = []
    for c in columns:
        value = summary[c]
        if isinstance(value, float) and math.isfinite(value):
            value = f"{value:.3f}" if c != "worst depth" else f"{value:.3g}"
        cells.append(_cell(value))
    return cells


def group_markdown(rows: list[dict], by: list[str]) -> str:
    """group_summary as a Markdown table."""
    columns = list(by) + list(GROUP_COLUMNS)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(summary_cells(s, columns)) + " |" for s in group_summary(rows, by)]
    return "\n".join(lines) + "\n"


def _shorten(text: str, width: int = 110) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."


def write_plots(folder: Path, rows: list[dict], grid: list[str]) -> list[Path]:
    """hist_<metric>.png per main metric; <metric>_vs_<parameter>.png... per grid parameter.
    Drawn on Figures, not through pyplot: the process's matplotlib backend is left as it is
    (a notebook's inline one included)."""
    from matplotlib.figure import Figure

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    plotted = [m for m in MAIN_METRICS if _finite(rows, m)]
    for metric in plotted:
        values = _finite(rows, metric)
        fig = Figure(figsize=(6, 3.5))
        ax = fig.subplots()
        ax.hist(values, bins=min(40, max(5, len(values) // 5)), color="tab:blue")
        limit = 1.0 if metric.endswith("_usage") else 0.0 if metric.endswith(
            ("_margin", "_clearance", "violation_depth")) else None
        if limit is not None:
            ax.axvline(limit, color="tab:red", ls="--", lw=1, label="limit")
            ax.legend(loc="upper left", fontsize=8)
        ax.set_xlabel(metric)
        ax.set_ylabel("runs")
        ax.set_title(f"{metric} ({len(values)} runs)", fontsize=10)
        paths.append(_save(fig, folder / f"hist_{metric}.png"))
    for parameter in grid:
        values = [r.get(parameter) for r in rows]
        categorical = any(isinstance(v, (bool, str)) or v is None for v in values)
        labels = sorted({_cell(v) for v in values}) if categorical else None
        x = [labels.index(_cell(v)) if categorical else float(v) for v in values]
        columns = 3
        count = len(plotted)
        fig = Figure(figsize=(4 * columns, 2.8 * ((count + columns - 1) // columns)))
        axes = fig.subplots((count + columns - 1) // columns, columns, squeeze=False)
        for ax, metric in zip(axes.flat, plotted):
            ys = [_number(r.get(metric)) for r in rows]
            points = [(xi, y) for xi, y in zip(x, ys) if y is not None and math.isfinite(y)]
            if points:
                ax.scatter(*zip(*points), s=14, alpha=0.7)
            if categorical:
                ax.set_xticks(range(len(labels)), labels)
            ax.set_xlabel(parameter, fontsize=8)
            ax.set_ylabel(metric, fontsize=8)
        for ax in list(axes.flat)[count:]:
            ax.set_visible(False)
        name = parameter.replace("[", "_").replace("]", "").replace(".", "_")
        paths.append(_save(fig, folder / f"metrics_vs_{name}.png"))
    return paths


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", help="sweep output folder (erg-drake sweep --out DIR)")
    parser.add_argument("--by", metavar="METRIC",
                        help="rank by this metric (default: violation_depth, then torque_usage)")
    parser.add_argument("--top", type=int, default=15, help="rows of the worst-runs table")
    parser.add_argument("--no-plots", action="store_true", help="do not write DIR/report/*.png")
    parser.add_argument("--group-by", metavar="COLUMNS",
                        help="comma-separated row columns to summarise by (e.g. fault,mitigation)")
    parser.add_argument("--markdown", metavar="FILE",
                        help="also write a Markdown table: the --group-by summary, else the "
                             "promises' table")


def run_from_args(args) -> int:
    group_by = [c.strip() for c in args.group_by.split(",") if c.strip()] if args.group_by else None
    try:
        print(sweep_report(args.dir, by=args.by, top=args.top, plots=not args.no_plots,
                           group_by=group_by, markdown=args.markdown))
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="erg-drake sweep-report", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
