"""erg-drake run: the run log contract, the HTML recording, and bad input."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from erg_drake.cli import main
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario

PD_SCENARIO = diagrams_dir() / "pd_steps.yaml"
CONTRACT_FIELDS = {"t", "q", "v", "tau", "walls", "spheres", "cylinders", "obstacle_t",
                   "body_point_frames", "body_point_offsets", "body_capsules", "body_radii",
                   "body_names", "sphere_regions", "cylinder_regions", "scenario_yaml"}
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


from bad_inputs import BAD_INPUTS  # noqa: E402  (tests/bad_inputs.py, shared with test_scenario.py)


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
    assert "--duration: must be a finite number > 0" in capsys.readouterr().err


@pytest.mark.parametrize("path", sorted(diagrams_dir().glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_is_valid(path):
    assert load_scenario(path).duration > 0  # parsed and validated (a bad file raises)


@pytest.mark.parametrize("data, expected", [
    (b"name: caf\xe9\n", "not a UTF-8 text file"),
    (b"", "the file is empty"),
    (b"\x89PNG\r\n\x1a\n" + bytes(32), "not a UTF-8 text file"),
], ids=["latin1", "empty", "binary"])
def test_run_on_a_file_that_is_not_a_scenario(data, expected, tmp_path, capsys):
    scenario = tmp_path / "bad.yaml"
    scenario.write_bytes(data)
    assert main(["run", str(scenario), "--log", str(tmp_path / "x.npz")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: {scenario}: {err.split(': ', 2)[2]}" and expected in err, err
    assert list(tmp_path.iterdir()) == [scenario]


def _not_run_logs(folder: Path) -> dict[str, tuple[Path, str]]:
    text = folder / "notes.npz"
    text.write_text("just some text\n")
    single = folder / "array.npy"
    np.save(single, np.zeros(3))
    other = folder / "other.npz"
    np.savez(other, x=np.zeros(3))
    real = folder / "real.npz"
    assert main(["run", str(PD_SCENARIO), "--duration", "0.05", "--log", str(real), "--quiet"]) == 0
    truncated = folder / "truncated.npz"
    truncated.write_bytes(real.read_bytes()[: real.stat().st_size // 2])
    real.unlink()
    return {"text": (text, "not a run log (not an .npz archive of arrays)"),
            "npy": (single, "not a run log (a single .npy array"),
            "other_npz": (other, "not a run log (no field t, q, v, tau"),
            "truncated": (truncated, "not a run log (a damaged or truncated .npz archive"),
            "folder": (folder / "sub", "is a folder, not a run log"),
            "missing": (folder / "nowhere.npz", "no run log and no partial log")}


@pytest.mark.parametrize("command", ["check", "plot"])
def test_check_and_plot_on_files_that_are_not_run_logs(command, tmp_path, capsys):
    (tmp_path / "sub").mkdir()
    cases = _not_run_logs(tmp_path)
    capsys.readouterr()
    out = tmp_path / "figures"
    for name, (path, expected) in cases.items():
        argv = [command, str(path)] + (["--out", str(out)] if command == "plot" else [])
        assert main(argv) == 2, name
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"error: {path}: ") and expected in err, (name, err)
        assert len(err.splitlines()) == 1, err
    assert not out.exists()  # nothing half-written


def test_unreachable_pose_reference_is_reported_on_stderr_and_in_the_log(tmp_path, capsys):
    scenario = tmp_path / "far.yaml"
    scenario.write_text("name: far\nduration: 0.3\ncontroller: {type: erg}\nreferences:\n"
                        "  - {t: 0.1, pose: {xyz: [5, 0, 0], rpy_deg: [180, 0, 0]}}\n")
    log = tmp_path / "far.npz"
    assert main(["run", str(scenario), "--log", str(log), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "warning: far: references[0].pose: out of reach from t = 0.10 s" in err, err
    assert "out of reach" in str(np.load(log)["warnings"][0])


def test_a_joint_reference_outside_the_range_is_a_warning_for_a_governor(tmp_path, capsys):
    """An ERG keeps the arm in its range short of such a reference (it runs); the warning
    names the joint and the range (pd refuses it: no governor, tests/bad_inputs.py)."""
    scenario = tmp_path / "wide.yaml"
    scenario.write_text("name: wide\nduration: 0.2\ncontroller: {type: erg}\nreferences:\n"
                        "  - {t: 0.1, q: [0, 0, 0, -0.01, 0, 1.5, 0.7]}\n")
    assert main(["run", str(scenario), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert ("warning: wide: references[0].q: joint 4 = -0.01 rad is outside the joint range "
            "[-3.072, -0.0698]") in err, err


def _flags(text: str) -> dict:
    return dict((f.strip(" \\'\n").lstrip("-").split("=", 1) + ["true"])[:2]
                for f in text.split("\\\n")[1:])


def test_driver_command_gives_the_loop_the_governor_models(capsys):
    """The printed flags × drake-franka-driver's own K_P/K_D tables (franka_driver.cc) are the
    gains the position-mode governor predicts with."""
    from erg_drake.station.lcm import deployed
    assert main(["driver-command", "exp1_obstacle_free"]) == 0
    flags = _flags(capsys.readouterr().out)
    assert flags["control_mode"] == "position" and flags["use_torque_for_position"] == "true"
    assert flags["torque_coriolis_scale"] == "0" and flags["torque_inertia_scale"] == "0"
    assert flags["torque_zero_desired_velocity"] == "true"
    assert flags["lcm_url"].startswith("udpm://")  # memq:// cannot reach another process
    model = deployed(load_scenario(diagrams_dir() / "exp1_obstacle_free.yaml")).controller
    kp_table = np.array([875, 1050, 1050, 875, 175, 350, 87.5])
    kd_table = np.array([37.5, 50, 37.5, 25, 5, 3.75, 2.5])
    np.testing.assert_allclose(float(flags["torque_kp_scale"]) * kp_table, model.kp)
    np.testing.assert_allclose(float(flags["torque_kd_scale"]) * kd_table, model.kd)
    assert main(["driver-command", "braking_human_walking"]) == 0
    flags = _flags(capsys.readouterr().out)
    assert flags["control_mode"] == "velocity" and float(flags["expire_sec"]) == 0.01


def _bad_arguments(tmp: Path) -> dict:
    """case -> (argv, the part of the one-line error it must give); each is refused before
    anything runs, so nothing is written."""
    (tmp / "a_file").write_text("x")
    (tmp / "a_folder").mkdir()
    locked = Path("/proc")  # not writable, not even by root
    log = diagrams_dir() / "pd_steps.yaml"  # any scenario: it is never run
    return {
        "duration_inf": (["run", "pd_steps", "--duration", "1e400"], "--duration: must be a finite"),
        "duration_nan": (["run", "pd_steps", "--duration", "nan"], "--duration: must be a finite"),
        "rate_inf": (["serve", "pd_steps", "--rate", "inf"], "--rate: must be a finite"),
        "html_folder": (["run", "pd_steps", "--html", str(tmp / "a_folder")], "--html: is a folder"),
        "html_unwritable": (["run", "pd_steps", "--html", str(locked / "x.html")],
                            "--html: cannot write in"),
        "log_under_a_file": (["run", "pd_steps", "--log", str(tmp / "a_file" / "x.npz")],
                             "--log: "),
        "serve_log_unwritable": (["serve", "pd_steps", "--log", str(locked / "x.npz")],
                                 "--log: cannot write in"),
        "lcm_unknown_provider": (["run", "pd_steps", "--lcm", "notaurl://x"], "unknown LCM URL"),
        "lcm_not_multicast": (["serve", "pd_steps", "--lcm", "udpm://10.0.0.1:7667"],
                              "multicast IPv4 address"),
        "people_unknown_provider": (["people", "exp6_plate_and_human", "--lcm", "udp://x"],
                                    "unknown LCM URL"),
        "plot_out_a_file": (["plot", str(log), "--out", str(tmp / "a_file")],
                            "--out: "),
        "sweep_out_a_file": (["sweep", str(diagrams_dir() / "sweeps" / "static_safety.yaml"),
                              "--out", str(tmp / "a_file")], "--out: "),
    }


BAD_ARGUMENT_CASES = ("duration_inf", "duration_nan", "rate_inf", "html_folder",
                      "html_unwritable", "log_under_a_file", "serve_log_unwritable",
                      "lcm_unknown_provider", "lcm_not_multicast", "people_unknown_provider",
                      "plot_out_a_file", "sweep_out_a_file")


@pytest.mark.parametrize("case", BAD_ARGUMENT_CASES)
def test_bad_arguments_are_refused_before_anything_runs(case, tmp_path, capsys):
    argv, expected = _bad_arguments(tmp_path)[case]
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and expected in err[0], err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing written


def test_a_bad_lcm_url_in_a_scenario_is_an_input_error(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text((diagrams_dir() / "pd_steps.yaml").read_text() + "lcm: {url: 'tcpq://x'}\n")
    assert main(["run", str(path)]) == 2
    assert "lcm.url: unknown LCM URL 'tcpq://x'" in capsys.readouterr().err


def test_plot_of_two_logs_of_one_name_writes_both(tmp_path):
    logs = []
    for k in (1, 2):
        (tmp_path / f"d{k}").mkdir()
        logs.append(tmp_path / f"d{k}" / "run.npz")
        assert main(["run", "pd_steps", "--duration", "0.2", "--log", str(logs[-1]), "--quiet"]) == 0
    assert main(["plot", *map(str, logs), "--out", str(tmp_path / "plots")]) == 0
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == ["1_run", "2_run"]
    assert main(["plot", str(logs[0]), "--timing", "--out", str(tmp_path / "t")]) == 2


def _interrupt_a_run(tmp_path, extra):
    """`erg-drake run pd_steps` for a long duration, SIGINT once it has simulated a while."""
    import signal
    import time
    exe = shutil.which("erg-drake")
    command = [exe] if exe else [sys.executable, "-m", "erg_drake.cli"]
    # SIGINT at its default in the child: a background job (CI under nohup) ignores it, and
    # Python then installs no KeyboardInterrupt handler.
    proc = subprocess.Popen(command + ["run", "pd_steps", "--duration", "1000"] + extra,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = b""
    deadline = time.monotonic() + 120
    while b"simulated   " not in seen and time.monotonic() < deadline:  # the progress line
        seen += proc.stderr.read1(256)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    progress_free = (seen + err).decode().replace("\r", "\n").splitlines()
    return proc.returncode, [line for line in progress_free
                             if line.strip() and not line.startswith("pd_steps: simulated")]


def test_ctrl_c_with_a_log_keeps_the_simulated_part_and_says_so(tmp_path):
    code, lines = _interrupt_a_run(tmp_path, ["--log", "r.npz", "--html", "r.html"])
    assert code == 130
    assert len(lines) == 1 and lines[0].startswith("interrupted: ") and "r.npz" in lines[0], lines
    data = np.load(tmp_path / "r.npz")
    t_stop = float(data["interrupted_at"])
    assert 0.1 < t_stop < 1000 and data["t"][-1] == pytest.approx(t_stop, abs=0.002)
    assert len(data["t"]) == len(data["q"]) == len(data["tau"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.npz"]  # no recording, no parts
    assert main(["check", str(tmp_path / "r.npz")]) in (0, 1)


def test_ctrl_c_without_a_log_writes_nothing(tmp_path):
    code, lines = _interrupt_a_run(tmp_path, [])
    assert code == 130
    assert lines == [f"interrupted: {diagrams_dir() / 'pd_steps.yaml'}: nothing written"], lines
    assert list(tmp_path.iterdir()) == []


def test_check_into_a_pipe_whose_reader_left_is_quiet(tmp_path):
    """`erg-drake check LOG | head -1`: the reader closes the pipe; no traceback."""
    log = tmp_path / "r.npz"
    assert main(["run", "pd_steps", "--duration", "0.1", "--log", str(log), "--quiet"]) == 0
    exe = shutil.which("erg-drake")
    command = [exe] if exe else [sys.executable, "-m", "erg_drake.cli"]
    proc = subprocess.Popen(command + ["check", str(log)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()  # before it writes a line
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0
    assert "Traceback" not in err and "BrokenPipe" not in err, err


def test_a_hand_on_the_paper_body_is_named_as_not_kept_off_obstacles(tmp_path, capsys):
    scenario = tmp_path / "paper_hand.yaml"
    scenario.write_text("base: table_reach_down\nrobot: {body: paper}\n")
    assert main(["run", str(scenario), "--duration", "0.05", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "the paper chain ends at the flange, so the payload (franka_hand" in err, err
