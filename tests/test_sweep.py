"""Sweep files, run ids, the results journal, one run's row, and the report (no cluster)."""

import json
import math
from pathlib import Path

import pytest

from erg_drake.errors import InputError
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import dump_scenario, load_scenario, load_scenario_text
from erg_drake.sweep.cases import Sweep, run_id_of
from erg_drake.sweep.journal import Journal
from erg_drake.sweep.report import group_markdown, group_summary, sweep_report, worst_first
from erg_drake.sweep.runner import main
from erg_drake.sweep.spec import field_schema, load_sweep_spec_text, set_field
from erg_drake.sweep.worker import run_case, violation_depth

SWEEPS = diagrams_dir() / "sweeps"
GRID = """\
base: exp3_wall_with_dsm.yaml
duration: 2.0
grid:
  erg.kappa_w: [50, 100, 150]
  erg.terms.wall: [true, false]
"""


def write(tmp_path, text, name="spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_shipped_static_safety_sweep_has_1000_seeded_random_cases():
    sweep = Sweep("static_safety")
    assert sweep.spec.random.kind == "static_obstacles"
    assert len(sweep) >= 1000
    assert sweep.base_path == diagrams_dir() / "static_safety_base.yaml"
    assert sweep.parameters == ["random.seed"]
    first = list(sweep.cases(limit=3))
    assert [c.params["random.seed"] for c in first] == [0, 1, 2]
    assert all(c.error is None for c in first)


def test_grid_is_the_cartesian_product_last_axis_fastest(tmp_path):
    sweep = Sweep(write(tmp_path, GRID))
    cases = list(sweep.cases())
    assert len(sweep) == len(cases) == 6
    assert [(c.params["erg.kappa_w"], c.params["erg.terms.wall"]) for c in cases] == [
        (50.0, True), (50.0, False), (100.0, True), (100.0, False), (150.0, True), (150.0, False)]
    scenario = load_scenario_text(cases[3].text)
    assert scenario.erg.kappa_w == 100.0 and scenario.erg.terms.wall is False
    assert scenario.duration == 2.0
    assert list(Sweep(write(tmp_path, GRID, "b.yaml")).cases(limit=4))[-1].params == cases[3].params


def test_shipped_exp3_grid_example():
    sweep = Sweep(SWEEPS / "exp3_kappa_w_grid.yaml")
    assert len(sweep) == 6 and sweep.parameters == ["erg.kappa_w", "erg.terms.wall"]


def test_grid_reaches_list_items(tmp_path):
    spec = "base: exp3_wall_with_dsm.yaml\ngrid:\n  obstacles.walls[0].offset: [0.5, 0.6]\n" \
           "  controller.kp[6]: [15, 20]\n"
    cases = list(Sweep(write(tmp_path, spec)).cases())
    scenario = load_scenario_text(cases[-1].text)
    assert scenario.obstacles.walls[0].offset == 0.6 and scenario.controller.kp[6] == 20.0


def test_field_schema_and_set_field():
    assert field_schema("erg.kappa_w") is float
    assert field_schema("erg.terms.wall") is bool
    assert field_schema("erg.prediction_steps") is int
    scenario = load_scenario(diagrams_dir() / "exp3_wall_with_dsm.yaml")
    set_field(scenario, "erg.kappa_w", 70)
    assert scenario.erg.kappa_w == 70.0 and isinstance(scenario.erg.kappa_w, float)
    with pytest.raises(ValueError, match="index 2 is out of range"):
        set_field(scenario, "obstacles.walls[2].offset", 0.5)


BAD_SPECS = {
    "unknown_key": (GRID + "colour: red\n", "colour: unknown key"),
    "missing_base": ("grid: {erg.kappa_w: [1]}\n", "base: required"),
    "no_cases": ("base: exp3_wall_with_dsm.yaml\n", "give a grid, variants, random cases, or a mix"),
    "bad_field": (GRID.replace("erg.kappa_w", "erg.kapa_w"),
                  "grid.erg.kapa_w: unknown field 'kapa_w' in erg"),
    "bad_section": (GRID.replace("erg.kappa_w", "ergo.kappa_w"),
                    "grid.ergo.kappa_w: unknown field 'ergo' in the scenario"),
    "not_scalar": (GRID.replace("erg.kappa_w", "robot.initial_q"),
                   "grid.robot.initial_q: not a scalar field"),
    "not_a_path": (GRID.replace("erg.kappa_w", "erg..kappa_w"), "grid.erg..kappa_w: not a field path"),
    "wrong_type": (GRID.replace("[50, 100, 150]", "[50, fast, 150]"),
                   "grid.erg.kappa_w[1]: expected a number, got 'fast'"),
    "bool_for_number": (GRID.replace("[50, 100, 150]", "[50, true]"),
                        "grid.erg.kappa_w[1]: expected a number, got True"),
    "number_for_bool": (GRID.replace("[true, false]", "[1, 0]"),
                        "grid.erg.terms.wall[0]: expected true or false, got 1"),
    "float_for_int": (GRID + "  erg.prediction_steps: [100.5]\n",
                      "grid.erg.prediction_steps[0]: expected an integer, got 100.5"),
    "empty_values": (GRID.replace("[50, 100, 150]", "[]"), "grid.erg.kappa_w: expected a non-empty list"),
    "duplicate": (GRID.replace("[50, 100, 150]", "[50, 50.0]"), "grid.erg.kappa_w[1]: duplicate value"),
    "random_unknown_key": ("base: x.yaml\nrandom: {kind: static_obstacles, count: 2, sed: 1}\n",
                           "random.sed: unknown key"),
    "random_kind": ("base: x.yaml\nrandom: {kind: dancing, count: 2}\n",
                    "random.kind: unknown kind 'dancing'"),
    "random_count": ("base: x.yaml\nrandom: {count: 0}\n", "random.count: must be >= 1"),
    "random_seed": ("base: x.yaml\nrandom: {count: 2, seed: 1.5}\n",
                    "random.seed: expected an integer, got 1.5"),
    "duration": (GRID.replace("duration: 2.0", "duration: -1"), "duration: must be > 0"),
    "yaml_syntax": ("base: [unclosed\n", "YAML syntax error: line"),
    "variant_bad_field": (GRID + "variants:\n  fault:\n    a: {faults.frcition: true}\n",
                          "variants.fault.a.faults.frcition: unknown field 'frcition' in faults"),
    "variant_wrong_type": (GRID + "variants:\n  fault:\n    a: {faults.friction: 1}\n",
                           "variants.fault.a.faults.friction: expected true or false, got 1"),
    "variant_sets_grid_path": (GRID + "variants:\n  m:\n    a: {erg.kappa_w: 10}\n",
                               "variants.m.a.erg.kappa_w: is also a grid axis"),
    "variant_axis_is_a_column": (GRID + "variants:\n  status:\n    a: {}\n",
                                 "variants.status: the axis name 'status' is already a row column"),
    "variant_axis_name": (GRID + "variants:\n  fault-x:\n    a: {}\n",
                          "variants.fault-x: an axis name is a plain identifier"),
    "variant_empty_axis": (GRID + "variants:\n  fault: {}\n",
                           "variants.fault: expected a mapping from variant names"),
    "variant_not_mapping": (GRID + "variants:\n  fault:\n    a: [1]\n",
                            "variants.fault.a: expected a mapping of field values"),
    "variant_list_item": (GRID + "variants:\n  m:\n    a: {erg.payload_hypotheses: [hand, 3]}\n",
                          "variants.m.a.erg.payload_hypotheses: item 1: expected a string, got 3"),
    "variant_list_for_scalar": (GRID + "variants:\n  m:\n    a: {erg.eta: [1, 2]}\n",
                                "variants.m.a.erg.eta: expected a number, got [1, 2]"),
    "grid_list_field": (GRID + "  erg.payload_hypotheses: [[a]]\n",
                        "grid.erg.payload_hypotheses: not a scalar field"),
    "variant_two_axes_one_path": (
        GRID + "variants:\n  a:\n    x: {faults.friction: true}\n  b:\n    y: {faults.friction: false}\n",
        "variants.b: sets faults.friction, which axis 'a' sets too"),
}


@pytest.mark.parametrize("name", BAD_SPECS)
def test_bad_sweep_file_is_one_line_error_naming_file_and_field(tmp_path, name):
    text, expected = BAD_SPECS[name]
    path = write(tmp_path, text)
    with pytest.raises(InputError) as error:
        Sweep(path)
    message = str(error.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    assert expected in message


def test_errors_that_need_the_base_scenario(tmp_path):
    missing = write(tmp_path, "base: nowhere.yaml\ngrid: {erg.kappa_w: [1]}\n")
    with pytest.raises(InputError, match=r"spec.yaml: base: scenario file 'nowhere.yaml' not found"):
        Sweep(missing)
    index = write(tmp_path, "base: exp3_wall_with_dsm.yaml\ngrid:\n  obstacles.walls[1].offset: [1.0]\n")
    with pytest.raises(InputError, match=r"grid.obstacles.walls\[1\].offset: index 1 is out of range"):
        Sweep(index)


def test_typed_load_keeps_grid_values_and_random_defaults():
    spec = load_sweep_spec_text(GRID + "random: {count: 3}\n")
    assert spec.grid == {"erg.kappa_w": [50, 100, 150], "erg.terms.wall": [True, False]}
    assert (spec.random.kind, spec.random.count, spec.random.seed) == ("static_obstacles", 3, 0)


def test_run_ids_are_stable_and_follow_the_resolved_scenario(tmp_path):
    ids = [c.run_id for c in Sweep(write(tmp_path, GRID)).cases()]
    again = [c.run_id for c in Sweep(write(tmp_path, "# same cases\n" + GRID, "again.yaml")).cases()]
    assert ids == again and len(set(ids)) == len(ids) == 6
    assert all(len(i) == 12 and int(i, 16) >= 0 for i in ids)
    other = [c.run_id for c in Sweep(write(tmp_path, GRID.replace("150]", "151]"), "o.yaml")).cases()]
    assert other[:4] == ids[:4] and set(other[4:]).isdisjoint(ids)
    longer = [c.run_id for c in Sweep(write(tmp_path, GRID.replace("2.0", "2.5"), "d.yaml")).cases()]
    assert set(longer).isdisjoint(ids)
    # The id is the hash of the text the worker loads: it survives a load/dump round trip.
    case = next(Sweep(write(tmp_path, GRID)).cases())
    assert run_id_of(dump_scenario(load_scenario_text(case.text))) == case.run_id


def test_random_ids_are_stable_across_loads():
    first = [c.run_id for c in Sweep("static_safety").cases(limit=3)]
    assert first == [c.run_id for c in Sweep(SWEEPS / "static_safety.yaml").cases(limit=3)]
    assert len(set(first)) == 3


def test_journal_drops_a_torn_last_line_and_keeps_one_row_per_id(tmp_path):
    journal = Journal(tmp_path / "results.jsonl")
    journal.append({"id": "a", "status": "ok", "wall_clearance": math.inf})
    journal.append({"id": "b", "status": "failed", "error": "X"})
    journal.append({"id": "a", "status": "ok"})
    with open(journal.path, "a") as f:
        f.write('{"id": "c", "stat')  # killed while writing
    rows = journal.read(repair=True)
    assert [r["id"] for r in rows] == ["a", "b"]
    assert rows[0]["wall_clearance"] == math.inf
    assert journal.path.read_text().endswith("}\n")
    journal.append({"id": "c", "status": "ok"})
    assert [r["id"] for r in journal.read()] == ["a", "b", "c"]
    journal.append({"id": "b", "status": "ok", "error": ""})  # a retry replaces the failure
    journal.append({"id": "b", "status": "failed", "error": "Y"})  # and is not undone
    assert [(r["id"], r["status"]) for r in journal.read()] == [("a", "ok"), ("b", "ok"), ("c", "ok")]
    journal.path.write_text('{"id": "a"}\n{garbage\n{"id": "b"}\n')
    with pytest.raises(InputError, match="line 2: not a JSON row"):
        journal.read()


def test_violation_depth_is_the_largest_excess():
    assert violation_depth({"torque_usage": 0.9, "joint_range_margin": 0.1,
                            "wall_clearance": math.inf}) == 0.0
    assert violation_depth({"torque_usage": 1.25, "wall_clearance": -0.02}) == pytest.approx(0.25)
    assert violation_depth({"torque_usage": 1.01, "sphere_clearance": -0.05}) == pytest.approx(0.05)


def test_run_case_returns_a_flat_row_and_failures_as_rows():
    scenario = load_scenario(diagrams_dir() / "exp3_wall_with_dsm.yaml")
    scenario.duration = 0.3
    text = dump_scenario(scenario)
    row = run_case(text, run_id_of(text))
    assert row["status"] == "ok" and row["error"] == ""
    assert row["violations"] == "" and row["violation_count"] == 0 and row["violation_depth"] == 0
    assert 0 < row["torque_usage"] < 1 and row["sphere_clearance"] == math.inf
    assert row["erg_compute_median_s"] > 0 and row["erg_compute_p99_s"] >= row["erg_compute_median_s"]
    assert row["sim_time_s"] == pytest.approx(0.3)
    # exp. 3 leaves the EE speed out of the DSM: its usage is not an enforced one.
    assert row["enforced_usage"] == max(row["torque_usage"], row["joint_speed_usage"])
    assert row["enforced_violation_count"] == 0 and row["enforced_violation_depth"] == 0
    assert all(not isinstance(v, (list, dict)) for v in row.values())
    json.dumps(row)
    bad = run_case(text.replace("kappa_w: 100.0", "kappa_w: -1.0"), "x")
    assert bad["status"] == "failed"
    assert bad["error"].startswith("InputError: x: erg.kappa_w: must be > 0")
    assert "(at validate.py:" in bad["error"] and "\n" not in bad["error"]


def test_cli_bad_sweep_file_exits_2_and_writes_nothing(tmp_path, capsys):
    path = write(tmp_path, GRID.replace("erg.kappa_w", "erg.kapa_w"))
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {path}: grid.erg.kapa_w: unknown field") and "\n" not in err
    assert not out.exists()


def _rows():
    rows = []
    for i, (depth, tau) in enumerate([(0.0, 0.5), (0.02, 0.4), (0.0, 0.9), (0.0, 0.7)]):
        rows.append({"id": f"run{i}", "case": i, "erg.kappa_w": 50.0 * (i + 1),
                     "erg.terms.wall": i % 2 == 0, "status": "ok", "error": "",
                     "wall_time_s": 1.0, "realtime_factor": 3.0 + i, "torque_usage": tau,
                     "joint_speed_usage": 0.5, "joint_range_margin": 0.2, "wall_clearance": 0.1 - depth,
                     "sphere_clearance": math.inf, "violation_depth": depth,
                     "violation_count": int(depth > 0), "violations": "wall" if depth else "",
                     "warm": True})
    rows.append({"id": "run4", "case": 4, "erg.kappa_w": 250.0, "erg.terms.wall": True,
                 "status": "failed", "error": "RuntimeError: boom (at x.py:1 in f)"})
    return rows


def test_worst_first_orders_by_depth_then_torque_or_a_metric():
    rows = _rows()
    assert [r["id"] for r in worst_first(rows)] == ["run1", "run2", "run3", "run0"]
    assert [r["id"] for r in worst_first(rows, "realtime_factor")] == ["run0", "run1", "run2", "run3"]
    assert [r["id"] for r in worst_first(rows, "wall_clearance")][0] == "run1"


def test_report_lists_worst_first_counts_and_writes_plots(tmp_path):
    journal = Journal(tmp_path / "results.jsonl")
    for row in _rows():
        journal.append(row)
    (tmp_path / "sweep.json").write_text(json.dumps(
        {"spec": "grid.yaml", "parameters": ["erg.kappa_w", "erg.terms.wall"],
         "grid": ["erg.kappa_w", "erg.terms.wall"], "cases": 5, "limit": None}))
    text = sweep_report(tmp_path)
    assert "5 runs of 5 cases: 4 ok, 1 failed, 1 violating a constraint" in text
    table = text.split("worst 4 runs")[1].split("failed runs")[0]
    positions = [table.index(f"run{i}") for i in (1, 2, 3, 0)]
    assert positions == sorted(positions)
    assert "RuntimeError: boom" in text
    report = tmp_path / "report"
    assert (report / "hist_torque_usage.png").stat().st_size > 0
    assert (report / "metrics_vs_erg_kappa_w.png").exists()
    assert (report / "metrics_vs_erg_terms_wall.png").exists()
    assert not (report / "hist_sphere_clearance.png").exists()  # no finite value
    with pytest.raises(ValueError, match="unknown metric 'nope'"):
        sweep_report(tmp_path, by="nope", plots=False)
    markdown = tmp_path / "table.md"
    text = sweep_report(tmp_path, plots=False, group_by=["erg.terms.wall"], markdown=markdown)
    assert "by erg.terms.wall (violations of enforced constraints):" in text
    # Rows without the enforced columns (older journals) count every violation.
    assert markdown.read_text().splitlines()[3].startswith("| false | 2 | 0 | 1 | wall (1) | 0.02 |")
    with pytest.raises(ValueError, match="--group-by: no column 'fault'"):
        sweep_report(tmp_path, plots=False, group_by=["fault"])


def test_case_text_names_shipped_human_files_relative_to_diagrams(tmp_path):
    spec = write(tmp_path, "base: box_lift_erg_hold.yaml\ngrid:\n  erg.kappa_s: [100, 150]\n")
    case = next(Sweep(spec).cases())
    assert "file: data/humans/upper_limb_box_lift.c3d" in case.text
    assert str(diagrams_dir()) not in case.text
    assert load_scenario_text(case.text).humans[0].file.endswith("upper_limb_box_lift.c3d")


VARIANTS = """\
base: static_safety_base.yaml
duration: 1.0
variants:
  fault:
    none: {}
    light_plant: {robot.payload: franka_hand_0p7kg, robot.controller_payload: flange_mass_2p5kg}
  margins:
    none: {}
    delta: {erg.dsm_static_margins: true, erg.delta_w: 0.02}
grid:
  erg.dsm_tightening: [0.0, 0.1]
random: {kind: static_obstacles, count: 2, seed: 5}
"""


def test_variants_cross_each_other_the_grid_and_the_random_cases(tmp_path):
    sweep = Sweep(write(tmp_path, VARIANTS))
    assert sweep.parameters == ["random.seed", "fault", "margins", "erg.dsm_tightening"]
    cases = list(sweep.cases())
    assert len(sweep) == len(cases) == 2 * 2 * 2 * 2
    assert [(c.params["random.seed"], c.params["fault"], c.params["margins"],
             c.params["erg.dsm_tightening"]) for c in cases[:5]] == [
        (5, "none", "none", 0.0), (5, "none", "none", 0.1), (5, "none", "delta", 0.0),
        (5, "none", "delta", 0.1), (5, "light_plant", "none", 0.0)]
    assert len({c.run_id for c in cases}) == len(cases)
    case = next(c for c in cases if c.params == {"random.seed": 6, "fault": "light_plant",
                                                 "margins": "delta", "erg.dsm_tightening": 0.1})
    scenario = load_scenario_text(case.text)
    assert (scenario.robot.payload, scenario.robot.controller_payload) == (
        "franka_hand_0p7kg", "flange_mass_2p5kg")
    assert scenario.erg.dsm_static_margins and scenario.erg.delta_w == 0.02
    assert scenario.erg.dsm_tightening == 0.1 and scenario.duration == 1.0
    plain = load_scenario_text(cases[0].text)
    assert plain.robot.controller_payload is None and not plain.erg.dsm_static_margins
    # Same random obstacles for every variant of a seed.
    assert scenario.obstacles == load_scenario_text(
        next(c for c in cases if c.params["random.seed"] == 6).text).obstacles


def test_shipped_robustness_sweep_crosses_faults_margins_and_tightening():
    sweep = Sweep("robustness")
    assert sweep.parameters == ["random.seed", "fault", "margins", "erg.dsm_tightening"]
    faults = dict(next(named for axis, named in sweep.variant_axes if axis == "fault"))
    assert faults["payload_plant_2p5_model_0p7"] == {"robot.controller_payload": "franka_hand_0p7kg"}
    assert sweep.base.robot.payload == "flange_mass_2p5kg"
    first = list(sweep.cases(limit=64))
    assert all(c.error is None for c in first)


def test_group_summary_counts_enforced_violations_per_group():
    rows = [
        {"id": "a", "status": "ok", "fault": "none", "erg.dsm_tightening": 0.0, "joint_range_margin": 0.3,
         "wall_clearance": 0.05, "sphere_clearance": math.inf, "enforced_usage": 0.9,
         "enforced_violation_count": 0, "enforced_violations": "", "enforced_violation_depth": 0.0,
         # Violates a constraint its ERG does not enforce: not counted.
         "violation_count": 1, "violations": "ee_linear_speed"},
        {"id": "b", "status": "ok", "fault": "heavy", "erg.dsm_tightening": 0.0, "joint_range_margin": 0.2,
         "wall_clearance": -0.006, "cylinder_clearance": 0.2, "enforced_usage": 1.05,
         "enforced_violation_count": 2, "enforced_violations": "torque;wall",
         "enforced_violation_depth": 0.05},
        {"id": "c", "status": "ok", "fault": "heavy", "erg.dsm_tightening": 0.0, "joint_range_margin": 0.1,
         "wall_clearance": 0.02, "enforced_usage": 0.97, "enforced_violation_count": 1,
         "enforced_violations": "wall", "enforced_violation_depth": 0.001},
        {"id": "d", "status": "failed", "fault": "heavy", "erg.dsm_tightening": 0.0, "error": "boom"},
    ]
    none, heavy = group_summary(rows, ["fault", "erg.dsm_tightening"])
    assert (none["fault"], none["runs"], none["failed"], none["violating"]) == ("none", 1, 0, 0)
    assert none["violated constraints"] == "-" and none["min clearance [m]"] == 0.05
    assert (heavy["runs"], heavy["failed"], heavy["violating"]) == (3, 1, 2)
    assert heavy["violated constraints"] == "torque (1), wall (2)"
    assert heavy["worst depth"] == 0.05 and heavy["worst usage"] == 1.05
    assert heavy["min joint margin [rad]"] == 0.1 and heavy["min clearance [m]"] == -0.006
    table = group_markdown(rows, ["fault"]).splitlines()
    assert table[0].startswith("| fault | runs | failed | violating |") and len(table) == 4
    assert table[3].startswith("| heavy | 3 | 1 | 2 | torque (1), wall (2) | 0.05 | 1.050 | 0.100 | -0.006 |")


def test_a_variant_sets_a_list_field(tmp_path):
    spec = ("base: exp1_obstacle_free.yaml\nvariants:\n  model:\n    nominal: {}\n"
            "    payload_set: {erg.payload_hypotheses: [franka_hand_0p7kg, flange_mass_2p5kg]}\n")
    nominal, payload_set = Sweep(write(tmp_path, spec)).cases()
    assert load_scenario_text(nominal.text).erg.payload_hypotheses == []
    assert load_scenario_text(payload_set.text).erg.payload_hypotheses == [
        "franka_hand_0p7kg", "flange_mass_2p5kg"]
    assert payload_set.params == {"model": "payload_set"}


def test_case_for_resolves_one_case_as_the_sweep_does(tmp_path):
    sweep = Sweep(write(tmp_path, VARIANTS))
    for case in list(sweep.cases())[::5]:
        again = sweep.case_for(dict(case.params))
        assert (again.index, again.run_id, again.params) == (case.index, case.run_id, case.params)
    with pytest.raises(ValueError, match="fault: 'heavy' is not one of"):
        sweep.case_for({"random.seed": 5, "fault": "heavy", "margins": "none", "erg.dsm_tightening": 0.0})
    with pytest.raises(ValueError, match="random.seed 9 is not in this sweep"):
        sweep.case_for({"random.seed": 9, "fault": "none", "margins": "none", "erg.dsm_tightening": 0.0})
    with pytest.raises(ValueError, match="give exactly the parameters"):
        sweep.case_for({"fault": "none"})


@pytest.mark.parametrize("name", sorted(p.stem for p in SWEEPS.glob("*.yaml")))
def test_every_shipped_sweep_resolves_its_first_cases(name):
    sweep = Sweep(name)
    cases = list(sweep.cases(limit=3))
    assert cases and all(c.error is None for c in cases)


def test_current_results_leave_out_rows_of_cases_the_sweep_no_longer_has(tmp_path):
    from erg_drake.sweep.journal import current_results

    journal = Journal(tmp_path / "results.jsonl")
    for row in _rows():
        journal.append(row)
    meta = {"spec": "grid.yaml", "parameters": ["erg.kappa_w", "erg.terms.wall"],
            "grid": ["erg.kappa_w", "erg.terms.wall"], "cases": 5, "limit": None}
    (tmp_path / "sweep.json").write_text(json.dumps(meta))
    assert len(current_results(tmp_path)) == 5  # no ids recorded (yet): every row
    (tmp_path / "sweep.json").write_text(json.dumps({**meta, "ids": ["run0", "run2", "run4"]}))
    assert [r["id"] for r in current_results(tmp_path)] == ["run0", "run2", "run4"]
    text = sweep_report(tmp_path, plots=False)
    assert "3 runs of 5 cases: 2 ok, 1 failed" in text
    assert "(2 journal rows of cases no longer in the sweep file left out)" in text


def test_run_case_stops_at_its_wall_clock_limit():
    scenario = load_scenario(diagrams_dir() / "exp3_wall_with_dsm.yaml")
    text = dump_scenario(scenario)
    row = run_case(text, "slow", timeout=0.01)
    assert row["status"] == "failed"
    assert row["error"].startswith("WallTimeout: exp3_wall_with_dsm: stopped at ")
    assert "of 8.00 s simulated, over the wall-clock limit of 0.01 s" in row["error"]


def test_the_checked_in_sweep_reference_is_generated_from_the_spec():
    from erg_drake.sweep.spec import SPEC_KEYS
    from erg_drake.sweep.spec_docs import markdown

    text = markdown()
    assert (SWEEPS / "REFERENCE.md").read_text() == text, \
        "regenerate: python -m erg_drake.sweep.spec_docs > diagrams/sweeps/REFERENCE.md"
    for key in SPEC_KEYS:
        assert f"| `{key}` |" in text


def test_every_field_in_the_sweep_reference_has_a_meaning():
    from reference_tables import fields_without_meaning

    from erg_drake.sweep.spec_docs import markdown

    assert fields_without_meaning(markdown()) == [], "give these a docstring in erg_drake/sweep/spec.py"


def test_a_shipped_sweep_s_name_is_found_beside_its_own_output_folder(tmp_path, monkeypatch):
    """`erg-drake sweep static_safety --out static_safety` run again from the same folder:
    the output folder of that name is not the sweep file."""
    from erg_drake.sweep.spec import resolve_sweep_path
    monkeypatch.chdir(tmp_path)
    (tmp_path / "static_safety").mkdir()
    assert resolve_sweep_path("static_safety") == diagrams_dir() / "sweeps" / "static_safety.yaml"
    (tmp_path / "mine").mkdir()
    assert resolve_sweep_path("mine") == Path("mine")  # not shipped: the folder, refused later
