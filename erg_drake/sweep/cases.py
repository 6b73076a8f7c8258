"""A sweep's cases: every grid point × variant × random case resolved to a full scenario,
with a stable run id (the SHA-256 of its YAML).
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses as dc
import hashlib
import itertools
import math
import typing
from pathlib import Path

from erg_drake.errors import InputError
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import dump_scenario, load_scenario
from erg_drake.schema import Scenario
from erg_drake.scenario.validate import validate
from erg_drake.sweep import random_cases
from erg_drake.sweep.spec import (
    field_schema, load_sweep_spec, resolve_sweep_path, set_field, unwrap_optional)
from erg_drake.sweep.worker import error_summary


ID_LENGTH = 12


def _random_kinds():

    return {"static_obstacles": random_cases.random_static_case,
            "human_approach": random_cases.random_human_approach_case,
            "human_task": random_cases.random_human_task_case,
            "certify_human": random_cases.random_certify_human_case,
            "uncertain_static": random_cases.random_uncertain_static_case,
            "uncertain_static_outside": random_cases.random_uncertain_static_outside_case}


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
    """dump_scenario, with human motion and marker mapping files under diagrams/ relative
    to it.

    So the text (and the run id) does not depend on where erg_drake is installed, and a
    worker on another machine finds the file in its own diagrams/.
    """
    shipped = diagrams_dir().resolve()

    def portable(name):
        if name and Path(name).is_absolute():
            with contextlib.suppress(ValueError):
                return str(Path(name).resolve().relative_to(shipped))
        return name

    scenario = copy.deepcopy(scenario)
    for human in scenario.humans:
        human.file, human.mapping = portable(human.file), portable(human.mapping)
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
        self.axes = [(path, [float(v) if v is not None and unwrap_optional(field_schema(path))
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
