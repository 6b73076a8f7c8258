"""A smoke-sized slice of the certification families (diagrams/sweeps/certify_*.yaml): the
full 10,000-run families stay out of CI; their figures are in analysis/certification.md."""

import pytest

from erg_drake.resources import diagrams_dir
from erg_drake.sweep.report import certification
from erg_drake.sweep.runner import run_sweep
from erg_drake.sweep.spec import load_sweep_spec


def test_the_families_hold_their_stated_sizes():
    static = load_sweep_spec(diagrams_dir() / "sweeps" / "certify_static.yaml")
    human = load_sweep_spec(diagrams_dir() / "sweeps" / "certify_human.yaml")
    assert static.random.count >= 10000
    assert human.random.count >= 10000 and set(human.variants["mode"]) == {"ssm", "pfl"}


@pytest.mark.slow
@pytest.mark.parametrize("family,limit,promises", [("certify_static", 6, {"static"}),
                                                   ("certify_human", 6, {"static", "ssm", "pfl"})])
def test_a_slice_of_each_certification_family_keeps_every_promise(family, limit, promises,
                                                                  tmp_path):
    rows = run_sweep(family, tmp_path, workers=2, limit=limit, progress=False)
    assert [r["status"] for r in rows] == ["ok"] * limit, [r.get("error") for r in rows]
    table = {c["promise"]: c for c in certification(rows)}
    assert set(table) == promises
    assert all(c["broken"] == 0 for c in table.values()), table


@pytest.mark.slow
def test_a_sweep_finishes_every_case_while_its_workers_are_replaced(tmp_path, monkeypatch):
    """pydrake leaks a few MB per diagram, so a long sweep's workers are replaced at a memory
    bound (erg_drake.sweep.runner.WORKER_MEMORY): with the bound just above a worker's
    footprint, several processes run the cases and none is lost or failed."""
    import erg_drake.sweep.runner as runner

    monkeypatch.setattr(runner, "WORKER_MEMORY", 470_000_000)
    rows = run_sweep("certify_static", tmp_path, workers=2, limit=40, progress=False)
    assert [r["status"] for r in rows] == ["ok"] * 40, [r.get("error") for r in rows]
    assert len({r["worker"] for r in rows}) > 2  # host:pid: processes were replaced
