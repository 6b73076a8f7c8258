"""The README's examples run as written."""

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_python(section: str) -> str:
    text = README.read_text()
    start = text.index(section)
    return re.search(r"```python\n(.*?)```", text[start:], re.S).group(1)


def _printed_q(printed: str, label: str) -> np.ndarray:
    match = re.search(re.escape(label) + r": \[([^\]]*)\]", printed)
    assert match, f"no {label!r} line in {printed!r}"
    return np.array([float(x) for x in match.group(1).split()])


def test_the_own_diagram_example_starts_at_initial_q_and_reaches_its_reference():
    """The hand-built diagram starts where the scenario says (robot.initial_q, not q = 0)
    and its printed q after 3 s is at the first reference."""
    if not README.exists():
        pytest.skip("the package is not run from its checkout")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(readme_python("## Using the systems in your own diagram"), {})
    printed = out.getvalue()
    from erg_drake.resources import resolve_scenario_path
    from erg_drake.scenario.load import load_scenario

    scenario = load_scenario(resolve_scenario_path("exp3_wall_with_dsm"))
    q0 = _printed_q(printed, "q at t = 0")
    assert np.abs(q0 - np.array(scenario.robot.initial_q)).max() <= 5e-4, printed  # printed to 1e-3
    assert np.abs(q0).max() > 0.5, printed  # not the plant's own default, q = 0
    q_r = np.array(scenario.references[0].q)
    q = _printed_q(printed, "q after 3 s")
    assert np.abs(q - q_r).max() < 0.02, printed


def test_the_readme_s_cli_block_lists_every_option_of_every_command():
    """The README's CLI block names each command's options exactly as `--help` has them."""
    import re
    from erg_drake.cli import make_parser
    if not README.exists():
        pytest.skip("an installed package without its README")
    text = README.read_text()
    block = text[text.index("## CLI\n\n```\n"):]
    block = block[block.index("```\n") + 4:block.index("\n```", 10)]
    documented: dict[str, set] = {}
    command = None
    for line in block.splitlines():
        line = line.split("#")[0]
        match = re.match(r"erg-drake ([a-z-]+)", line)
        if match:
            command = match.group(1)
        documented.setdefault(command, set()).update(re.findall(r"--[a-z-]+", line))
    parser = make_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    actual = {name: {o for a in p._actions for o in a.option_strings
                     if o.startswith("--") and o != "--help"} for name, p in sub.choices.items()}
    assert documented == actual
