"""Figures from run logs (matplotlib, PNG, headless), in the style of Merckaert et al.'s figures.

    erg-drake plot LOG.npz --out DIR          joints, DSM terms, limit usage, clearances
    erg-drake plot --timing LOG.npz ... --out DIR   compute time per update (Fig. 14)

The files are drawn on `matplotlib.figure.Figure`s, not through pyplot: no backend is
chosen or changed, so importing this module in a notebook leaves its inline figures alone
(it used to switch the process to Agg). `draw_dsm` and `draw_clearance` draw the same
panels into any Axes (a notebook's `plt.subplots`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from erg_drake.model.chain import trajectory_points
from erg_drake.obstacles.geometry import cylinder_distances, sphere_distances
from erg_drake.obstacles.geometry import wall_clearance
from erg_drake.judge.metrics import hardware_limits, hull_metrics, logged_body
from erg_drake.model.chain import ChainModel
from erg_drake.model.robot import make_panda_plant
from erg_drake.scenario.load import scenario_from_log
from erg_drake.runlog import load_log
from erg_drake.errors import InputError
from erg_drake.files import check_output_dir


def _title(log, what: str) -> str:
    """The figure's title: the scenario it shows and what is drawn."""
    return f"{scenario_from_log(log).name}: {what}"


def _save(fig: Figure, out: Path, name: str, title: str) -> Path:
    fig.suptitle(title, fontsize=10)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def plot_joints(log, out: Path) -> Path:
    """q, q_v and q_r per joint (Figs. 4, 6, 8 top)."""
    limits = hardware_limits()
    fig = Figure(figsize=(8, 12))
    axes = fig.subplots(7, 1, sharex=True)
    for j, ax in enumerate(axes):
        ax.axhspan(limits.q_max[j], limits.q_max[j] + 0.3, color="red", alpha=0.1)
        ax.axhspan(limits.q_min[j] - 0.3, limits.q_min[j], color="red", alpha=0.1)
        if "q_r" in log:
            ax.step(log["erg_t"], log["q_r"][:, j], where="post", color="k", ls="--", label="q_r")
            ax.plot(log["erg_t"], log["q_v"][:, j], color="tab:orange", label="q_v (eq. 12)")
        elif "q_applied" in log:
            ax.plot(log["t"], log["q_applied"][:, j], color="k", ls="--", label="q_applied")
        ax.plot(log["t"], log["q"][:, j], color="tab:blue", label="q")
        ax.set_ylabel(f"q{j + 1} [rad]")
        lo, hi = np.min(log["q"][:, j]), np.max(log["q"][:, j])
        ax.set_ylim(min(lo, limits.q_min[j]) - 0.1 if lo - limits.q_min[j] < 0.3 else lo - 0.2,
                    max(hi, limits.q_max[j]) + 0.1 if limits.q_max[j] - hi < 0.3 else hi + 0.2)
    axes[0].legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1].set_xlabel("t [s]")
    return _save(fig, out, "joints", _title(log, "joint positions"))


def plot_dsm(log, out: Path) -> Path:
    """Δ and every κΔ term (Figs. 4, 6, 8 bottom)."""
    fig = Figure(figsize=(8, 4))
    draw_dsm(fig.subplots(), log)
    return _save(fig, out, "dsm", _title(log, "dynamic safety margin"))


def draw_dsm(ax, log) -> None:
    """Δ (the governor's dynamic safety margin, eq. 43) and every κΔ term of an ERG run's
    log over time, into `ax`. The first sample is left out, as `erg-drake check` leaves it
    out: it is the governor's initialization, logged before any update, whose zeros drew
    Δ and every term (disabled ones too) at 0 at t = 0."""
    ticks = slice(1, None) if len(log["erg_t"]) > 1 else slice(None)
    t, dsm, terms = log["erg_t"][ticks], log["dsm"][ticks], log["dsm_terms"][ticks]
    for i, name in enumerate(log["dsm_names"]):
        values = terms[:, i]
        if np.all(np.isinf(values)):
            continue
        ax.plot(t, values, lw=1, label=f"κΔ {name}")
    ax.plot(t, dsm, color="k", lw=2, label="Δ (eq. 43)")
    ax.axhline(0, color="red", lw=0.8)
    top = np.nanmax(np.where(np.isfinite(terms), terms, np.nan))
    ax.set_ylim(min(-1, np.nanmin(terms[np.isfinite(terms)], initial=0)),
                min(top, 5 * max(np.max(dsm), 1)))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("dynamic safety margin [-]")
    ax.legend(fontsize=8, ncol=3)


def plot_usage(log, out: Path) -> Path:
    """Commanded torque and joint speed over their limits (limit band at 1)."""
    limits = hardware_limits()
    fig = Figure(figsize=(8, 6))
    axes = fig.subplots(2, 1, sharex=True)
    for ax, values, limit, label in ((axes[0], log["tau"], limits.tau_max, "|τ_i| / τ_max,i"),
                                     (axes[1], log["v"], limits.qd_max, "|q̇_i| / q̇_max,i")):
        for j in range(values.shape[1]):
            ax.plot(log["t"], np.abs(values[:, j]) / limit[j], lw=1, label=f"joint {j + 1}")
        ax.axhspan(1, 1.5, color="red", alpha=0.15)
        ax.set_ylim(0, max(1.2, float(np.max(np.abs(values) / limit)) + 0.05))
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7, ncol=7)
    axes[1].set_xlabel("t [s]")
    return _save(fig, out, "usage", _title(log, "limit usage"))


def plot_clearance(log, out: Path) -> Path | None:
    """Minimum clearance per obstacle type over time (Figs. 7, 9): the robot's real hulls
    (solid) and the body the controller keeps off obstacles (dashed); None without obstacles."""
    fig = Figure(figsize=(8, 4))
    if not draw_clearance(fig.subplots(), log):
        return None
    return _save(fig, out, "clearance", _title(log, "clearances"))


def draw_clearance(ax, log) -> bool:
    """plot_clearance's panel into `ax`; False (nothing drawn) when the run has no obstacles."""
    scenario = scenario_from_log(log)
    body = logged_body(log)
    points, _ = trajectory_points(ChainModel.from_body(make_panda_plant(), body), log["q"], log["v"])
    hull = hull_metrics(log, scenario)["series"]
    t = log["t"]
    index = np.clip(np.searchsorted(log["obstacle_t"], t, side="right") - 1, 0, None)
    drawn = False
    model = {}
    if len(log["walls"]):
        model["wall"] = np.min(wall_clearance(points, log["walls"], body.point_radii), axis=(-2, -1))
    for kind, f in (("sphere", sphere_distances), ("cylinder", cylinder_distances)):
        rows = log[f"{kind}s"]
        if rows.shape[1]:
            model[kind] = np.min(f(points, rows[index], body), axis=(-2, -1))
    for (kind, values), eq, color in zip(model.items(), (6, 7, 8), ("C0", "C1", "C2")):
        ax.plot(t, hull[kind], color=color, label=f"{kind}, robot hulls (eq. {eq})")
        ax.plot(t, values, color=color, ls="--", lw=0.8, label=f"{kind}, controller's body")
        drawn = True
    if not drawn:
        return False
    ax.axhspan(-0.1, 0, color="red", alpha=0.15)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("minimum clearance [m]")
    ax.legend(fontsize=7)
    return True


def plot_braking(log, out: Path, joint: int = 3) -> Path:
    """Joseph et al. Figs. 5–6: t_col vs the available stopping time; joint velocity in its band."""
    names = [str(n) for n in log["braking_diagnostic_names"]]
    d = log["braking_diagnostics"]
    c = {n: i for i, n in enumerate(names)}
    t = log["braking_t"]
    fig = Figure(figsize=(8, 8))
    axes = fig.subplots(3, 1, sharex=True)
    axes[0].plot(t, np.minimum(d[:, c["t_col"]], 5), label="t_col = d_s / v_h")
    axes[0].plot(t, d[:, c["t_stop_available"]], label="t'_stop (eq. 4)")
    axes[0].set_ylabel("time [s]")
    axes[0].set_ylim(0, min(5, 1.1 * float(np.max(np.minimum(d[:, c["t_col"]], 5))) + 0.1))
    axes[0].legend(fontsize=8)
    band = d[:, c[f"qd_brake_{joint}"]]
    index = np.clip(np.searchsorted(log["t"], t - 1e-9), 0, len(log["t"]) - 1)
    axes[1].fill_between(t, -band, band, color="red", alpha=0.2, label=f"safe band ±|q̇_brake,{joint}| (eq. 6)")
    axes[1].plot(t, log["qd_command"][:, joint - 1], lw=1, label="q̇_cmd")
    axes[1].plot(t, log["v"][index, joint - 1], lw=1, label="q̇ measured")
    axes[1].set_ylabel(f"joint {joint} [rad/s]")
    axes[1].legend(fontsize=8)
    axes[2].plot(t, d[:, c["separation"]], label="d_s (sensor)")
    axes[2].plot(t, 1e3 * d[:, c["tracking_error"]], label="tracking error [mm]")
    axes[2].plot(t, d[:, c["time_scale"]], label="trajectory rate ṡ")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(fontsize=8)
    return _save(fig, out, "braking", _title(log, "braking QP"))


def plot_log(log, out) -> list[Path]:
    out = Path(out)
    paths = [plot_joints(log, out), plot_usage(log, out)]
    if "dsm" in log:
        paths.append(plot_dsm(log, out))
    if "braking_diagnostics" in log:
        paths.append(plot_braking(log, out))
    clearance = plot_clearance(log, out)
    if clearance is not None:
        paths.append(clearance)
    return paths


def plot_timing(logs: dict[str, dict], out) -> Path:
    """Mean ERG compute time per update with its standard deviation (Merckaert et al. Fig. 14)."""
    names = list(logs)
    means = [1e3 * np.mean(logs[n]["erg_compute_s"][1:]) for n in names]
    stds = [1e3 * np.std(logs[n]["erg_compute_s"][1:]) for n in names]
    fig = Figure(figsize=(max(4, 1.2 * len(names)), 4))
    ax = fig.subplots()
    ax.bar(names, means, yerr=stds, capsize=4, color="tab:blue")
    ax.axhline(10, color="red", lw=0.8, label="ERG period 10 ms")
    ax.set_ylabel("governor update [ms]")
    ax.legend(fontsize=8)
    return _save(fig, Path(out), "timing", "governor update time: " + ", ".join(names))


def main(logs, out, timing=False) -> int:

    check_output_dir(out, "--out")
    stems = [Path(p).stem for p in logs]
    if len(set(stems)) < len(stems):  # logs of one name in other folders: one set each
        stems = [f"{k + 1}_{stem}" for k, stem in enumerate(stems)]
    loaded = {stem: load_log(p) for stem, p in zip(stems, logs)}  # all read before any is drawn
    if timing:
        for (stem, log), p in zip(loaded.items(), logs):
            if "erg_compute_s" not in log:
                raise InputError(str(p), "--timing", "the log has no governor updates "
                                 "(not an ERG run)")
        print(plot_timing(loaded, out))
        return 0
    for name, log in loaded.items():
        target = Path(out) / name if len(loaded) > 1 else Path(out)
        for path in plot_log(log, target):
            print(path)
    return 0
