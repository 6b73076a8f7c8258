"""Scenario files: the schema (dataclasses only), the typed YAML reader shared with sweeps,
semantic validation, loading (with `base:` files) and the generated reference.
"""
