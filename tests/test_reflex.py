"""The optional Franka-like reflex stops a run at the first exceeded hardware limit."""

import numpy as np

from erg_drake.cli import main


def test_reflex_stops_the_run_and_keeps_the_log(tmp_path, capsys):
    # Exp. 1 with the printed κ and a true 10 ms step, no guard: it exceeds the limits.
    text = ("base: exp1_obstacle_free.yaml\nerg: {kappa_scale: 1.0, step_guard: false}\n"
            "robot: {reflex: true}\n")
    scenario = tmp_path / "hot.yaml"
    scenario.write_text(text)
    log = tmp_path / "hot.npz"
    assert main(["run", str(scenario), "--log", str(log), "--quiet"]) == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "reflex at t = " in err and "exceeds" in err, err
    data = np.load(log)
    assert "reflex" in data.files and data["t"][-1] < 2.0
    assert str(data["reflex"]) in err


def test_reflex_does_not_trip_on_the_shipped_run(tmp_path):
    text = "base: exp1_obstacle_free.yaml\nrobot: {reflex: true}\n"
    scenario = tmp_path / "exp1.yaml"
    scenario.write_text(text)
    assert main(["run", str(scenario), "--duration", "4.0", "--quiet"]) == 0
