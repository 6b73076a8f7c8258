"""Scenario files → `Scenario` (checked, loaded typed, validated) and back to YAML.

A scenario file may start from another one: `base: other.yaml` (relative to the file, else a
shipped scenario in diagrams/) loads that file's tree first and merges this file's over it,
mapping by mapping; lists and values replace the base's. So a variant states only what
differs (`exp2_wall_without_dsm` is `exp3_wall_with_dsm` with the wall term off).
"""

from __future__ import annotations

from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed

from erg_drake.errors import InputError
from erg_drake.resources import diagrams_dir
from erg_drake.schema import Scenario
from erg_drake.scenario.typed_yaml import check_tree, load_typed, parse_yaml, read_source
from erg_drake.scenario.validate import validate

BASE_KEY = "base"


def _merged(base: dict, child: dict) -> dict:
    out = dict(base)
    for key, value in child.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def _resolve_base(name: str, base_dir, source: str) -> Path:
    candidates = [Path(base_dir) / name] if base_dir is not None else []
    candidates += [diagrams_dir() / name]
    if not name.endswith((".yaml", ".yml")):  # a shipped scenario's bare name, as the CLI takes
        candidates += [diagrams_dir() / f"{name}.yaml"]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    raise InputError(source, BASE_KEY, f"base scenario {name!r} not found (relative to the "
                                       "file, or a shipped scenario in diagrams/)")


def scenario_tree(text: str, source: str, base_dir=None, _chain=()) -> dict:
    """The raw YAML tree of a scenario file with its `base` chain merged in."""
    tree = parse_yaml(text, source)
    if not isinstance(tree, dict) or BASE_KEY not in tree:
        return tree
    tree = dict(tree)
    name = tree.pop(BASE_KEY)
    if not isinstance(name, str) or not name:
        raise InputError(source, BASE_KEY, f"expected a scenario file name, got {name!r}")
    path = _resolve_base(name, base_dir, source)
    if path in _chain:
        raise InputError(source, BASE_KEY, f"{name!r} is already in the base chain (a cycle)")
    base = scenario_tree(read_source(path), str(path), path.parent, _chain + (path,))
    check_tree(base, Scenario, "", str(path))  # a bad base names its own file
    return _merged(base, tree)


def load_scenario_text(text: str, source: str = "<string>", base_dir=None) -> Scenario:
    """Parses and validates scenario YAML text; raises InputError.

    `base` files and relative human motion files are resolved against `base_dir` (the
    scenario file's folder), else the working directory, else diagrams/.
    """
    scenario = load_typed(scenario_tree(text, source, base_dir), Scenario, source)
    _resolve_files(scenario, base_dir)
    validate(scenario, source)
    return scenario


def scenario_from_log(log) -> Scenario:
    """The resolved scenario a run log records (`scenario_yaml`), typed, as it ran."""
    return load_typed(parse_yaml(str(log["scenario_yaml"]), "scenario_yaml"), Scenario,
                      "scenario_yaml")


def _resolved(name: str, base_dir) -> str:
    """A data file named in a scenario: relative to the scenario file's folder, else the
    working directory, else diagrams/ (left as given when none has it)."""
    if Path(name).is_absolute():
        return name
    candidates = [Path(base_dir) / name] if base_dir is not None else []
    candidates += [Path(name), diagrams_dir() / name]
    found = next((c for c in candidates if c.exists()), None)
    return name if found is None else str(found.resolve())


def _resolve_files(scenario: Scenario, base_dir) -> None:
    for human in scenario.humans:
        if human.file is not None:
            human.file = _resolved(human.file, base_dir)
        if human.mapping != "direct":
            human.mapping = _resolved(human.mapping, base_dir)


def load_scenario(path) -> Scenario:
    """Loads a scenario file; raises InputError naming the file, field and problem."""
    path = Path(path)
    return load_scenario_text(read_source(path), source=str(path), base_dir=path.parent)


def dump_scenario(scenario: Scenario) -> str:
    """The resolved scenario as YAML (every field, defaults included)."""
    return yaml_dump_typed(scenario)
