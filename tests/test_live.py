"""`erg-drake live`: driven from outside as a browser drives it (Meshcat's websocket), the
robot follows the sliders, the governor responds, Stop saves the log, and the live page
renders in headless Chromium."""

import asyncio
import shutil
import socket
import subprocess
import sys
import time

import msgpack
import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from tornado.websocket import websocket_connect

from erg_drake.erg.core import GOVERNOR_DIAGNOSTICS
from erg_drake.model.body import franka_body
from erg_drake.obstacles.geometry import ObstacleSet, closest_point_on_segment
from erg_drake.resources import diagrams_dir
from erg_drake.scenario.load import load_scenario
from erg_drake import names
from erg_drake.run import live
from erg_drake.run.diagram import build_diagram
from erg_drake.station.visualization import capsule_clearance_lines

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def send(port, messages):
    """What the page sends when a slider moves or a button is pressed."""

    async def go():
        connection = await websocket_connect(f"ws://localhost:{port}")
        for m in messages:
            await connection.write_message(msgpack.packb(m), binary=True)
        await asyncio.sleep(0.1)
        connection.close()

    asyncio.run(go())


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")
def test_live_follows_the_sliders_and_stops_on_the_button(tmp_path):
    from PIL import Image

    port, log = free_port(), tmp_path / "live.npz"
    process = subprocess.Popen(
        [sys.executable, "-m", "erg_drake.cli", "live", "exp3_wall_with_dsm", "--port", str(port),
         "--log", str(log), "--html", str(tmp_path / "live.html")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        assert f"http://localhost:{port}" in process.stdout.readline()
        time.sleep(1.0)
        target = {"q_r 1": 0.9, "q_r 4": -1.6}
        send(port, [{"type": "slider", "name": k, "value": v} for k, v in target.items()])
        set_at = time.perf_counter()
        png = tmp_path / "live.png"
        dark = 0.0
        for wait_ms in (6000, 15000, 30000, 60000):  # a loaded machine draws the page later
            subprocess.run(
                [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--enable-unsafe-swiftshader", f"--timeout={wait_ms}",
                 f"--user-data-dir={tmp_path / 'p'}", "--window-size=800,600",
                 f"--screenshot={png}", f"http://localhost:{port}"],
                check=True, capture_output=True, timeout=180)
            pixels = np.asarray(Image.open(png).convert("L"), dtype=float)[40:]
            dark = np.mean(pixels < 90)
            if dark > 0.002:
                break
        time.sleep(max(0.0, 3.0 - (time.perf_counter() - set_at)))
        send(port, [{"type": "button", "name": "Stop"}])
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err
    assert "stopped by the Stop button" in out
    assert dark > 0.002, f"only {dark:.4%} dark pixels: the live page did not draw the robot"

    run = np.load(log)
    later = run["erg_t"] > run["erg_t"][-1] - 0.5
    np.testing.assert_allclose(run["q_r"][later][:, [0, 3]], [[0.9, -1.6]] * later.sum())
    assert abs(run["q_r"][0, 0] - 0.9) > 0.5  # the target came from the slider, mid-run
    q = run["q"][-1]
    assert abs(q[0] - 0.9) < 0.05 and abs(q[3] + 1.6) < 0.05  # the robot went there
    moves = run["erg_diagnostics"][:, GOVERNOR_DIAGNOSTICS.index("step_norm")]
    assert np.sum(moves > 1e-6) > 20  # ... through the governor, tick by tick
    assert (tmp_path / "live.html").stat().st_size > 100_000


def _live(name):
    """(scenario, meshcat, diagram, initialized simulator) of a shipped scenario, live."""
    s = load_scenario(diagrams_dir() / name)
    meshcat = Meshcat()
    diagram = build_diagram(s, meshcat=meshcat, live=True)
    simulator = Simulator(diagram)
    simulator.Initialize()
    return s, meshcat, diagram, simulator


def test_person_buttons_start_the_approach_and_sliders_shift_it():
    s, meshcat, diagram, simulator = _live("exp5_human_approach.yaml")
    root = simulator.get_mutable_context()
    source = names.find_system(diagram, names.OBSTACLES)
    head = lambda: source.get_human_obstacles_output_port().Eval(  # noqa: E731
        source.GetMyContextFromRoot(root)).spheres[0, :3].copy()
    standing = head()
    simulator.AdvanceTo(0.5)
    np.testing.assert_allclose(head(), standing)  # no button yet: the person stands
    meshcat.SetSliderValue(live.PERSON_SLIDERS[2], 0.1)
    simulator.AdvanceTo(0.52)
    np.testing.assert_allclose(head(), standing + [0, 0, 0.1])
    start = s.humans[0].approaches[0].t_start
    assert live.approach_button(0) in meshcat.GetButtonNames()
    meshcat._InjectWebsocketMessage(msgpack.packb({"type": "button", "name": "approach 1"}))
    simulator.AdvanceTo(0.53)
    pressed = 0.53
    simulator.AdvanceTo(pressed + 1.0)
    motion = source.people[0][0]
    expected = np.asarray(motion.sample(start + 1.0).points["head"], float).reshape(3)
    assert np.linalg.norm(head() - [0, 0, 0.1] - expected) < 0.05  # 1 s into the approach
    assert np.linalg.norm(head() - standing) > 0.1


def test_person_sliders_shift_and_play_a_whole_recorded_person():
    s, meshcat, diagram, simulator = _live("hrc_hammering.yaml")
    root = simulator.get_mutable_context()
    source = names.find_system(diagram, names.OBSTACLES)
    rows = lambda: source.get_human_obstacles_output_port().Eval(  # noqa: E731
        source.GetMyContextFromRoot(root))
    assert rows().cylinder_regions == ("upper_arm", "lower_arm", "torso", "left_upper_arm",
                                       "left_lower_arm")
    standing = rows()
    simulator.AdvanceTo(0.3)
    meshcat.SetSliderValue(live.PERSON_SLIDERS[0], -0.2)
    simulator.AdvanceTo(0.32)
    shifted = rows()  # every part, both arms included, moved 0.2 m toward the robot
    np.testing.assert_allclose(shifted.spheres[:, :3], standing.spheres[:, :3] + [-0.2, 0, 0])
    np.testing.assert_allclose(shifted.cylinders[:, [0, 3]], standing.cylinders[:, [0, 3]] - 0.2)
    assert live.PLAY_BUTTON in meshcat.GetButtonNames()
    meshcat._InjectWebsocketMessage(msgpack.packb({"type": "button", "name": live.PLAY_BUTTON}))
    simulator.AdvanceTo(0.33 + 1.5)
    motion = source.people[0][0]
    left = np.asarray(motion.sample(1.5).points["left_wrist"], float) + [-0.2, 0, 0]
    # 1.5 s into the recording (the person walking up): the left lower arm ends there.
    assert np.linalg.norm(rows().cylinders[4, 3:6] - left) < 0.05
    assert np.linalg.norm(left - shifted.cylinders[4, 3:6]) > 0.1  # and it did move


def test_governor_panel_shows_delta_and_names_the_binding_term():
    s, meshcat, diagram, simulator = _live("exp3_wall_with_dsm.yaml")
    meshcat.SetSliderValue(live.JOINT_SLIDER.format(1), 1.2)  # toward the wall
    simulator.AdvanceTo(0.6)
    panel = names.find_system(diagram, "governor_panel")
    root = simulator.get_context()
    panel.ForcedPublish(panel.GetMyContextFromRoot(root))
    d = names.find_system(diagram, "erg").GetOutputPort("diagnostics").Eval(
        names.find_system(diagram, "erg").GetMyContextFromRoot(root))
    terms = {t: d[GOVERNOR_DIAGNOSTICS.index(f"dsm_{t}")] for t in panel.terms}
    finite = {t: v for t, v in terms.items() if np.isfinite(v)}
    binding = min(finite, key=finite.get)
    assert [n for n in meshcat.GetButtonNames() if n.startswith("binding: ")] == [
        f"binding: {binding}"]
    assert meshcat.GetSliderValue(live.DSM_SLIDER) == pytest.approx(
        min(d[GOVERNOR_DIAGNOSTICS.index("dsm")], 10.0), abs=1e-3)
    assert meshcat.GetSliderValue(live.TERM_SLIDER.format(binding)) == pytest.approx(
        min(finite[binding], 10.0), abs=1e-3)


def test_every_capsule_gets_its_clearance_line():
    body = franka_body()
    rng = np.random.default_rng(5)
    points = rng.normal(0, 0.3, (len(body.point_frames), 3)) + [0.3, 0, 0.5]
    obstacles = ObstacleSet([[0, 0, -1, 0.0]], [[0.6, 0.2, 0.5, 0.1], [0.0, -0.5, 0.8, 0.05]],
                            [[0.4, -0.3, 0.0, 0.4, -0.3, 1.5, 0.06]])
    lines = capsule_clearance_lines(points, body, obstacles)
    assert [i for i, *_ in lines] == list(range(body.num_capsules))
    p0, p1 = body.capsule_ends(points)
    s = np.linspace(0, 1, 2001)[:, None]
    for i, a, b, clearance in lines:
        samples = p0[i] + s * (p1[i] - p0[i])  # an independent, sampled distance
        wall = np.min(samples[:, 2]) - body.radii[i]
        spheres = [np.min(np.linalg.norm(samples - c[:3], axis=1)) - c[3] - body.radii[i]
                   for c in obstacles.spheres]
        axis = obstacles.cylinders[0]
        _, on_axis = closest_point_on_segment(axis[:3], axis[3:6], samples)
        cylinder = np.min(np.linalg.norm(samples - on_axis, axis=1)) - axis[6] - body.radii[i]
        assert clearance == pytest.approx(min([wall, cylinder] + spheres), abs=2e-3)
        assert np.linalg.norm(b - a) == pytest.approx(abs(clearance), abs=1e-9)
