"""YAML files read against typed schemas: dataclasses and Drake's own config structs.

`load_typed(tree, schema, source)` checks a parsed YAML tree against the schema (unknown
keys, types, finite numbers; numbers in any YAML spelling) and loads the checked tree with
Drake's `yaml_load_typed`. A schema is a dataclass or a struct bound with Drake's
`DefAttributesUsingSerialize` (`MultibodyPlantConfig`, `SimulatorConfig`, ...), nesting
lists, `dict[str, ...]`, `Optional`, unions of scalars, floats, ints, bools and strings.
Every problem is one InputError line "file: field: problem". Scenario and sweep files both
read through here.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import math
import re
import typing
from pathlib import Path

import yaml
from pydrake.common import yaml as drake_yaml
from pydrake.common.yaml import yaml_load_typed

from erg_drake.errors import InputError

# YAML 1.1 (PyYAML) reads an exponent without a dot, such as 1e9, as a string; YAML 1.2
# and every user read it as a number.
_DECIMAL = re.compile(r"[-+]?(\.[0-9]+|[0-9][0-9_]*(\.[0-9_]*)?)([eE][-+]?[0-9]+)?")
_SCALARS = (float, int, bool, str)


def read_source(path) -> str:
    """A YAML file's text; InputError when it is missing, unreadable or not text."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(path, "", "file not found") from None
    except IsADirectoryError:
        raise InputError(path, "", "is a folder, not a YAML file") from None
    except OSError as e:
        raise InputError(path, "", f"cannot read: {e.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(path, "", f"not a UTF-8 text file (byte 0x{data[e.start]:02x} "
                                   f"at offset {e.start}); expected YAML") from None
    if "\x00" in text:
        raise InputError(path, "", "a binary file (it holds NUL bytes); expected YAML")
    return text


# PyYAML's safe loader, on libyaml's parser where PyYAML has it (same tags and resolvers,
# several times faster: a sweep parses every case's scenario).
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def parse_yaml(text: str, source: str):
    """The raw YAML tree of a non-empty document; a syntax error names its line and column."""
    try:
        raw = yaml.load(text, Loader=_LOADER)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise InputError(source, "", f"YAML syntax error: {where}{problem}") from None
    if raw is None:
        raise InputError(source, "", "the file is empty (no YAML mapping in it)")
    return raw


def struct_fields(schema) -> dict[str, typing.Any] | None:
    """Field name → type of a dataclass or of a Drake config struct; None for other types."""
    if dc.is_dataclass(schema):
        return typing.get_type_hints(schema)
    fields = getattr(schema, "__fields__", None)
    if isinstance(fields, tuple) and fields and all(hasattr(f, "name") and hasattr(f, "type")
                                                    for f in fields):
        return {f.name: f.type for f in fields}
    return None


def number(node):
    """A YAML number in any spelling as int or float; None if `node` is not one."""
    if isinstance(node, bool):
        return None
    if isinstance(node, (int, float)):
        return node
    if isinstance(node, str) and _DECIMAL.fullmatch(node.strip()):
        return float(node.strip().replace("_", ""))
    return None


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def _scalar(node, schema, field: str, source: str):
    if schema is float:
        value = number(node)
        if value is None:
            raise InputError(source, field, f"expected a number, got {node!r}")
        if not math.isfinite(value):
            raise InputError(source, field, f"must be finite, got {node!r}")
        return float(value)
    if schema is int:
        value = number(node)
        if value is None or not math.isfinite(value) or value != int(value):
            raise InputError(source, field, f"expected an integer, got {node!r}")
        return int(value)
    if schema is bool:
        if not isinstance(node, bool):
            raise InputError(source, field, f"expected true or false, got {node!r}")
        return node
    if not isinstance(node, str):
        raise InputError(source, field, f"expected a string, got {node!r}")
    return node


def check_tree(node, schema, field: str, source: str):
    """`node` checked against `schema`, with numbers normalized; raises InputError."""
    origin = typing.get_origin(schema)
    if origin is typing.Union:
        options = [a for a in typing.get_args(schema) if a is not type(None)]
        if node is None:
            if len(options) < len(typing.get_args(schema)):
                return None
            raise InputError(source, field, "must not be empty (null)")
        if len(options) == 1:
            return check_tree(node, options[0], field, source)
        # A union of scalars (e.g. a sweep's grid values): the first that accepts the node,
        # trying the exact Python type first (so that 1 stays an int, "a" a string).
        exact = [t for t in options if type(node) is t]
        for option in exact + [t for t in options if t not in exact]:
            try:
                return check_tree(node, option, field, source)
            except InputError:
                continue
        names = " or ".join(_type_name(t) for t in options)
        raise InputError(source, field, f"expected {names}, got {node!r}")
    fields = struct_fields(schema)
    if fields is not None:
        if not isinstance(node, dict):
            raise InputError(source, field or "(top level)",
                             f"expected a mapping, got {type(node).__name__}")
        out = {}
        for key, value in node.items():
            sub = f"{field}.{key}" if field else str(key)
            if key not in fields:
                raise InputError(source, sub, f"unknown key (known: {', '.join(fields)})")
            out[key] = check_tree(value, fields[key], sub, source)
        return out
    if origin is list:
        if not isinstance(node, list):
            raise InputError(source, field, f"expected a list, got {node!r}")
        (item,) = typing.get_args(schema)
        return [check_tree(value, item, f"{field}[{i}]", source) for i, value in enumerate(node)]
    if origin is dict:
        if not isinstance(node, dict):
            raise InputError(source, field, f"expected a mapping, got {node!r}")
        key_type, value_type = typing.get_args(schema)
        return {_scalar(k, key_type, field, source): check_tree(v, value_type, f"{field}.{k}", source)
                for k, v in node.items()}
    if schema in _SCALARS:
        return _scalar(node, schema, field, source)
    raise TypeError(f"unsupported schema type {_type_name(schema)} at {field}")


def load_typed(tree, schema, source: str, *, defaults=None):
    """An instance of `schema` from a parsed YAML tree (checked first); InputError if bad."""
    checked = check_tree(tree, schema, "", source)
    try:
        return typed_from_tree(checked, schema, defaults)
    except Exception as e:  # the check above catches structural errors; keep any other short
        raise InputError(source, "", str(e).splitlines()[0]) from None


def typed_from_tree(tree, schema, defaults=None):
    """What Drake's `yaml_load_typed(schema=..., data=yaml.safe_dump(tree))` returns, without
    writing and re-reading the text: its merge of the parsed document into the schema's
    default (or `defaults`), with its default options. Falls back to that call where this
    pydrake has no such merge."""
    merge = getattr(drake_yaml, "_merge_yaml_dict_into_target", None)
    options = getattr(drake_yaml, "_LoadYamlOptions", None)
    if merge is None or options is None or not isinstance(tree, dict):
        return yaml_load_typed(schema=schema, data=yaml.safe_dump(tree), defaults=defaults)
    result = copy.deepcopy(defaults) if defaults is not None else schema()
    document = {k: v for k, v in tree.items() if not str(k).startswith("_")}  # yaml_load_data
    merge(options=options(allow_yaml_with_no_schema=False, allow_schema_with_no_yaml=True,
                          retain_map_defaults=True),
          yaml_dict=document, target=result, target_schema=schema)
    return result
