"""Sweep files: a base scenario, a grid, named variants and random cases (`SweepSpec`),
checked field by field against the scenario schema (see erg_drake.sweep.runner for the format).
"""


import dataclasses as dc
import math
import re
import typing
from pathlib import Path

from erg_drake.errors import InputError
from erg_drake.resources import diagrams_dir
from erg_drake.schema import Scenario
from erg_drake.scenario.typed_yaml import load_typed, parse_yaml, read_source


GridValue = typing.Optional[typing.Union[float, int, bool, str]]


@dc.dataclass
class RandomCases:
    """`count` cases of a generator in erg_drake.sweep.random_cases; case i uses seed + i."""

    kind: str = "static_obstacles"
    """The generator that makes each case from the base scenario (one of the kinds above)."""
    count: int = 1
    """How many cases (>= 1)."""
    seed: int = 0
    """The first case's seed (>= 0); case i uses seed + i, so a case is the same in any sweep."""


@dc.dataclass
class SweepSpec:
    """A sweep file: a base scenario and the cases made from it (grid × variants × random)."""

    base: str = ""
    """Required: the base scenario file, relative to the sweep file, else a shipped scenario
    in diagrams/."""
    description: str = ""
    """One line for a reader; `erg-drake sweep-report` prints it in its title."""
    duration: typing.Optional[float] = None
    """Overrides every case's duration [s] (> 0), random cases' included; null: each case's
    own."""
    grid: typing.Optional[dict[str, list[GridValue]]] = None
    """Dotted Scenario field path (list items as name[i], e.g. obstacles.walls[0].offset) →
    the values it takes: every combination is a case, the last path varying fastest. A path
    names a scalar field (a list item must exist in the base); its values are numbers,
    booleans, strings or null, checked against the field's type, without duplicates."""
    # Filled from the checked YAML, not by the typed loader (it has no scalar-or-list type).
    variants: typing.Optional[dict[str, dict[str, dict[str, GridValue]]]] = None
    """Axis name → variant name → {dotted field path: value (a list for a list field)}: each
    case takes one variant of every axis (settings that go together), and the axis's row
    column holds the variant's name. An axis name is an identifier that is no grid path or
    row column (id, case, name, status, error, random.seed); no two axes set the same path,
    and no variant sets a grid path."""
    random: typing.Optional[RandomCases] = None
    """Seeded random cases, each met by every variant and grid point; null: the base alone."""


RANDOM_KIND_NAMES = ("static_obstacles", "human_approach", "human_task", "certify_human",
                     "uncertain_static", "uncertain_static_outside")

ROW_KEYS = ("id", "case", "name", "status", "error")  # row columns a variant axis cannot be named
SPEC_KEYS = tuple(f.name for f in dc.fields(SweepSpec))

RANDOM_KEYS = tuple(f.name for f in dc.fields(RandomCases))

_PART = re.compile(r"^([A-Za-z_]\w*)((?:\[\d+\])*)$")


def unwrap_optional(schema):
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
        schema = unwrap_optional(schema)
        if not dc.is_dataclass(schema):
            raise ValueError(f"{where} is not a mapping, it has no field {name!r}")
        hints = typing.get_type_hints(schema)
        if name not in hints:
            raise ValueError(f"unknown field {name!r} in {where or 'the scenario'} "
                             f"(known: {', '.join(hints)})")
        schema, where = hints[name], f"{where}.{name}" if where else name
        for i in indices:
            schema = unwrap_optional(schema)
            if typing.get_origin(schema) is not list:
                raise ValueError(f"{where} is not a list")
            (schema,) = typing.get_args(schema)
            where += f"[{i}]"
    base = unwrap_optional(schema)
    if lists and typing.get_origin(base) is list and typing.get_args(base)[0] in (float, int, bool, str):
        return schema
    if base not in (float, int, bool, str):
        raise ValueError(f"not a scalar field ({getattr(schema, '__name__', schema)}); "
                         "sweep its items or fields instead, e.g. robot.initial_q[0]")
    return schema


def _value_problem(value, schema) -> typing.Optional[str]:
    """Why `value` cannot be assigned to a field of type `schema`, or None."""
    optional = unwrap_optional(schema) is not schema
    base = unwrap_optional(schema)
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
    base = unwrap_optional(schema)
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


def resolve_sweep_path(name) -> Path:
    """A sweep file as given, or the name of a shipped sweep in diagrams/sweeps/."""
    path = Path(name)
    if path.exists() and not path.is_dir():  # a folder (say, a sweep's output) is no sweep file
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
        if axis in grid or axis in ("random.seed",) + ROW_KEYS:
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
    # The typed loader has no field of scalars-or-lists: variants are taken as checked above.
    spec = load_typed(raw, SweepSpec, source)
    if variants is not None:
        spec.variants = {axis: {name: dict(changes or {}) for name, changes in named.items()}
                         for axis, named in variants.items()}
    return spec


def load_sweep_spec(path) -> SweepSpec:
    path = Path(path)
    return load_sweep_spec_text(read_source(path), source=str(path))
