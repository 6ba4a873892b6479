"""Animated GIFs of a step or a run: the robot as a stick figure beside the SLIP, with the ground,
the CoM traces and a metre scale (matplotlib's animation, Pillow writer; no window, no global
matplotlib state: the figure has its own Agg canvas)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..defaults import GIF_FPS, GIF_SPEED_FACTOR
from ..errors import OutputError, ParameterError
from ..plots import ROBOT_COLOR, SLIP_COLOR, STYLE
from ..progress import progress_bar
from ..terrain.ground import Ground


def save_gif(
    playback,
    biped,
    path,
    speed_factor: float = GIF_SPEED_FACTOR,
    fps: float = GIF_FPS,
    view_width: float = 3.2,
    dpi: int = 80,
    progress: bool = False,
) -> dict:
    """Write an animated GIF of ``playback`` (a :class:`~biped_slip.viz.playback.Playback` of a step or a
    run) to ``path``.

    speed_factor : playback speed (1 = real time, 0.5 = half speed). fps : frames per second.
    view_width : [m] the width of the view, which follows the robot. Returns the frame count,
    the frame rate, the duration [s] and the file size [bytes]. ``progress``: a bar on stderr.
    """
    import matplotlib
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not (math.isfinite(speed_factor) and speed_factor > 0):
        raise ParameterError(f"speed_factor = {speed_factor}: it must be > 0 (1 = real time)")
    if not (math.isfinite(fps) and 1 <= fps <= 60):
        raise ParameterError(f"fps = {fps}: it must be in [1, 60]")
    n_frames = int(math.ceil(playback.duration / speed_factor * fps)) + 1
    with matplotlib.rc_context(STYLE):
        com_robot, com_slip = np.asarray(playback.robot_com), np.asarray(playback.slip_com)
        x_lo, x_hi = float(com_robot[:, 0].min()) - 2.0, float(com_robot[:, 0].max()) + 2.0
        ground = Ground.from_dict(playback.result.extra.get("ground"))  # the run's (flat if none)
        gx, gy = ground.outline(x_lo, x_hi)
        low, top, height = _frame(biped, com_robot, gy)
        fig = Figure(figsize=(6.4, height), dpi=dpi)
        FigureCanvasAgg(fig)
        ax = fig.subplots()
        ax.fill_between(gx, low - 0.4, gy, color="0.85", lw=0)
        ax.plot(gx, gy, color="0.3", lw=1.0)
        ax.plot(com_robot[:, 0], com_robot[:, 1], color=ROBOT_COLOR, lw=0.8, alpha=0.5)
        ax.plot(com_slip[:, 0], com_slip[:, 1], color=SLIP_COLOR, lw=0.8, alpha=0.6)
        (stance_leg,) = ax.plot([], [], "-", color="#1f77b4", lw=3.0, solid_capstyle="round")
        (swing_leg,) = ax.plot([], [], "-", color="0.45", lw=2.2, solid_capstyle="round")
        (torso,) = ax.plot([], [], "-", color="#3a7d44", lw=4.0, solid_capstyle="round")
        (hip,) = ax.plot([], [], "o", color=ROBOT_COLOR, ms=9)
        (slip_leg,) = ax.plot([], [], "-", color=SLIP_COLOR, lw=1.5)
        (slip_mass,) = ax.plot([], [], "o", color=SLIP_COLOR, ms=7, alpha=0.9)
        (scale,) = ax.plot([], [], "-", color="k", lw=2)
        scale_text = ax.text(0, 0, "1 m", fontsize=7, ha="center", va="bottom")
        clock = ax.text(0.01, 0.95, "", transform=ax.transAxes, fontsize=7, va="top")
        ax.set_aspect("equal")
        ax.set_ylim(low - 0.15, top)
        ax.set_yticks(np.arange(0.0, top + 1e-9, 0.5))
        ax.set_ylabel("y [m]")
        ax.set_xlabel("x [m]")
        handles, labels = [stance_leg, swing_leg, slip_mass], ["robot: stance leg", "swing leg", "SLIP"]
        if biped.has_torso:
            handles.insert(2, torso)
            labels.insert(2, "torso")
        ax.legend(
            handles,
            labels,
            fontsize=6,
            loc="upper right",
            ncol=len(handles),
        )
        fig.tight_layout()

        def draw(k):
            t = min(k * speed_factor / fps, playback.duration)
            foot, q, _ = playback.robot(t)
            p = biped.joint_positions(np.asarray(q)[: biped.n], foot)
            stance_leg.set_data(*np.array([p["A"], p["B"], p["H"]]).T)
            swing_leg.set_data(*np.array([p["H"], p["C"], p["D"]]).T)
            hip.set_data([p["H"][0]], [p["H"][1]])
            if "T" in p:
                torso.set_data(*np.array([p["H"], p["T"]]).T)
            s_foot, s_com = playback.slip(t)
            slip_leg.set_data([s_foot[0], s_com[0]], [s_foot[1], s_com[1]])
            slip_mass.set_data([s_com[0]], [s_com[1]])
            centre = float(p["H"][0])
            ax.set_xlim(centre - view_width / 2, centre + view_width / 2)
            x0 = centre + view_width / 2 - 1.25
            scale.set_data([x0, x0 + 1.0], [-0.08, -0.08])
            scale_text.set_position((x0 + 0.5, -0.075))
            clock.set_text(f"t = {t:.3f} s  ({speed_factor:g}x real time)")
            return stance_leg, swing_leg, torso, hip, slip_leg, slip_mass, scale, scale_text, clock

        anim = FuncAnimation(fig, draw, frames=n_frames, blit=False)
        path = Path(path)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with progress_bar(n_frames, "gif", progress, "frame") as bar:
                anim.save(path, writer=PillowWriter(fps=fps), progress_callback=lambda i, n: bar.update())
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return {"frames": n_frames, "fps": fps, "duration": n_frames / fps, "bytes": path.stat().st_size}


def _frame(biped, com_robot, ground_y) -> tuple[float, float, float]:
    """(the ground's lowest height [m], the axes' top [m], the figure's height [in]) of the GIF."""
    low = min(0.0, float(np.min(ground_y)))
    usual = 1.6 if biped.has_torso else 1.0
    # a flight well above the usual (a bounce on a blind step up) keeps the robot in the frame, a
    # folded knee up to 0.3 m above the CoM and the legend above it (the gait keeps the usual)
    high = float(com_robot[:, 1].max()) + 0.4
    top = high if high > usual + 0.1 else usual
    # the axes are drawn to scale: a ground below 0 or a higher flight makes them taller, and the
    # figure with them (else the x label falls off the frame)
    height = (3.9 if biped.has_torso else 3.0) * (top + 0.15 - low) / (usual + 0.15)
    return low, top, height
