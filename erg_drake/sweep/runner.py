"""Headless sweeps: many scenario runs on a Dask cluster, one row of metrics per run.

  erg-drake sweep SPEC.yaml --out DIR [--workers N] [--scheduler ADDRESS] [--limit N]
                  [--timeout S] [--retry-failed]
                  [--save-worst N [--by METRIC]] [--no-html] [--no-progress]

SPEC is a sweep file, or the name of a shipped sweep in diagrams/sweeps/ (e.g.
static_safety). A sweep file names a `base` scenario (relative to the sweep file, else a
shipped scenario in diagrams/), an optional `duration` override, and a `grid` of field
values (every combination), `random` cases (seeded), or both (each random case at every
grid point):

  base: exp3_wall_with_dsm.yaml
  duration: 8.0
  grid:                                  # dotted Scenario field path -> values
    erg.kappa_w: [50, 100, 150]
    erg.terms.wall: [true, false]
    obstacles.walls[0].offset: [0.5, 0.55]
  variants:                              # named axes of named sets of field values
    fault:
      none: {}
      heavy_plant: {robot.controller_payload: franka_hand_0p7kg}
      light_plant: {robot.payload: franka_hand_0p7kg, robot.controller_payload: flange_mass_2p5kg}
  random: {kind: static_obstacles, count: 1000, seed: 0}   # case i uses seed + i

`grid` is a mapping (in flow style, quote paths with an index: {"a.b[0]": [...]}); its
values are numbers, booleans, strings or null, checked against the field's type. A
`variants` axis takes one of its named sets of fields at a time (for settings that go
together, such as a plant and a model payload; a list field such as
erg.payload_hypotheses takes a list); its name is a row column holding the variant's
name. Every variant of every axis meets every grid point; a grid path must not also be
set by a variant. Random kinds: static_obstacles (random_static_case), human_approach
(random_human_approach_case), human_task (random_human_task_case), certify_human
(random_certify_human_case), uncertain_static and uncertain_static_outside
(random_uncertain_static_case, a plant drawn from robot.uncertainty, and 2× beyond it).

Every case is resolved to a full scenario before it is run; its run id is the first 12
hex digits of the SHA-256 of that scenario's YAML (`dump_scenario`), so the same case
always gets the same id, on any machine and in any sweep. Each task ships only that YAML
text; the worker builds its own diagram, runs it headless and returns one flat row.

Without --scheduler the runs go to a local cluster of N single-threaded worker processes
(default: one per CPU); `--scheduler tcp://HOST:PORT` sends them to an existing Dask
scheduler instead (dask-jobqueue, SLURM, ...: its workers need erg_drake installed).

DIR/results.jsonl is the sweep's journal: one JSON row per finished run, appended and
fsync'ed as each run finishes. Running the same command again resumes a killed sweep: the
finished run ids are skipped, a line torn by the kill is dropped, and every run id appears
exactly once. With --retry-failed the failed runs are run again (a later row of a run
replaces a failed one, never an ok one). --timeout S fails a run whose simulation takes
more than S wall-clock seconds (checked between chunks of at most 5 simulated seconds). DIR/results.csv (the same rows as a table, in case order) is rewritten at the
end of every invocation. DIR/sweep.json records the spec, its parameters and case count
for `erg-drake sweep-report DIR`.

Why JSON lines + CSV and no Parquet: the journal must survive SIGKILL at any moment, and
one self-delimiting line per run, fsync'ed, is the simplest record that does (a torn last
line is recognisable and dropped); Parquet files cannot be appended row by row without
rewriting them or keeping one file per row group. JSON keeps types (bools, inf clearances
of runs without an obstacle of that kind, NaN) exactly. A sweep table has thousands of rows
and some forty columns, so CSV costs nothing in size or speed, is read by pandas,
spreadsheets and the shell, and needs no extra dependency.

--save-worst N re-runs the N worst finished runs of this invocation by METRIC (default:
violation depth, then torque usage) with logging on, in the workers, and writes
DIR/runs/<id>.npz, <id>.html (Meshcat recording) and <id>.yaml (the case's scenario, for
`erg-drake run`).

Exit status: 0 when every run finished without a constraint violation, 1 when some run
failed or violated a constraint, 2 on bad input.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import logging
import math
import os
import sys
import time
import typing
from pathlib import Path

from erg_drake.errors import InputError
from erg_drake.files import atomic_write, check_output_dir
from erg_drake.runlog import save_log
from erg_drake.sweep.cases import Case, Sweep
from erg_drake.sweep.journal import (
    JOURNAL, Journal, META, RUNS, TABLE, column_names, current_results, write_table)
from erg_drake.sweep.report import worst_first
from erg_drake.sweep.worker import error_summary, rerun_case, run_case


class _Progress:
    def __init__(self, total: int, done: int, failed: int, enabled: bool):
        self.total, self.done, self.failed = total, done, failed
        self.enabled, self.bar, self.start, self.new, self.last = enabled, None, time.time(), 0, 0.0
        if not enabled:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            self._line()
            return
        self.bar = tqdm(total=total, initial=done, unit="run", file=sys.stderr,
                        dynamic_ncols=True, smoothing=0.05, desc="sweep")
        self.bar.set_postfix(failed=failed, refresh=False)

    def update(self, failed: bool, new: bool = True) -> None:
        self.done += 1
        self.failed += failed
        self.new += new
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed, refresh=False)
            self.bar.update(1)
        elif time.time() - self.last > 1.0 or self.done == self.total:
            self._line()

    def _line(self) -> None:
        self.last = time.time()
        elapsed = self.last - self.start
        remaining = self.total - self.done
        eta = (f"{remaining * elapsed / self.new:.0f} s" if self.new else "?")
        end = "\r" if sys.stderr.isatty() and remaining else "\n"
        print(f"sweep: {self.done}/{self.total} done, {self.failed} failed, ETA {eta}",
              end=end, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@contextlib.contextmanager
def dask_client(workers: typing.Optional[int] = None, scheduler: typing.Optional[str] = None):
    """A Client of an existing scheduler, else of a local cluster of worker processes."""
    from distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)
    if scheduler:
        with Client(scheduler, timeout="60s") as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    # pydrake leaks ~2.4 MB per diagram built and run (reference cycles through C++ that
    # Python's collector cannot free: RobotLocomotion/drake#14387, #23161): a worker of a
    # 10,000-run sweep grows by ~12 GB. Run such a sweep in slices (--limit 3000, then
    # 6000, ...: each invocation resumes with fresh workers). Replacing workers at a memory
    # bound (Dask's nanny) lost tasks here and hung the sweep; not used.
    # The scheduler's HTTP server (health checks; no dashboard) on a free local port.
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR,
                      scheduler_kwargs={"dashboard": False,
                                        "dashboard_address": "127.0.0.1:0"}) as cluster, \
            Client(cluster) as client:
        yield client

# Row columns written by the runner (variant axes must not take these names).


def _row(case: Case, result: dict) -> dict:
    return {"id": case.run_id, "case": case.index, "name": case.name, **case.params, **result}


def _parse_save(save_logs_for):
    if save_logs_for is None:
        return 0, None
    if isinstance(save_logs_for, int):
        return save_logs_for, None
    count, by = save_logs_for
    return int(count), by


def run_sweep(spec_path, out_dir, *, workers: typing.Optional[int] = None,
              scheduler: typing.Optional[str] = None, limit: typing.Optional[int] = None,
              save_logs_for=None, html: bool = True, progress: bool = True,
              timeout: typing.Optional[float] = None, retry_failed: bool = False) -> list[dict]:
    """Runs (or resumes) a sweep; returns the rows of DIR/results.jsonl in case order.

    `timeout`: wall-clock seconds per run (run_scenario's wall_timeout); `retry_failed`:
    run the failed runs of earlier invocations again.

    `save_logs_for`: N or (N, metric): re-run the N worst runs of this invocation (see
    worst_first) and save DIR/runs/<id>.npz (+ .html when `html`, + .yaml).
    Raises InputError on a bad sweep file.

    A task that kills its worker is retried by Dask on another worker and recorded as
    failed after the scheduler's allowed failures. A local cluster starts worker processes
    with multiprocessing's spawn: call this under `if __name__ == "__main__":` in a script.
    """
    sweep = Sweep(spec_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    journal = Journal(out / JOURNAL)
    previous = journal.read(repair=True)
    finished = {r["id"]: r for r in previous if r.get("status") == "ok" or not retry_failed}
    _write_meta(out, sweep, limit)

    total = len(sweep) if limit is None else min(limit, len(sweep))
    texts: dict[str, str] = {}
    with dask_client(workers, scheduler) as client:
        # Window of tasks in flight: cases are resolved just ahead of the workers.
        def window():
            return max(4, 2 * sum(client.nthreads().values()))

        from distributed import as_completed

        cases = sweep.cases(limit)
        pending, done = {}, as_completed()
        seen: set[str] = set()
        bar = _Progress(total, 0, 0, progress)

        def refill():
            size = window()
            while len(pending) < size:
                case = next(cases, None)
                if case is None:
                    return
                if case.run_id in seen:
                    print(f"warning: case {case.index} repeats run {case.run_id}; skipped",
                          file=sys.stderr)
                    bar.update(failed=False, new=False)
                    continue
                seen.add(case.run_id)
                texts[case.run_id] = case.text
                if case.run_id in finished:
                    bar.update(failed=finished[case.run_id].get("status") != "ok", new=False)
                    continue
                if case.error is not None:
                    row = _row(case, {"status": "failed", "error": case.error})
                    journal.append(row)
                    finished[case.run_id] = row
                    bar.update(failed=True)
                    continue
                future = client.submit(run_case, case.text, case.run_id, timeout,
                                       key=f"erg-run-{case.run_id}", pure=False)
                pending[future.key] = case
                done.add(future)

        try:
            refill()
            while pending:
                future = next(done)
                case = pending.pop(future.key)
                try:
                    result = future.result()
                except Exception as e:  # a worker died on it, or the task was lost
                    result = {"status": "failed", "error": error_summary(e)}
                row = _row(case, result)
                journal.append(row)
                finished[case.run_id] = row
                bar.update(failed=row["status"] != "ok")
                future.release()
                refill()
        finally:
            bar.close()

        count, by = _parse_save(save_logs_for)
        if count > 0:
            rows = [finished[i] for i in texts if i in finished]
            if by and not any(isinstance(r.get(by), (int, float)) for r in rows):
                known = [k for k in column_names(rows)
                         if any(isinstance(r.get(k), float) for r in rows)]
                print(f"warning: --by: unknown metric {by!r}, no logs saved (known: "
                      f"{', '.join(known)})", file=sys.stderr)
            else:
                save_worst(client, out, worst_first(rows, by)[:count], texts, html=html)

    # Every case of this invocation was seen: record their ids, so that the table and the
    # report leave out rows of cases the sweep file no longer has.
    _write_meta(out, sweep, limit, ids=list(texts), warn=False)
    rows = current_results(out)
    write_table(out / TABLE, rows)
    return rows


def _write_meta(out: Path, sweep: Sweep, limit, ids=None, warn: bool = True) -> None:
    meta = {"spec": str(sweep.path.resolve()),
            "spec_sha256": hashlib.sha256(sweep.text.encode()).hexdigest(),
            "base": str(sweep.base_path.resolve()), "description": sweep.spec.description,
            "parameters": sweep.parameters, "grid": [p for p, _ in sweep.axes],
            "variants": [a for a, _ in sweep.variant_axes],
            "cases": len(sweep), "limit": limit}
    if ids is not None:
        meta["ids"] = ids
    path = out / META
    if path.exists() and warn:
        with contextlib.suppress(ValueError, OSError):
            old = json.loads(path.read_text())
            if old.get("spec_sha256") != meta["spec_sha256"]:
                print(f"warning: {path}: the sweep file changed since this folder was "
                      "started; rows of cases that changed stay in the journal (the table "
                      "and the report leave them out)", file=sys.stderr)
    atomic_write(path, text=True, write=lambda f: json.dump(meta, f, indent=2))


def save_worst(client, out: Path, rows: list[dict], texts: dict[str, str], *,
               html: bool = True) -> list[Path]:
    """Re-runs these rows' cases with logging on; writes DIR/runs/<id>.npz/.html/.yaml."""

    runs = out / RUNS
    todo = [r for r in rows if not (runs / f"{r['id']}.npz").exists()
            or (html and not (runs / f"{r['id']}.html").exists())]
    futures = {client.submit(rerun_case, texts[r["id"]], r["id"], html,
                             key=f"erg-rerun-{r['id']}", pure=False): r for r in todo}
    written = []
    from distributed import as_completed

    for future in as_completed(futures):
        row = futures[future]
        run_id = row["id"]
        try:
            result = future.result()
        except Exception as e:
            print(f"warning: re-running {run_id} failed: {error_summary(e)}", file=sys.stderr)
            continue
        atomic_write(runs / f"{run_id}.yaml", text=True, write=lambda f: f.write(texts[run_id]))
        save_log(runs / f"{run_id}.npz", result["log"])
        written.append(runs / f"{run_id}.npz")
        if result["html"] is not None:
            path = runs / f"{run_id}.html"
            atomic_write(path, text=True, write=lambda f: f.write(result["html"].decode()))
            written.append(path)
        again = result["metrics"]
        for key in ("violation_depth", "torque_usage"):
            if key in row and not math.isclose(again[key], row[key], rel_tol=1e-9, abs_tol=1e-12):
                print(f"warning: run {run_id}: {key} was {row[key]!r} in the sweep, "
                      f"{again[key]!r} when re-run", file=sys.stderr)
    return written


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="sweep YAML file, or a shipped sweep's name (diagrams/sweeps/)")
    parser.add_argument("--out", required=True, help="output folder (resumes a sweep found there)")
    parser.add_argument("--workers", type=int,
                        help="local worker processes (default: one per CPU; ignored with --scheduler)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="use the Dask scheduler at this address (e.g. tcp://host:8786)")
    parser.add_argument("--limit", type=int, metavar="N", help="only the first N cases")
    parser.add_argument("--timeout", type=float, metavar="S",
                        help="fail a run whose simulation takes more than S wall-clock seconds")
    parser.add_argument("--retry-failed", action="store_true",
                        help="run the failed runs of earlier invocations again")
    parser.add_argument("--save-worst", type=int, metavar="N", default=0,
                        help="re-run the N worst runs and save their logs in DIR/runs/")
    parser.add_argument("--by", metavar="METRIC",
                        help="metric for --save-worst (default: violation_depth, then torque_usage)")
    parser.add_argument("--no-html", action="store_true",
                        help="with --save-worst: no Meshcat recordings")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run_from_args(args) -> int:
    for name in ("workers", "limit"):
        value = getattr(args, name)
        if value is not None and value < 1:
            print(f"error: --{name}: must be >= 1, got {value}", file=sys.stderr)
            return 2
    if args.save_worst < 0:
        print(f"error: --save-worst: must be >= 0, got {args.save_worst}", file=sys.stderr)
        return 2
    if args.timeout is not None and not (math.isfinite(args.timeout) and args.timeout > 0):
        print(f"error: --timeout: must be > 0 s, got {args.timeout}", file=sys.stderr)
        return 2
    try:
        check_output_dir(args.out, "--out")
        rows = run_sweep(args.spec, args.out, workers=args.workers, scheduler=args.scheduler,
                         limit=args.limit, save_logs_for=(args.save_worst, args.by),
                         html=not args.no_html, progress=not args.no_progress,
                         timeout=args.timeout, retry_failed=args.retry_failed)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    failed = sum(r.get("status") != "ok" for r in rows)
    violating = sum(bool(r.get("violation_count")) for r in rows)
    print(f"{len(rows)} runs in {args.out}: {len(rows) - failed} ok, {failed} failed, "
          f"{violating} violating a constraint; table: {Path(args.out) / TABLE}")
    return 0 if failed == 0 and violating == 0 else 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="erg-drake sweep", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))
