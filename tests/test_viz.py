"""Meshcat playback: offline HTML in a real headless Chromium, and the live viewer on localhost."""

import asyncio
import shutil
import socket
import subprocess
import sys
import urllib.request

import numpy as np
import pytest

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def step():
    from biped_slip.robot.model import build_biped
    from biped_slip.running import simulate_step
    from biped_slip.template.gait import find_periodic_gait

    biped = build_biped("parallel")
    return biped, simulate_step(biped, find_periodic_gait())


@pytest.fixture(scope="module")
def html(step, tmp_path_factory):
    from biped_slip.viz.meshcat import export_html

    biped, result = step
    return export_html(result, biped, tmp_path_factory.mktemp("viz") / "step.html")


def test_viz_is_optional():
    code = (
        "import sys, biped_slip, biped_slip.cli, biped_slip.sim, biped_slip.studies.paper; "
        "print('biped_slip.viz.meshcat' in sys.modules, 'meshcat' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_html_is_compact_and_offline(html):
    text = html.read_text()
    assert html.stat().st_size < 4e6
    assert 'src="http' not in text and "http://" not in text.split("<script", 1)[0]
    import base64
    import re

    import umsgpack

    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", text)
    paths = " ".join(umsgpack.unpackb(base64.b64decode(b)).get("path", "") for b in blobs)
    for link in ("stance_shank", "swing_shank", "hip_mass", "slip/leg", "ground"):
        assert link in paths
    kinds = [umsgpack.unpackb(base64.b64decode(b))["type"] for b in blobs]
    assert kinds.count("set_animation") == 1


def _chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    assert exe, "headless Chromium is needed (Debian package 'chromium'; .ci/run installs it)"
    return exe


def _screenshot(html, out, budget_ms, user_dir):
    exe = _chromium()
    proc = subprocess.run(
        [
            exe,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={user_dir}",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=900,600",
            f"--virtual-time-budget={budget_ms}",
            f"--screenshot={out}",
            html.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    import matplotlib.image as mpimg

    return (mpimg.imread(out)[:, :, :3] * 255).astype(int), proc.stderr


def _console_errors(log):
    lines = [ln for ln in log.splitlines() if "CONSOLE" in ln]
    return [ln for ln in lines if "Uncaught" in ln or "Error" in ln.split("CONSOLE", 1)[1].split("source:")[0]]


def test_html_plays_in_headless_chromium(html, tmp_path):
    early, log1 = _screenshot(html, tmp_path / "a.png", 250, tmp_path / "profile_a")
    late, log2 = _screenshot(html, tmp_path / "b.png", 2500, tmp_path / "profile_b")
    for img in (early, late):
        colours = np.unique(img.reshape(-1, 3) // 8, axis=0)
        assert len(colours) > 50, "blank or single-colour page"
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        shank_blue = (b > r + 60) & (b > g + 20)
        hip_dark = (r < 90) & (g < 90) & (b < 90)
        slip_orange = (r > 190) & (g > 70) & (g < 180) & (b < 90)
        assert shank_blue.sum() > 100 and hip_dark.sum() > 50 and slip_orange.sum() > 50
    assert np.mean(np.abs(early - late)) > 0.5, "the animation did not move"
    assert not _console_errors(log1 + log2)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _scene_paths(web_url, timeout=10.0):
    import umsgpack
    from tornado.websocket import websocket_connect

    ws_url = "ws://" + web_url.split("://", 1)[1].split("/", 1)[0] + "/"

    async def read():
        ws = await websocket_connect(ws_url)
        paths = []
        try:
            while True:
                msg = await asyncio.wait_for(ws.read_message(), 2.0)
                if msg is None:
                    break
                data = umsgpack.unpackb(msg)
                paths.append(data.get("path", ""))
        except asyncio.TimeoutError:
            pass
        ws.close()
        return paths

    return asyncio.run(asyncio.wait_for(read(), timeout + 5))


def test_live_viewer_serves_the_robot(step):
    from biped_slip.viz.meshcat import start_viewer, stop_viewer

    biped, result = step
    vis, url = start_viewer(result, biped, speed_factor=0.5, fps=10)
    proc = vis.window.server_proc
    try:
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as resp:
            assert resp.status == 200 and b"meshcat" in resp.read().lower()
        paths = " ".join(_scene_paths(url))
        for link in ("stance_shank", "stance_thigh", "swing_thigh", "swing_shank", "hip_mass"):
            assert link in paths
        assert "slip/mass" in paths and "grf" in paths
    finally:
        stop_viewer(vis)
    assert proc.poll() is not None  # the server we started is gone


def test_busy_port_is_a_clear_error(step):
    from biped_slip.errors import VizError
    from biped_slip.viz.meshcat import start_viewer

    biped, result = step
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(VizError, match=f"port {port} is already in use"):
            start_viewer(result, biped, zmq_port=port)


def test_show_cli(tmp_path, capsys):
    from biped_slip.cli import main

    assert main(["show", "--variant", "parallel", "--html", str(tmp_path / "s.html")]) == 0
    assert (tmp_path / "s.html").stat().st_size > 1e5
    capsys.readouterr()
    assert main(["show", "--html", str(tmp_path / "t.html"), "--speed-factor", "0"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--speed-factor 0: a playback speed in (0, 100]" in err


def test_gif_of_a_step_and_a_run(tmp_path, capsys):
    from PIL import Image

    from biped_slip.cli import main

    assert main(["show", "--gif", str(tmp_path / "step.gif"), "--fps", "10"]) == 0
    im = Image.open(tmp_path / "step.gif")
    assert im.n_frames >= 5 and im.size[0] > 300
    first = np.asarray(im.convert("RGB")).copy()
    im.seek(im.n_frames - 1)
    assert np.any(np.asarray(im.convert("RGB")) != first)  # the robot moves
    assert main(["run", "--steps", "2", "--no-figures", "--out", str(tmp_path / "run")]) == 0
    assert main(["show", "--run", str(tmp_path / "run"), "--gif", str(tmp_path / "run.gif"), "--fps", "10"]) == 0
    assert "frames at 10 fps" in capsys.readouterr().out
    assert (tmp_path / "run.gif").stat().st_size < 3e6
