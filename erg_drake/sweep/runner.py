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
(random_human_approach_case).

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

import argparse
import contextlib
import copy
import csv
import dataclasses as dc
import hashlib
import itertools
import json
import logging
import math
import os
import re
import sys
import tempfile
import time
import traceback
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from erg_drake.resources import diagrams_dir
from erg_drake.scenario.schema import Scenario
from erg_drake.errors import InputError
from erg_drake.scenario.load import dump_scenario, load_scenario
from erg_drake.scenario.typed_yaml import parse_yaml, read_source
from erg_drake.scenario.validate import validate

JOURNAL = "results.jsonl"
TABLE = "results.csv"
META = "sweep.json"
RUNS = "runs"
ID_LENGTH = 12

# Row columns that depend on the machine and its load, not on the case.
TIMING_COLUMNS = ("wall_time_s", "realtime_factor", "erg_compute_median_s",
                  "erg_compute_p99_s", "worker", "warm")

GridValue = typing.Optional[typing.Union[float, int, bool, str]]


@dc.dataclass
class RandomCases:
    """`count` cases of a generator in erg_drake.random_cases; case i uses seed + i."""

    kind: str = "static_obstacles"
    count: int = 1
    seed: int = 0


@dc.dataclass
class SweepSpec:
    # Base scenario file: relative to the sweep file, else a shipped one in diagrams/.
    base: str = ""
    description: str = ""
    # Overrides every case's duration [s].
    duration: typing.Optional[float] = None
    # Dotted Scenario field path (list items as name[i]) -> the values it takes.
    grid: typing.Optional[dict[str, list[GridValue]]] = None
    # Axis name -> variant name -> {dotted field path: value (a list for a list field)};
    # filled from the checked YAML, not by the typed loader.
    variants: typing.Optional[dict[str, dict[str, dict[str, GridValue]]]] = None
    random: typing.Optional[RandomCases] = None


def _random_kinds():
    from erg_drake.sweep import random_cases

    return {"static_obstacles": random_cases.random_static_case,
            "human_approach": random_cases.random_human_approach_case}


RANDOM_KIND_NAMES = ("static_obstacles", "human_approach")
SPEC_KEYS = tuple(f.name for f in dc.fields(SweepSpec))
RANDOM_KEYS = tuple(f.name for f in dc.fields(RandomCases))


# ---------------------------------------------------------------------------------------
# Field paths into the Scenario dataclass.

_PART = re.compile(r"^([A-Za-z_]\w*)((?:\[\d+\])*)$")


def _unwrap_optional(schema):
    if typing.get_origin(schema) is typing.Union:
        options = [a for a in typing.get_args(schema) if a is not type(None)]
        if len(options) == 1:
            return options[0]
    return schema


def _parse_path(path: str) -> list[tuple[str, list[int]]]:
    parts = []
    for part in path.split("."):
        match = _PART.match(part)
        if not match:
            raise ValueError("not a field path (use names and [index], e.g. "
                             "obstacles.walls[0].offset)")
        parts.append((match.group(1), [int(i) for i in re.findall(r"\d+", match.group(2))]))
    return parts


def field_schema(path: str, lists: bool = False):
    """The type of the Scenario field at a dotted path; ValueError if it is not a scalar
    (or, with `lists`, a list of scalars)."""
    schema, where = Scenario, ""
    for name, indices in _parse_path(path):
        schema = _unwrap_optional(schema)
        if not dc.is_dataclass(schema):
            raise ValueError(f"{where} is not a mapping, it has no field {name!r}")
        hints = typing.get_type_hints(schema)
        if name not in hints:
            raise ValueError(f"unknown field {name!r} in {where or 'the scenario'} "
                             f"(known: {', '.join(hints)})")
        schema, where = hints[name], f"{where}.{name}" if where else name
        for i in indices:
            schema = _unwrap_optional(schema)
            if typing.get_origin(schema) is not list:
                raise ValueError(f"{where} is not a list")
            (schema,) = typing.get_args(schema)
            where += f"[{i}]"
    base = _unwrap_optional(schema)
    if lists and typing.get_origin(base) is list and typing.get_args(base)[0] in (float, int, bool, str):
        return schema
    if base not in (float, int, bool, str):
        raise ValueError(f"not a scalar field ({getattr(schema, '__name__', schema)}); "
                         "sweep its items or fields instead, e.g. robot.initial_q[0]")
    return schema


def _value_problem(value, schema) -> typing.Optional[str]:
    """Why `value` cannot be assigned to a field of type `schema`, or None."""
    optional = _unwrap_optional(schema) is not schema
    base = _unwrap_optional(schema)
    if typing.get_origin(base) is list:
        if value is None and optional:
            return None
        if not isinstance(value, list):
            return f"expected a list, got {value!r}"
        (item,) = typing.get_args(base)
        for i, element in enumerate(value):
            problem = _value_problem(element, item)
            if problem:
                return f"item {i}: {problem}"
        return None
    if value is None:
        return None if optional else f"expected a {base.__name__}, got null"
    if base is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"expected a number, got {value!r}"
        if not math.isfinite(value):
            return f"must be finite, got {value!r}"
    elif base is int:
        if isinstance(value, bool) or not isinstance(value, int):
            return f"expected an integer, got {value!r}"
    elif base is bool:
        if not isinstance(value, bool):
            return f"expected true or false, got {value!r}"
    elif base is str and not isinstance(value, str):
        return f"expected a string, got {value!r}"
    return None


def set_field(scenario: Scenario, path: str, value) -> None:
    """Assigns `value` to the field at `path` (ValueError if the path is not in scenario)."""
    parts = _parse_path(path)
    schema = field_schema(path, lists=True)
    base = _unwrap_optional(schema)
    if value is not None and base is float:
        value = float(value)
    elif value is not None and typing.get_origin(base) is list:
        value = [float(v) if typing.get_args(base)[0] is float else v for v in value]
    target, where = scenario, ""
    for k, (name, indices) in enumerate(parts):
        last = k == len(parts) - 1
        if target is None:
            raise ValueError(f"{where} is null in the base scenario")
        if last and not indices:
            setattr(target, name, value)
            return
        where = f"{where}.{name}" if where else name
        target = getattr(target, name)
        for n, i in enumerate(indices):
            if target is None:
                raise ValueError(f"{where} is null in the base scenario")
            if i >= len(target):
                raise ValueError(f"index {i} is out of range: {where} has {len(target)} "
                                 f"item{'s' if len(target) != 1 else ''} in the base scenario")
            if last and n == len(indices) - 1:
                target[i] = value
                return
            target = target[i]
            where += f"[{i}]"


# ---------------------------------------------------------------------------------------
# The sweep file.


def resolve_sweep_path(name) -> Path:
    """A sweep file as given, or the name of a shipped sweep in diagrams/sweeps/."""
    path = Path(name)
    if path.exists():
        return path
    shipped = diagrams_dir() / "sweeps" / path.name
    for candidate in (shipped, shipped.with_suffix(".yaml")):
        if candidate.exists():
            return candidate
    return path


def _check_raw(raw, source: str) -> None:
    """Structure and value types of the raw YAML, with errors that name the field."""
    if not isinstance(raw, dict):
        raise InputError(source, "(top level)", f"expected a mapping, got {type(raw).__name__}")
    for key in raw:
        if key not in SPEC_KEYS:
            raise InputError(source, str(key), f"unknown key (known: {', '.join(SPEC_KEYS)})")
    if not isinstance(raw.get("base"), str) or not raw["base"]:
        raise InputError(source, "base", "required: the base scenario file")
    if not isinstance(raw.get("description", ""), str):
        raise InputError(source, "description", "expected a string")
    duration = raw.get("duration")
    if duration is not None:
        if isinstance(duration, bool) or not isinstance(duration, (int, float)):
            raise InputError(source, "duration", f"expected a number, got {duration!r}")
        if not (math.isfinite(duration) and duration > 0):
            raise InputError(source, "duration", f"must be > 0 and finite, got {duration!r}")
    grid, random, variants = raw.get("grid"), raw.get("random"), raw.get("variants")
    if grid is None and random is None and variants is None:
        raise InputError(source, "", "give a grid, variants, random cases, or a mix")
    if grid is not None:
        if not isinstance(grid, dict) or not grid:
            raise InputError(source, "grid", "expected a mapping from field paths to value lists")
        for path, values in grid.items():
            field = f"grid.{path}"
            try:
                schema = field_schema(str(path))
            except ValueError as e:
                raise InputError(source, field, str(e)) from None
            if not isinstance(values, list) or not values:
                raise InputError(source, field, f"expected a non-empty list of values, got {values!r}")
            for i, value in enumerate(values):
                problem = _value_problem(value, schema)
                if problem:
                    raise InputError(source, f"{field}[{i}]", problem)
                if value in values[:i]:
                    raise InputError(source, f"{field}[{i}]", f"duplicate value {value!r}")
    if variants is not None:
        _check_variants(variants, grid or {}, source)
    if random is not None:
        if not isinstance(random, dict):
            raise InputError(source, "random", f"expected a mapping, got {random!r}")
        for key, value in random.items():
            if key not in RANDOM_KEYS:
                raise InputError(source, f"random.{key}",
                                    f"unknown key (known: {', '.join(RANDOM_KEYS)})")
        kind = random.get("kind", RandomCases.kind)
        if kind not in RANDOM_KIND_NAMES:
            raise InputError(source, "random.kind",
                                f"unknown kind {kind!r} (known: {', '.join(RANDOM_KIND_NAMES)})")
        for key, minimum in (("count", 1), ("seed", 0)):
            value = random.get(key, getattr(RandomCases, key))
            if isinstance(value, bool) or not isinstance(value, int):
                raise InputError(source, f"random.{key}", f"expected an integer, got {value!r}")
            if value < minimum:
                raise InputError(source, f"random.{key}", f"must be >= {minimum}, got {value}")


_AXIS_NAME = re.compile(r"^[A-Za-z_]\w*$")


def _check_variants(variants, grid, source: str) -> None:
    if not isinstance(variants, dict) or not variants:
        raise InputError(source, "variants",
                            "expected a mapping from axis names to named variants")
    for axis, named in variants.items():
        field = f"variants.{axis}"
        if not isinstance(axis, str) or not _AXIS_NAME.match(axis):
            raise InputError(source, field, "an axis name is a plain identifier (it becomes "
                                "a row column), e.g. fault")
        if axis in grid or axis in ("random.seed",) + _ROW_KEYS:
            raise InputError(source, field, f"the axis name {axis!r} is already a row column")
        if not isinstance(named, dict) or not named:
            raise InputError(source, field, "expected a mapping from variant names to "
                                "{field path: value} mappings")
        for name, changes in named.items():
            where = f"{field}.{name}"
            if not isinstance(name, str) or not name:
                raise InputError(source, where, "a variant name is a non-empty string")
            if changes is None:
                changes = {}
            if not isinstance(changes, dict):
                raise InputError(source, where, f"expected a mapping of field values, got {changes!r}")
            for path, value in changes.items():
                try:
                    schema = field_schema(str(path), lists=True)
                except ValueError as e:
                    raise InputError(source, f"{where}.{path}", str(e)) from None
                if path in grid:
                    raise InputError(source, f"{where}.{path}", "is also a grid axis")
                problem = _value_problem(value, schema)
                if problem:
                    raise InputError(source, f"{where}.{path}", problem)
    paths = {}
    for axis, named in variants.items():
        for changes in named.values():
            for path in changes or {}:
                other = paths.setdefault(path, axis)
                if other != axis:
                    raise InputError(source, f"variants.{axis}", f"sets {path}, which axis "
                                        f"{other!r} sets too (a case would depend on their order)")


def load_sweep_spec_text(text: str, source: str = "<sweep>") -> SweepSpec:
    """Parses and checks sweep YAML text; raises InputError("file: field: problem")."""
    raw = parse_yaml(text, source)
    _check_raw(raw, source)
    variants = raw.pop("variants", None)
    try:
        # The typed loader has no field of scalars-or-lists: variants are taken as checked.
        spec = yaml_load_typed(schema=SweepSpec, data=text) if variants is None else \
            yaml_load_typed(schema=SweepSpec, data=json.dumps(raw))
    except Exception as e:  # structural errors are caught above; keep any other one short
        raise InputError(source, "", str(e).splitlines()[0]) from None
    if variants is not None:
        spec.variants = {axis: {name: dict(changes or {}) for name, changes in named.items()}
                         for axis, named in variants.items()}
    return spec


def load_sweep_spec(path) -> SweepSpec:
    path = Path(path)
    return load_sweep_spec_text(read_source(path), source=str(path))


# ---------------------------------------------------------------------------------------
# Cases.


@dc.dataclass
class Case:
    index: int
    run_id: str
    name: str
    params: dict
    # The resolved scenario, as shipped to the worker.
    text: str
    # Set when the case could not be resolved (it is recorded as failed, not run).
    error: typing.Optional[str] = None


def run_id_of(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:ID_LENGTH]


def portable_text(scenario: Scenario) -> str:
    """dump_scenario, with human motion files under diagrams/ relative to it.

    So the text (and the run id) does not depend on where erg_drake is installed, and a
    worker on another machine finds the file in its own diagrams/.
    """
    shipped = diagrams_dir().resolve()
    if any(h.file and Path(h.file).is_absolute() for h in scenario.humans):
        scenario = copy.deepcopy(scenario)
        for human in scenario.humans:
            if human.file and Path(human.file).is_absolute():
                with contextlib.suppress(ValueError):
                    human.file = str(Path(human.file).resolve().relative_to(shipped))
    return dump_scenario(scenario)


class Sweep:
    """A loaded sweep file: its base scenario and a lazy sequence of resolved cases."""

    def __init__(self, spec_path):
        self.path = resolve_sweep_path(spec_path)
        self.source = str(self.path)
        self.spec = load_sweep_spec(self.path)
        self.text = self.path.read_text()
        base = Path(self.spec.base)
        candidates = [base] if base.is_absolute() else [self.path.parent / base,
                                                        diagrams_dir() / base]
        found = next((c for c in candidates if c.exists()), None)
        if found is None:
            raise InputError(self.source, "base",
                                f"scenario file {self.spec.base!r} not found (looked in "
                                f"{', '.join(str(c.parent) for c in candidates)})")
        self.base_path = found
        self.base = load_scenario(found)
        self.axes = [(path, [float(v) if v is not None and _unwrap_optional(field_schema(path))
                             is float else v for v in values])
                     for path, values in (self.spec.grid or {}).items()]
        for path, values in self.axes:  # paths into lists must exist in the base
            try:
                set_field(copy.deepcopy(self.base), path, values[0])
            except ValueError as e:
                raise InputError(self.source, f"grid.{path}", str(e)) from None
        # [(axis, [(variant name, {path: value})])]
        self.variant_axes = [(axis, list(named.items()))
                             for axis, named in (self.spec.variants or {}).items()]
        for axis, named in self.variant_axes:
            for name, changes in named:
                for path, value in changes.items():
                    try:
                        set_field(copy.deepcopy(self.base), path, value)
                    except ValueError as e:
                        raise InputError(self.source, f"variants.{axis}.{name}.{path}",
                                            str(e)) from None

    @property
    def parameters(self) -> list[str]:
        """The swept parameters, as row columns: random.seed, variant axes, grid paths."""
        names = [axis for axis, _ in self.variant_axes] + [path for path, _ in self.axes]
        return (["random.seed"] if self.spec.random else []) + names

    def __len__(self) -> int:
        count = self.spec.random.count if self.spec.random else 1
        return (count * math.prod(len(named) for _, named in self.variant_axes)
                * math.prod(len(values) for _, values in self.axes))

    def cases(self, limit: typing.Optional[int] = None) -> typing.Iterator[Case]:
        """The cases in order (random case outer, then variant axes, last grid axis
        fastest), resolved lazily."""
        total = len(self) if limit is None else min(limit, len(self))
        random = self.spec.random
        seeds = range(random.seed, random.seed + random.count) if random else [None]
        points = [(variants, values) for variants in itertools.product(
                      *[named for _, named in self.variant_axes])
                  for values in itertools.product(*[values for _, values in self.axes])]
        index = 0
        for seed in seeds:
            if index >= total:
                return
            base, base_error = self.base, None
            if seed is not None:
                try:
                    base = _random_kinds()[random.kind](self.base, seed=seed)
                except Exception as e:
                    base_error = error_summary(e)
            for variants, point in points:
                if index >= total:
                    return
                params = ({"random.seed": seed} if seed is not None else {})
                changes = {}
                for (axis, _), (name, fields) in zip(self.variant_axes, variants):
                    params[axis] = name
                    changes.update(fields)
                grid = {path: value for (path, _), value in zip(self.axes, point)}
                params.update(grid)
                changes.update(grid)
                yield self._case(index, base, base_error, params, changes)
                index += 1

    def case_for(self, params: dict) -> Case:
        """The one case with these row parameters (every column of `parameters`), e.g.
        {"random.seed": 2, "fault": "none", "erg.dsm_tightening": 0.1}; ValueError if the
        sweep has no such case."""
        if set(params) != set(self.parameters):
            raise ValueError(f"give exactly the parameters {self.parameters}, got {sorted(params)}")
        random = self.spec.random
        offset = 0
        base, error = self.base, None
        if random:
            seed = params["random.seed"]
            if not (isinstance(seed, int) and random.seed <= seed < random.seed + random.count):
                raise ValueError(f"random.seed {seed!r} is not in this sweep")
            offset = seed - random.seed
            try:
                base = _random_kinds()[random.kind](self.base, seed=seed)
            except Exception as e:
                error = error_summary(e)
        position, changes, ordered = 0, {}, ({"random.seed": params["random.seed"]} if random else {})
        axes = [(axis, [name for name, _ in named], dict(named)) for axis, named in self.variant_axes]
        axes += [(path, values, None) for path, values in self.axes]
        for axis, choices, named in axes:
            value = params[axis]
            matches = [i for i, c in enumerate(choices)
                       if c == value and isinstance(c, bool) == isinstance(value, bool)]
            if not matches:
                raise ValueError(f"{axis}: {value!r} is not one of {choices}")
            position = position * len(choices) + matches[0]
            ordered[axis] = choices[matches[0]]
            changes.update(named[value] if named is not None else {axis: choices[matches[0]]})
        per_seed = math.prod(len(choices) for _, choices, _ in axes)
        return self._case(offset * per_seed + position, base, error, ordered, changes)

    def _case(self, index, base, error, params, changes) -> Case:
        scenario = copy.deepcopy(base)
        if error is None:
            try:
                for path, value in changes.items():
                    set_field(scenario, path, value)
                if self.spec.duration is not None:
                    scenario.duration = float(self.spec.duration)
                if changes:  # (random cases come validated; the duration is checked)
                    validate(scenario, source=scenario.name)
            except Exception as e:
                error = error_summary(e)
        text = portable_text(scenario)
        if error is not None:  # the id must still differ per case
            text += f"# unresolved case {index} of {self.source}: {params}\n"
        return Case(index=index, run_id=run_id_of(text), name=scenario.name,
                    params=params, text=text, error=error)


# ---------------------------------------------------------------------------------------
# One run (in a worker).


def error_summary(error: BaseException) -> str:
    """One line: exception type, first line of its message, innermost frame."""
    message = str(error).strip().splitlines()
    text = f"{type(error).__name__}: {message[0] if message else ''}".rstrip(": ")
    frames = traceback.extract_tb(error.__traceback__)
    if frames:
        frame = frames[-1]
        text += f" (at {Path(frame.filename).name}:{frame.lineno} in {frame.name})"
    return text


def violation_depth(metrics: dict) -> float:
    """The largest amount by which a usage ratio exceeds 1 or a margin/clearance is < 0.

    Zero when nothing is violated; mixed units (ratio, rad, m) as run_metrics reports them.
    """
    excess = [metrics[k] - 1.0 for k in metrics if k.endswith("_usage")]
    excess += [-metrics[k] for k in metrics if k.endswith(("_margin", "_clearance"))]
    return max([0.0] + [float(x) for x in excess if math.isfinite(x)])


def _constraint_of(column: str) -> str:
    """run_metrics column -> constraint name (torque_usage -> torque, wall_clearance -> wall)."""
    for suffix in ("_usage", "_margin", "_clearance"):
        if column.endswith(suffix):
            return column[: -len(suffix)]
    return ""


def metrics_row(log: dict) -> dict:
    """run_metrics flattened into row columns, plus violation depth and ERG compute time."""
    import numpy as np
    import yaml

    from erg_drake.judge.metrics import enforced_constraints, run_metrics

    metrics = run_metrics(log)
    violations = metrics.pop("violations")
    row = {k: float(v) for k, v in metrics.items()}
    row["violations"] = ";".join(violations)
    row["violation_count"] = len(violations)
    row["violation_depth"] = violation_depth(row)
    # The same over the constraints the controller enforces (what a robustness table counts).
    enforced = enforced_constraints(yaml.safe_load(str(log["scenario_yaml"])) or {})
    row["enforced_violations"] = ";".join(v for v in violations if v in enforced)
    row["enforced_violation_count"] = sum(v in enforced for v in violations)
    row["enforced_violation_depth"] = violation_depth(
        {k: v for k, v in row.items() if _constraint_of(k) in enforced})
    usage = [row[k] for k in row if k.endswith("_usage") and _constraint_of(k) in enforced]
    row["enforced_usage"] = max(usage) if usage else math.nan
    if "braking_diagnostics" in log:  # seed 001's promises, as braking_* columns
        from erg_drake.judge.metrics import braking_metrics

        row.update({f"braking_{k}": float(v) for k, v in braking_metrics(log).items()})
    compute = np.asarray(log.get("erg_compute_s", []), float)[1:]
    row["erg_compute_median_s"] = float(np.median(compute)) if compute.size else math.nan
    row["erg_compute_p99_s"] = float(np.percentile(compute, 99)) if compute.size else math.nan
    return row


_RUNS_IN_PROCESS = [0]


def _worker_name() -> str:
    import socket

    return f"{socket.gethostname()}:{os.getpid()}"


def run_case(text: str, run_id: str, timeout: typing.Optional[float] = None) -> dict:
    """Builds and runs one resolved scenario; never raises: failures (a wall-clock
    `timeout` [s] too) become a row."""
    from erg_drake.sim.runlog import run_scenario
    from erg_drake.scenario.load import load_scenario_text

    logging.getLogger("drake").setLevel(logging.WARNING)
    warm = _RUNS_IN_PROCESS[0] > 0
    _RUNS_IN_PROCESS[0] += 1
    start = time.perf_counter()
    try:
        result = run_scenario(load_scenario_text(text, source=run_id), quiet=True,
                              wall_timeout=timeout)
        measured = {"sim_time_s": result.sim_time_s, "realtime_factor": result.realtime_factor,
                    **metrics_row(result.log)}
        status, error = "ok", ""
    except Exception as e:
        measured, status, error = {}, "failed", error_summary(e)
    return {"status": status, "error": error, "wall_time_s": time.perf_counter() - start,
            **measured, "worker": _worker_name(), "warm": warm}


def rerun_case(text: str, run_id: str, html: bool = True) -> dict:
    """Runs a case again with logging on: its log, metrics and HTML recording (bytes)."""
    from erg_drake.sim.runlog import run_scenario
    from erg_drake.scenario.load import load_scenario_text

    logging.getLogger("drake").setLevel(logging.WARNING)
    scenario = load_scenario_text(text, source=run_id)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{run_id}.html" if html else None
        result = run_scenario(scenario, quiet=True, html=path)
        recording = path.read_bytes() if html else None
    return {"log": result.log, "html": recording, "metrics": metrics_row(result.log)}


# ---------------------------------------------------------------------------------------
# The journal and the table.


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


class Journal:
    """Append-only JSON lines, one row per finished run, fsync'ed per row.

    Reading keeps one row per run id: the first, unless it failed and a later row exists
    (a retry)."""

    def __init__(self, path):
        self.path = Path(path)

    def read(self, repair: bool = False) -> list[dict]:
        """The rows, one per run id. A torn last line (a killed writer) is ignored, and
        cut off the file when `repair`."""
        if not self.path.exists():
            return []
        data = self.path.read_bytes()
        rows, seen, good_end, offset = [], {}, 0, 0
        for number, line in enumerate(data.splitlines(keepends=True), start=1):
            end = offset + len(line)
            complete = line.endswith(b"\n")
            try:
                row = json.loads(line) if line.strip() else None
                if row is not None and not isinstance(row, dict):
                    raise ValueError(line)
            except ValueError:
                row = None
                if complete and end < len(data):
                    raise InputError(str(self.path), f"line {number}",
                                        "not a JSON row (the journal is damaged)") from None
            if row is not None and complete:
                position = seen.get(row.get("id"))
                if position is None:
                    seen[row.get("id")] = len(rows)
                    rows.append(row)
                elif rows[position].get("status") != "ok":  # a retry of a failed run
                    rows[position] = row
                good_end = end
            elif not line.strip() and complete:
                good_end = end
            offset = end
        if repair and good_end < len(data):
            with open(self.path, "r+b") as f:
                f.truncate(good_end)
                f.flush()
                os.fsync(f.fileno())
        return rows

    def append(self, row: dict) -> None:
        line = json.dumps(row, allow_nan=True) + "\n"
        new = not self.path.exists()
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())
        if new:
            _fsync_dir(self.path.parent)


def read_results(out_dir) -> list[dict]:
    """The rows of a sweep folder, in case order."""
    rows = Journal(Path(out_dir) / JOURNAL).read()
    return sorted(rows, key=lambda r: (r.get("case", math.inf), r.get("id", "")))


def _columns(rows: list[dict]) -> list[str]:
    columns = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    return list(columns)


def _atomic_text(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_table(path, rows: list[dict]) -> None:
    """The rows as CSV (booleans as true/false, missing values empty)."""
    columns = _columns(rows)

    def cell(value):
        if isinstance(value, bool):
            return "true" if value else "false"
        return "" if value is None else value

    def write(f):
        writer = csv.writer(f)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([cell(row.get(c)) for c in columns])

    _atomic_text(Path(path), write)


# ---------------------------------------------------------------------------------------
# Ranking (shared with the report).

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


# ---------------------------------------------------------------------------------------
# Progress.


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


# ---------------------------------------------------------------------------------------
# The runner.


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
    # The scheduler's HTTP server (health checks; no dashboard) on a free local port.
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR,
                      scheduler_kwargs={"dashboard": False,
                                        "dashboard_address": "127.0.0.1:0"}) as cluster, \
            Client(cluster) as client:
        yield client


# Row columns written by the runner (variant axes must not take these names).
_ROW_KEYS = ("id", "case", "name", "status", "error")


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
                known = [k for k in _columns(rows)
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


def current_results(out_dir, rows: typing.Optional[list[dict]] = None) -> list[dict]:
    """read_results (or the given rows of it), without rows of cases that are not in the
    sweep's last finished invocation (the journal keeps rows of cases a changed sweep file
    no longer has)."""
    rows = read_results(out_dir) if rows is None else rows
    try:
        ids = json.loads((Path(out_dir) / META).read_text()).get("ids")
    except (OSError, ValueError):
        ids = None
    if ids is None:
        return rows
    keep = set(ids)
    return [r for r in rows if r.get("id") in keep]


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
    _atomic_text(path, lambda f: json.dump(meta, f, indent=2))


def save_worst(client, out: Path, rows: list[dict], texts: dict[str, str], *,
               html: bool = True) -> list[Path]:
    """Re-runs these rows' cases with logging on; writes DIR/runs/<id>.npz/.html/.yaml."""
    from erg_drake.sim.runlog import save_log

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
        _atomic_text(runs / f"{run_id}.yaml", lambda f: f.write(texts[run_id]))
        save_log(runs / f"{run_id}.npz", result["log"])
        written.append(runs / f"{run_id}.npz")
        if result["html"] is not None:
            path = runs / f"{run_id}.html"
            _atomic_text(path, lambda f: f.write(result["html"].decode()))
            written.append(path)
        again = result["metrics"]
        for key in ("violation_depth", "torque_usage"):
            if key in row and not math.isclose(again[key], row[key], rel_tol=1e-9, abs_tol=1e-12):
                print(f"warning: run {run_id}: {key} was {row[key]!r} in the sweep, "
                      f"{again[key]!r} when re-run", file=sys.stderr)
    return written


# ---------------------------------------------------------------------------------------
# Command line.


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


if __name__ == "__main__":
    # Through the imported module, so tasks refer to erg_drake.sweep and not to __main__.
    from erg_drake.sweep.runner import main as _main

    sys.exit(_main())
