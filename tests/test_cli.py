"""erg-drake run: the run log contract, the HTML recording, and bad input."""

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from erg_drake.cli import main
from erg_drake.resources import diagrams_dir
from erg_drake.scenario import load_scenario

PD_SCENARIO = diagrams_dir() / "pd_steps.yaml"
CONTRACT_FIELDS = {"t", "q", "v", "tau", "walls", "spheres", "cylinders", "obstacle_t",
                   "segment_frames", "segment_radii", "scenario_yaml"}
HTML_MARKER = "data:application/octet-binary;base64"


def test_run_writes_log_and_self_contained_html(tmp_path):
    log, html = tmp_path / "run.npz", tmp_path / "run.html"
    assert main(["run", str(PD_SCENARIO), "--duration", "1.0", "--log", str(log),
                 "--html", str(html), "--quiet"]) == 0
    data = np.load(log)
    assert CONTRACT_FIELDS <= set(data.files)
    assert data["t"][-1] == pytest.approx(1.0)
    assert data["q"].shape == data["tau"].shape == (len(data["t"]), 7)
    assert "pd_steps" in str(data["scenario_yaml"])
    text = html.read_text()
    assert HTML_MARKER in text
    assert "http://" not in text.split("<script")[0]  # nothing fetched before the scripts


def test_console_script_runs(tmp_path):
    exe = shutil.which("erg-drake")
    command = [exe] if exe else [sys.executable, "-m", "erg_drake.cli"]
    done = subprocess.run(command + ["run", "pd_steps", "--duration", "0.2", "--quiet"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout == ""


BASE = (PD_SCENARIO.read_text())

BAD_INPUTS = {
    "yaml_syntax": ("name: [unclosed\n", "YAML syntax error: line"),
    "unknown_key": (BASE + "colour: red\n", "colour: unknown key"),
    "unknown_nested_key": (BASE.replace("payload: flange", "paylod: flange"),
                           "robot.paylod: unknown key"),
    "wrong_type": (BASE.replace("duration: 4.0", "duration: soon"),
                   "duration: expected a number, got 'soon'"),
    "wrong_length": (BASE.replace("[0.2, -0.6, 0.1, -2.2, 0.1, 1.7, 0.9]", "[0.2, -0.6]"),
                     "references[0].q: expected 7 values, got 2"),
    "nan": (BASE.replace("[0.2, -0.6, 0.1,", "[.nan, -0.6, 0.1,"),
            "references[0].q[0]: must be finite"),
    "inf": (BASE.replace("duration: 4.0", "duration: .inf"), "duration: must be finite"),
    "outside_limits_for_pd": (BASE.replace("[0.2, -0.6, 0.1, -2.2", "[0.2, -0.6, 0.1, 0.5"),
                              "references[0].q: joint 4 = 0.5 rad is outside the joint range"),
    "unknown_controller": (BASE.replace("type: pd", "type: lqr"),
                           "controller.type: unknown type 'lqr'"),
    "negative_gain": (BASE.replace("type: pd", "type: pd\n  kp: [120, 120, 120, 100, 50, 45, -1]"),
                      "controller.kp: values must be > 0"),
}


ERG = (diagrams_dir() / "exp3_wall_with_dsm.yaml").read_text()
BAD_INPUTS.update({
    "erg_kappa_not_positive": (ERG.replace("kappa_w: 100.0", "kappa_w: 0.0"), "erg.kappa_w: must be > 0"),
    "erg_zeta_not_above_delta": (ERG.replace("zeta_w: 0.25", "zeta_w: 0.005"),
                                 "erg.zeta_w: the influence margin must exceed delta_w"),
    "erg_e_term_not_positive": (ERG.replace("e_term: 12.0", "e_term: -1.0"), "erg.e_term: must be > 0"),
    "erg_zero_steps": (ERG.replace("prediction_steps: 100", "prediction_steps: 0"),
                       "erg.prediction_steps: must be >= 1"),
    "erg_horizon_shorter_than_period": (ERG.replace("prediction_steps: 100", "prediction_steps: 2"),
                                        "erg.period: the prediction horizon"),
    "wall_zero_normal": (ERG.replace("[0.6427876096865393, -0.7660444431189781, 0.0]", "[0, 0, 0]"),
                         "obstacles.walls[0].normal: must not be zero"),
    "wall_contains_robot": (ERG.replace("offset: 0.55}", "offset: 0.05}"),
                            "obstacles.walls[0]: already intersects the robot at robot.initial_q"),
    "negative_radius": (ERG.replace("segment_radii: [0, 0, 0, 0, 0, 0, 0]", "segment_radii: [0, 0, -0.1, 0, 0, 0, 0]"),
                        "robot.segment_radii: values must be >= 0"),
    "sphere_contains_robot": (ERG.replace("  walls:\n", "  spheres: [{center: [0.3, 0.0, 0.6], radius: 0.1}]\n  walls:\n"),
                              "obstacles.spheres[0]: already intersects the robot"),
    "unknown_payload": (ERG.replace("payload: flange_mass_2p5kg", "payload: anvil"),
                        "robot.payload: unknown payload 'anvil'"),
    "missing_motion_file": (ERG + "humans: [{file: nowhere.c3d}]\n", "nowhere.c3d: motion file not found"),
})


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_one_line_error_and_nothing_written(case, tmp_path, capsys):
    text, expected = BAD_INPUTS[case]
    scenario = tmp_path / "bad.yaml"
    scenario.write_text(text)
    log, html = tmp_path / "out.npz", tmp_path / "out.html"
    assert main(["run", str(scenario), "--log", str(log), "--html", str(html)]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("error: "), err
    assert expected in err
    assert list(tmp_path.iterdir()) == [scenario]


def test_missing_file(tmp_path, capsys):
    missing = tmp_path / "nope.yaml"
    assert main(["run", str(missing), "--log", str(tmp_path / "x.npz")]) != 0
    assert capsys.readouterr().err.strip() == f"error: {missing}: file not found"
    assert list(tmp_path.iterdir()) == []


def test_bad_duration_flag(tmp_path, capsys):
    assert main(["run", str(PD_SCENARIO), "--duration", "-1"]) != 0
    assert "--duration: must be > 0" in capsys.readouterr().err


@pytest.mark.parametrize("path", sorted(diagrams_dir().glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_is_valid(path):
    assert load_scenario(path).duration > 0  # parsed and validated (a bad file raises)
