"""The promise columns a sweep counts and the certification table's bound."""

import math

import pytest

from erg_drake.judge.metrics import run_metrics
from erg_drake.judge.promises import promise_values
from erg_drake.resources import diagrams_dir
from erg_drake.run.simulate import run_scenario
from erg_drake.scenario.load import load_scenario
from erg_drake.sweep.journal import Journal
from erg_drake.sweep.report import certification, clopper_pearson_upper, sweep_report


def _binomial_cdf(k, n, p):
    return sum(math.comb(n, i) * p ** i * (1 - p) ** (n - i) for i in range(k + 1))


@pytest.mark.parametrize("broken,runs", [(0, 1), (0, 1000), (0, 10000), (1, 50), (3, 200),
                                         (7, 7)])
def test_the_bound_is_the_rate_at_which_so_few_breaks_are_5_percent_likely(broken, runs):
    upper = clopper_pearson_upper(broken, runs)
    if broken == runs:
        assert upper == 1.0
        return
    # Independent: bisection on the binomial CDF, P(X <= k | n, p) = 0.05.
    lo, hi = 0.0, 1.0
    for _ in range(100):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if _binomial_cdf(broken, runs, mid) > 0.05 else (lo, mid)
    assert upper == pytest.approx(lo, rel=1e-6)
    if broken == 0:
        assert upper == pytest.approx(1 - 0.05 ** (1 / runs), rel=1e-9)
        assert upper <= 3.0 / runs


def _scenario(name, **erg):
    scenario = load_scenario(diagrams_dir() / f"{name}.yaml")
    for key, value in erg.items():
        setattr(scenario.erg.human_safety, key, value)
    return scenario


@pytest.fixture(scope="module")
def contact_metrics():
    """The judge's metrics of a short exp. 6 run, its contact figures set as a touching
    run's would be."""
    scenario = _scenario("exp6_plate_and_human")
    scenario.duration = 1.0
    m = run_metrics(run_scenario(scenario, quiet=True).log)
    return dict(m, contact_time=0.05, contact_speed=0.3, contact_limit_ratio=1.5,
                max_joint_speed_in_contact=0.2)


def test_each_mode_makes_its_own_promise_read_from_the_judge_s_contact_metrics(contact_metrics):
    m = contact_metrics
    ssm = promise_values(m, _scenario("exp6_plate_and_human", mode="ssm"))
    pfl = promise_values(m, _scenario("exp6_plate_and_human", mode="pfl"))
    paper = promise_values(m, _scenario("exp6_plate_and_human", mode="paper"))
    assert set(ssm) == {"static", "ssm"} and ssm["ssm"] == (0.3, 0.05)
    assert set(pfl) == {"static", "pfl"} and pfl["pfl"] == (1.5, 1.0)
    assert set(paper) == {"static"}
    braking = load_scenario(diagrams_dir() / "braking_human_walking.yaml")
    assert promise_values(m, braking)["braking_rest"] == (0.2, 0.01)
    assert promise_values(m, load_scenario(diagrams_dir() / "pd_steps.yaml")) == {}


def test_the_static_promise_leaves_the_people_out_but_keeps_the_limits(contact_metrics):
    m = dict(contact_metrics, sphere_clearance=-0.3, cylinder_clearance=-0.2)
    person = load_scenario(diagrams_dir() / "hrc_pick_place_close.yaml")
    assert promise_values(m, person)["static"][0] < 0.2 - 1e-9  # people are not obstacles
    m_wall = dict(m, wall_clearance=-0.25)  # a wall is one, people or not
    assert promise_values(m_wall, person)["static"][0] == pytest.approx(0.25)
    m["joint_range_margin"] = -0.01
    assert promise_values(m, _scenario("exp6_plate_and_human"))["static"][0] == \
        pytest.approx(max(0.01, m["torque_usage"] - 1, m["joint_speed_usage"] - 1))
    static = load_scenario(diagrams_dir() / "static_safety_base.yaml")
    m = dict(contact_metrics, sphere_clearance=-0.3, humans=None)
    assert promise_values(m, static)["static"][0] == pytest.approx(0.3)  # no people: counted


def test_the_report_counts_each_promise_with_its_bound(tmp_path):
    journal = Journal(tmp_path / "results.jsonl")
    rows = [{"id": f"r{i}", "status": "ok", "task_time": 2.0 + i,
             "promise_static": 0.0, "promise_static_limit": 0.0,
             "promise_ssm": [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.0501, 0.07][i],
             "promise_ssm_limit": 0.05} for i in range(8)]
    rows.append({"id": "f", "status": "failed", "error": "x"})
    for row in rows:
        journal.append(row)
    table = {c["promise"]: c for c in certification(rows)}
    assert table["static"]["runs"] == 8 and table["static"]["broken"] == 0
    assert table["ssm"]["broken"] == 2 and table["ssm"]["broken runs"] == ["r6", "r7"]
    assert table["ssm"]["worst run"] == "r7"
    assert table["ssm"]["upper"] == pytest.approx(clopper_pearson_upper(2, 8))
    assert table["static"]["task time"] == 6.0
    markdown = tmp_path / "promises.md"
    text = sweep_report(tmp_path, plots=False, markdown=markdown)
    assert "runs breaking a promise: r6, r7" in text
    assert markdown.read_text().splitlines()[2].startswith("| static | 8 | 0 | 3.12e-01 |")
