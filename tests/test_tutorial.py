"""analysis/tutorial.ipynb runs top to bottom, as stored, and shows what it says it shows.

The notebook is executed with nbclient in a kernel of this interpreter (a kernel spec
written into the test's temporary folder: nothing needs installing with `jupyter
kernelspec`, and the kernel imports the erg_drake these tests import). Its working folder
and TMPDIR are temporary folders, so its recordings and logs never land in the checkout.
"""

import html
import sys
import time
from pathlib import Path

import nbformat
import pytest
from ipykernel.kernelspec import write_kernel_spec
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "analysis" / "tutorial.ipynb"
KERNEL = "erg_drake_tutorial"
RECORDING_MARKER = "<title>Drake MeshCat</title>"  # the head of Meshcat's static page
ANIMATION_MARKER = "data:application/octet-binary;base64"  # its recorded frames (test_cli.py)
CELL_TIMEOUT = 300  # [s]; a cold numba cache compiles the governor's kernels in one cell


def _outputs(nb, kind):
    return [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs
            if kind in o.get("data", {})]


@pytest.mark.slow
def test_the_tutorial_runs_and_shows_its_figures_and_recordings(tmp_path):
    if not NOTEBOOK.exists():
        pytest.skip("the package is not run from its checkout")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code), \
        "store the notebook without outputs (clear them before committing)"
    before = sorted(p.name for p in NOTEBOOK.parent.iterdir())

    work, tmp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir()
    tmp.mkdir()
    kernels = tmp_path / "kernels"
    kernels.mkdir()
    write_kernel_spec(kernels / KERNEL, overrides={
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "erg_drake tutorial test", "env": {"TMPDIR": str(tmp)}})
    manager = KernelManager(kernel_name=KERNEL,
                            kernel_spec_manager=KernelSpecManager(kernel_dirs=[str(kernels)]))
    client = NotebookClient(nb, km=manager, timeout=CELL_TIMEOUT, allow_errors=False,
                            resources={"metadata": {"path": str(work)}})
    start = time.perf_counter()
    client.execute()  # raises CellExecutionError, naming the cell, on any error
    took = time.perf_counter() - start
    print(f"the tutorial ran in {took:.1f} s")

    errors = [o for c in code for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    figures = _outputs(nb, "image/png")
    assert len(figures) >= 3, f"{len(figures)} inline figures (the hand-built run, exp. 3, exp. 5)"
    assert all(len(o["data"]["image/png"]) > 20_000 for o in figures)  # drawn, not blank
    pages = [o["data"]["text/html"] for o in _outputs(nb, "text/html")
             if "<iframe srcdoc=" in o["data"]["text/html"]]
    assert len(pages) >= 3, f"{len(pages)} inline recordings"
    for page in pages:
        assert html.escape(RECORDING_MARKER, quote=True) in page
        assert ANIMATION_MARKER in page
    recordings = sorted(tmp.rglob("*.html"))
    assert {p.name for p in recordings} >= {"exp3_by_hand.html", "exp3.html", "exp5.html"}
    assert all(p.stat().st_size > 1_000_000 for p in recordings)
    text = "".join(o.get("text", "") for c in code for o in c.outputs)
    assert "q at t = 0:" in text and "PASS" in text and "FAIL" not in text
    assert sorted(p.name for p in NOTEBOOK.parent.iterdir()) == before  # nothing written beside it
    assert not list(work.iterdir())  # nor in its working folder: everything went to TMPDIR
