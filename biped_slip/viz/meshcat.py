"""Meshcat playback of a simulated step (optional: nothing else in the package imports this).

The robot is drawn from its URDF visual geometry with Pinocchio's ``MeshcatVisualizer``; the
SLIP (point mass and spring leg from the same foot) is drawn beside it, with the ground, the
CoM traces and an arrow for the ground reaction force. Stance and flight both play.

Two ways out:

* :func:`export_html`: a self-contained HTML animation. The scene commands are recorded
  without any server (:class:`RecordingWindow`) and packed with meshcat's own viewer bundle
  into one file, the same layout as meshcat's ``static_html``; it plays offline.
* :func:`start_viewer`: the live meshcat server on localhost; the caller stops it with
  :func:`stop_viewer`.

Our scene is in the x-y plane with y up; meshcat's world has z up, so the whole scene hangs
under one node rotated by +90 degrees about x.
"""

from __future__ import annotations

import base64
import math
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ..defaults import MESHCAT_FPS, MESHCAT_SPEED_FACTOR
from ..errors import OutputError, ParameterError, VizError
from ..robot.model import floating_root_joint
from .playback import Playback

try:
    import meshcat
    import meshcat.geometry as mg
    import meshcat.transformations as tf
    import umsgpack
    from meshcat.animation import Animation
except ImportError as exc:  # pragma: no cover - meshcat is a dependency
    raise VizError(f"biped_slip.viz.meshcat needs meshcat ({exc}); install it with: pip install meshcat") from None

import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

ROOT = "biped_slip"
ROBOT = f"{ROOT}/robot"
SLIP_DEPTH = 0.45  # [m] the SLIP is drawn this far beside the robot (out of the sagittal plane)
GRF_SCALE = 1.0 / 5000.0  # [m/N] length of the force arrow
ORANGE = 0xFF7F0E


class RecordingWindow:
    """Stands in for meshcat's ViewerWindow: records the commands instead of sending them."""

    def __init__(self):
        self.commands: list[bytes] = []
        self.web_url = None

    def send(self, command):
        self.commands.append(umsgpack.packb(command.lower()))

    def get_scene(self) -> str:
        return static_html(self.commands)


def static_html(commands) -> str:
    """One HTML page holding meshcat's viewer bundle and the scene commands (no network)."""
    js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    calls = "".join(
        'fetch("data:application/octet-binary;base64,{}").then(r => r.arrayBuffer())'
        ".then(b => viewer.handle_command_bytearray(new Uint8Array(b)));\n".format(base64.b64encode(c).decode())
        for c in commands
    )
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>biped_slip: the robot beside the SLIP</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{calls}
</script>
</body>
</html>
"""


# ---------------------------------------------------------------------------- scene
def _visual_models(biped):
    """Flight-model-shaped model and its visual geometry (the ankle locked, as in biped.flight_model)."""
    urdf = str(biped.description.urdf_path)
    full = pin.buildModelFromUrdf(urdf, floating_root_joint())
    geom = pin.buildGeomFromUrdf(full, urdf, pin.VISUAL)
    model, visual = pin.buildReducedModel(full, geom, [full.getJointId("stance_ankle")], pin.neutral(full))
    return model, visual


def _leg_transform(foot, com, depth=0.0):
    """A unit-height cylinder (axis y) stretched from ``foot`` to ``com`` (x-y plane)."""
    d = np.asarray(com) - np.asarray(foot)
    length = float(np.hypot(*d))
    angle = math.atan2(-d[0], d[1])
    T = tf.rotation_matrix(angle, [0, 0, 1]) @ np.diag([1.0, max(length, 1e-6), 1.0, 1.0])
    T[:3, 3] = [(foot[0] + com[0]) / 2, (foot[1] + com[1]) / 2, depth]
    return T


def _trace(points, color, depth=0.0):
    pts = np.vstack([np.asarray(points).T, np.full(len(points), depth)]).astype(np.float32)
    return mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=color, linewidth=2))


def build_scene(vis, biped, result, speed_factor: float = MESHCAT_SPEED_FACTOR, fps: float = MESHCAT_FPS):
    """Draw the robot, SLIP, ground, traces and force arrow into ``vis`` and set the animation.

    ``result`` is a :class:`~biped_slip.running.result.Result` (a step or a run).
    ``speed_factor`` 1 plays in real time, 0.1 ten times slower; ``fps`` frames per second of
    playback. Returns the number of animation frames.
    """
    if not (math.isfinite(speed_factor) and speed_factor > 0):
        raise ParameterError(f"speed_factor = {speed_factor}: it must be > 0 (1 = real time)")
    if not (math.isfinite(fps) and 1 <= fps <= 240):
        raise ParameterError(f"fps = {fps}: it must be in [1, 240]")
    model, visual = _visual_models(biped)
    data, vdata = model.createData(), pin.GeometryData(visual)
    viz = MeshcatVisualizer(model, None, visual)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROBOT)
    upright = tf.rotation_matrix(math.pi / 2, [1, 0, 0])  # our x-y plane into meshcat's x-z
    vis[ROOT].set_transform(upright)
    play = Playback(result)
    com_robot = play.robot_com
    x_lo, x_hi = float(np.min(com_robot[:, 0])) - 2.0, float(np.max(com_robot[:, 0])) + 2.0
    vis[f"{ROOT}/ground"].set_object(mg.Box([x_hi - x_lo, 0.02, 1.6]), mg.MeshLambertMaterial(color=0x9A8F80))
    vis[f"{ROOT}/ground"].set_transform(tf.translation_matrix([0.5 * (x_lo + x_hi), -0.011, SLIP_DEPTH / 2]))
    slip_mat = mg.MeshLambertMaterial(color=ORANGE, opacity=0.85, transparent=True)
    vis[f"{ROOT}/slip/mass"].set_object(mg.Sphere(0.07), slip_mat)
    vis[f"{ROOT}/slip/leg"].set_object(mg.Cylinder(1.0, 0.012), slip_mat)
    vis[f"{ROOT}/grf"].set_object(mg.Cylinder(1.0, 0.015), mg.MeshLambertMaterial(color=0xCC2222))
    vis[f"{ROOT}/com"].set_object(mg.Sphere(0.03), mg.MeshLambertMaterial(color=0x111111))
    vis[f"{ROOT}/traces/robot_com"].set_object(_trace(com_robot, 0x111111))
    vis[f"{ROOT}/traces/slip_com"].set_object(_trace(play.slip_com, ORANGE, SLIP_DEPTH))
    # camera: from the side, looking at the middle of the step
    mid = 0.0 if play.follow else float(np.mean(com_robot[:, 0]))
    vis["/Cameras/default"].set_transform(tf.translation_matrix([mid, 0.0, 0.45]))
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.25, 2.6])
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", [0.97, 0.97, 0.97])
    vis["/Background"].set_property("bottom_color", [0.82, 0.84, 0.86])

    n_frames = int(math.ceil(play.duration / speed_factor * fps)) + 1
    anim = Animation(default_framerate=int(round(fps)))
    names = [viz.getViewerNodeName(g, pin.VISUAL) for g in visual.geometryObjects]
    for k in range(n_frames):
        t = min(k * speed_factor / fps, play.duration)
        foot, q, grf = play.robot(t)
        qf, _ = biped.flight_to_pinocchio(foot, np.zeros(2), q, np.zeros_like(q))
        pin.forwardKinematics(model, data, qf)
        pin.updateGeometryPlacements(model, data, visual, vdata)
        com = pin.centerOfMass(model, data, qf)[:2]
        s_foot, s_com = play.slip(t)
        with anim.at_frame(vis, k) as frame:
            for g, name in zip(visual.geometryObjects, names):
                T = applyScalingOnHomegeneousTransform(vdata.oMg[visual.getGeometryId(g.name)].homogeneous, g.meshScale)
                frame[name].set_transform(T)
            frame[f"{ROOT}/com"].set_transform(tf.translation_matrix([com[0], com[1], 0.0]))
            frame[f"{ROOT}/slip/mass"].set_transform(tf.translation_matrix([s_com[0], s_com[1], SLIP_DEPTH]))
            frame[f"{ROOT}/slip/leg"].set_transform(_leg_transform(s_foot, s_com, SLIP_DEPTH))
            tip = foot + GRF_SCALE * grf
            frame[f"{ROOT}/grf"].set_transform(_leg_transform(foot, tip if np.any(grf) else foot + 1e-6, 0.0))
            if play.follow:  # keep the robot in view: the scene slides back under a fixed camera
                frame[ROOT].set_transform(tf.translation_matrix([-play.camera_x(t), 0.0, 0.0]) @ upright)
    vis.set_animation(anim, play=True, repetitions=1000)
    return n_frames


def export_html(result, biped, path, speed_factor: float = MESHCAT_SPEED_FACTOR, fps: float = MESHCAT_FPS) -> Path:
    """Write a self-contained HTML animation of ``result`` (a step's or a run's
    :class:`~biped_slip.running.result.Result`) to ``path``; returns the path."""
    window = RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    build_scene(vis, biped, result, speed_factor, fps)
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(window.get_scene())
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


# ---------------------------------------------------------------------------- live viewer
def _start_server(timeout: float = 20.0, zmq_url: str | None = None):
    """Start ``meshcat.servers.zmqserver`` as a subprocess; (process, zmq_url, web_url)."""
    args = [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"]
    if zmq_url:
        args += ["--zmq-url", zmq_url]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + timeout
    lines = []
    while time.monotonic() < deadline:
        ready, _, _ = select.select([proc.stdout], [], [], 0.2)
        if ready:
            line = proc.stdout.readline().decode(errors="replace").strip()
            lines.append(line)
            if line.startswith("zmq_url="):
                zmq = line.split("=", 1)[1]
                web = proc.stdout.readline().decode(errors="replace").strip().split("=", 1)[1]
                return proc, zmq, web
        if proc.poll() is not None:
            err = proc.stderr.read().decode(errors="replace").strip().splitlines()
            raise VizError(f"the meshcat server exited ({(err or lines or ['no output'])[-1]})")
    proc.kill()
    raise VizError(f"the meshcat server did not start within {timeout:g} s")


class _LiveWindow(meshcat.visualizer.ViewerWindow):
    def __init__(self, proc, zmq_url, web_url):
        self.server_proc, self.zmq_url, self.web_url = proc, zmq_url, web_url
        self.connect_zmq()


def start_viewer(
    result, biped, speed_factor: float = MESHCAT_SPEED_FACTOR, fps: float = MESHCAT_FPS, zmq_port: int | None = None
):
    """Start a meshcat server on localhost, load the scene and play it.

    Returns ``(visualizer, url)``; stop it with :func:`stop_viewer`.
    """
    zmq_url = None
    if zmq_port is not None:
        if not 1024 <= zmq_port <= 65535:
            raise ParameterError(f"port = {zmq_port}: it must be in [1024, 65535]")
        zmq_url = f"tcp://127.0.0.1:{zmq_port}"
        import socket

        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", zmq_port)) == 0:
                raise VizError(f"port {zmq_port} is already in use; choose another with --port")
    proc, zmq, web = _start_server(zmq_url=zmq_url)
    vis = meshcat.Visualizer(window=_LiveWindow(proc, zmq, web))
    try:
        build_scene(vis, biped, result, speed_factor, fps)
    except BaseException:
        stop_viewer(vis)
        raise
    return vis, web


def stop_viewer(vis) -> None:
    """Stop the meshcat server that :func:`start_viewer` started."""
    proc = getattr(vis.window, "server_proc", None)
    try:
        vis.window.zmq_socket.close(linger=0)
    except Exception:  # noqa: BLE001 - closing is best effort
        pass
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
