"""Where the shipped models and scenario files are, from a clone or after `pip install`."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_REPO_ROOT = Path(__file__).resolve().parent.parent


def _find(folder: str, package: str) -> Path:
    in_clone = _REPO_ROOT / folder
    if in_clone.is_dir():
        return in_clone
    # A wheel installs models/ and diagrams/ as the packages erg_drake.models/.diagrams.
    try:
        installed = Path(str(resources.files(package)))
    except ModuleNotFoundError:
        installed = None
    if installed is not None and installed.is_dir():
        return installed
    raise FileNotFoundError(f"cannot find the erg_drake {folder}/ folder")


def models_dir() -> Path:
    """The folder holding panda_arm.urdf, package.xml and panda_parameters.yaml."""
    return _find("models", "erg_drake.models")


def diagrams_dir() -> Path:
    """The folder holding the shipped scenario files."""
    return _find("diagrams", "erg_drake.diagrams")


def resolve_scenario_path(name: str | Path) -> Path:
    """A scenario path as given, or the name of a shipped scenario in diagrams/."""
    path = Path(name)
    if path.exists():
        return path
    shipped = diagrams_dir() / path.name
    if shipped.exists():
        return shipped
    if (shipped.with_suffix(".yaml")).exists():
        return shipped.with_suffix(".yaml")
    return path
