"""erg-drake plot draws the expected panels from a short log."""

import numpy as np
from PIL import Image

from erg_drake.cli import main
from erg_drake.resources import diagrams_dir


def test_plot_panels_and_timing(tmp_path):
    log = tmp_path / "exp3.npz"
    assert main(["run", str(diagrams_dir() / "exp3_wall_with_dsm.yaml"), "--duration", "1.0",
                 "--log", str(log), "--quiet"]) == 0
    out = tmp_path / "figures"
    assert main(["plot", str(log), "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["clearance.png", "dsm.png", "joints.png", "usage.png"]
    for p in out.iterdir():
        image = np.asarray(Image.open(p).convert("L"))
        assert image.shape[0] > 300 and image.std() > 5  # a drawn figure, not a blank one
    assert main(["plot", "--timing", str(log), "--out", str(out)]) == 0
    assert (out / "timing.png").exists()


def test_plot_of_a_pd_run_has_no_dsm_panel(tmp_path):
    log = tmp_path / "pd.npz"
    assert main(["run", str(diagrams_dir() / "pd_steps.yaml"), "--duration", "0.5",
                 "--log", str(log), "--quiet"]) == 0
    assert main(["plot", str(log), "--out", str(tmp_path / "f")]) == 0
    assert sorted(p.name for p in (tmp_path / "f").iterdir()) == ["joints.png", "usage.png"]


def test_the_dsm_legend_names_only_the_run_s_terms_and_figures_name_the_scenario(
        tmp_path, monkeypatch):
    from erg_drake.judge import plots
    from erg_drake.runlog import load_log
    log_path = tmp_path / "exp3.npz"
    assert main(["run", "exp3_wall_with_dsm", "--duration", "0.3", "--log", str(log_path),
                 "--quiet"]) == 0
    drawn = {}
    real_save = plots._save

    def capture(fig, out, name, title):
        drawn[name] = (title, [t.get_text() for ax in fig.axes if ax.get_legend()
                               for t in ax.get_legend().get_texts()])
        return real_save(fig, out, name, title)

    monkeypatch.setattr(plots, "_save", capture)
    log = load_log(log_path)
    plots.plot_log(log, tmp_path / "f")
    legend = drawn["dsm"][1]
    finite = {str(n) for i, n in enumerate(log["dsm_names"])
              if np.isfinite(log["dsm_terms"][1:, i]).any()}
    assert {t.removeprefix("κΔ ") for t in legend if t.startswith("κΔ")} == finite
    assert "wall" in finite and "sphere" not in finite  # exp. 3: a wall, no sphere
    assert all(title.startswith("exp3_wall_with_dsm") for title, _ in drawn.values()), drawn


def test_the_plot_modules_leave_the_matplotlib_backend_alone(tmp_path):
    """Importing the plotting code (and drawing with it) keeps the process's backend: in a
    notebook it is the inline one, and a forced Agg left its figures undisplayed."""
    import subprocess
    import sys

    code = ("import matplotlib; matplotlib.use('svg')\n"
            "import erg_drake.cli, erg_drake.judge.plots, erg_drake.sweep.report as r\n"
            "from pathlib import Path\n"
            f"r.write_plots(Path({str(tmp_path)!r}), [{{'torque_usage': 0.5}}, {{'torque_usage': 0.7}}], [])\n"
            "print(matplotlib.get_backend())\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "svg"
    assert list(tmp_path.glob("hist_*.png"))


def test_draw_dsm_leaves_out_the_initialization_sample():
    """The governor's diagnostics at t = 0 are its initial zeros, logged before any update
    (erg-drake check skips them): drawn, Δ and every term, disabled ones too, fell to 0."""
    from matplotlib.figure import Figure

    from erg_drake.erg.safety_margin import TERMS
    from erg_drake.judge.plots import draw_dsm

    terms = np.full((3, len(TERMS)), np.inf)
    terms[:, TERMS.index("wall")] = [0.0, 2.0, 1.5]
    terms[0] = 0.0
    log = {"erg_t": np.array([0.0, 0.01, 0.02]), "dsm": np.array([0.0, 2.0, 1.5]),
           "dsm_terms": terms, "dsm_names": np.array(TERMS)}
    ax = Figure().subplots()
    draw_dsm(ax, log)
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert set(lines) >= {"κΔ wall", "Δ (eq. 43)"} and "κΔ sphere" not in lines
    np.testing.assert_array_equal(lines["Δ (eq. 43)"].get_xdata(), [0.01, 0.02])
    np.testing.assert_array_equal(lines["Δ (eq. 43)"].get_ydata(), [2.0, 1.5])
