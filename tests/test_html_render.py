"""The recorded HTML opens offline in headless Chromium and shows the scene."""

import shutil
import subprocess

import numpy as np
import pytest

from erg_drake.cli import main
from erg_drake.resources import diagrams_dir

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(html, png, profile):
    subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-unsafe-swiftshader", "--virtual-time-budget=8000",
         f"--user-data-dir={profile}", "--window-size=800,600", f"--screenshot={png}",
         html.as_uri()],
        check=True, capture_output=True, timeout=120)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")
def test_recording_renders_the_robot(tmp_path):
    from PIL import Image

    html, png = tmp_path / "run.html", tmp_path / "shot.png"
    assert main(["run", str(diagrams_dir() / "pd_steps.yaml"), "--duration", "0.5",
                 "--html", str(html), "--quiet"]) == 0
    screenshot(html, png, tmp_path / "profile")
    pixels = np.asarray(Image.open(png).convert("L"), dtype=float)[40:]  # below the controls bar
    # Meshcat's background is light grey; the Panda's housings are dark. A page whose
    # WebGL scene failed to draw has no dark pixels at all.
    dark = np.mean(pixels < 90)
    assert dark > 0.002, f"only {dark:.4%} dark pixels: the scene did not render"
