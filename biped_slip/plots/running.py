"""Figures of a run: the CoM over the run, the motor torques, one stride, step by step."""

from __future__ import annotations

import numpy as np

from ..terrain.ground import Ground
from .step import motor_labels
from .style import MOTOR_COLORS, ROBOT_COLOR, SLIP_COLOR, _figure, _styled


def _phase_shading(ax, t, phase):
    """Shade the flight intervals (phase 1) of a run's time axis [s]."""
    edges = np.flatnonzero(np.diff(np.r_[0, phase.astype(int), 0]))
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(t[a], t[min(b, t.size - 1)], color="0.9", lw=0)


def _run_conditions(result) -> str:
    """ ", model error -5 %, apex +10 mm, MuJoCo, control at 1 kHz": what set the run apart from the periodic gait, for titles."""
    out = ""
    if result.extra.get("model_error"):
        out += f", model error {100 * result.extra['model_error']:+g} %"
    if result.extra.get("perturb_apex"):
        out += f", apex {1e3 * result.extra['perturb_apex']:+g} mm"
    if result.extra.get("control_rate"):
        plant = {"mujoco": "MuJoCo", "pinocchio": "own engine"}.get(
            result.extra.get("plant"), result.extra.get("plant")
        )
        out += f", {plant}, control at {result.extra['control_rate'] / 1e3:g} kHz"
    ground = _ground(result)
    if ground is not None:
        out += ", ground known" if result.extra.get("ground_known") else ", blind on rough ground"
    pushes = result.extra.get("pushes") or []
    if pushes:
        out += ", pushes " + ", ".join(f"{p['impulse']:+g} N s at {p['time']:g} s" for p in pushes)
    return out


def _ground(result):
    """The run's ground (:class:`~biped_slip.terrain.ground.Ground`), or None when flat."""
    data = result.extra.get("ground")
    ground = Ground.from_dict(data) if data else None
    return None if ground is None or ground.flat else ground


def _draw_ground(ax, result, x_min: float, x_max: float) -> None:
    """The ground's outline (flat: the line y = 0), filled below."""
    ground = _ground(result)
    if ground is None:
        ax.axhline(0.0, color="k", lw=0.8)
        return
    x, y = ground.outline(x_min, x_max)
    ax.plot(x, y, color="k", lw=1.0, label="ground")
    ax.fill_between(x, y, min(float(np.min(y)), 0.0) - 1.0, color="0.85", lw=0, zorder=0)


@_styled
def run_com(result, title=None):
    """The CoM of the robot (thick) and the SLIP (thin) over a whole run, the stance feet marked."""
    fig = _figure(figsize=(10, 3.6))
    ax = fig.subplots()
    arrays = result.arrays
    com, slip = arrays["com"], arrays["slip_com"]
    ax.plot(com[:, 0], com[:, 1], color=ROBOT_COLOR, lw=3.0, label="robot CoM (thick)")
    ax.plot(slip[:, 0], slip[:, 1], color=SLIP_COLOR, lw=1.1, label="SLIP CoM (thin)")
    feet = arrays["stance_foot"][arrays["phase"] == 0]
    _, first = np.unique(feet[:, 0], return_index=True)
    ax.plot(feet[first, 0], feet[first, 1], "^", color="k", ms=5, label="stance feet")
    span = (float(np.min(com[:, 0])) - 0.5, float(np.max(com[:, 0])) + 0.5)
    _draw_ground(ax, result, *span)
    ax.set_xlim(*span)
    low = min(0.0, float(np.min(feet[:, 1]))) if feet.size else 0.0
    ax.set_ylim(low - 0.05, max(1.0, float(np.max(com[:, 1])) + 0.25))
    ax.set_xlabel("x [m] (from the first stance foot)")
    ax.set_ylabel("CoM height y [m]")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    ax.set_title(
        title
        or f"Running: {result.steps_completed} steps at {result.gait['speed']:g} m/s, {result.variant}"
        f"{_run_conditions(result)} (end: {result.end})",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


@_styled
def run_torques(result, title=None):
    """Motor torques [N m] over a run, flight phases shaded; the motors' torque bounds dashed
    where they have one (the largest torque each gives, in its colour)."""
    fig = _figure(figsize=(10, 4.3))
    ax = fig.subplots()
    arrays = result.arrays
    t, u = arrays["t"], arrays["u"]
    _phase_shading(ax, t, arrays["phase"])
    motors = result.robot.get("motors", [])
    bounds = [(m.get("limits") or {}).get("peak_torque") for m in motors]
    for i, (name, color) in enumerate(zip(motor_labels(result), MOTOR_COLORS)):
        ax.plot(t, u[:, i], color=color, lw=1.2, label=f"{name} (u{i + 1}), peak |u| {np.max(np.abs(u[:, i])):.1f} N m")
    if any(b is not None for b in bounds):
        same = len(set(bounds)) == 1
        for i, (b, color) in enumerate(zip(bounds, MOTOR_COLORS)):
            if b is None or (same and i):
                continue
            label = f"torque bound +-{b:g} N m" + ("" if same else f" (u{i + 1})")
            ax.axhline(b, color="k" if same else color, lw=0.9, ls="--", label=label)
            ax.axhline(-b, color="k" if same else color, lw=0.9, ls="--")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time [s] (grey: flight)")
    ax.set_ylabel("motor torque u [N m]")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=4, frameon=False)
    ax.set_title(
        title
        or "Motor torques over the run (names and senses follow the current stance leg: "
        "at each touchdown the knees swap and the hip's sense q3 - q1 flips)",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


@_styled
def run_stride(result, biped, step: int = 1, n_frames: int = 14, title=None):
    """Stick diagram of one full stride (stance then flight) of step ``step``."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    arrays = result.arrays
    sel = np.flatnonzero(arrays["step"] == min(step, int(arrays["step"].max())))
    fig = _figure(figsize=(8, 4.2))
    ax = fig.subplots()
    idx = sel[np.unique(np.linspace(0, sel.size - 1, n_frames).round().astype(int))]
    cmap = colormaps["viridis"]
    t0, t1 = arrays["t"][sel[0]], arrays["t"][sel[-1]]
    for i in idx:
        p = biped.joint_positions(arrays["q"][i], arrays["stance_foot"][i])
        c = cmap((arrays["t"][i] - t0) / max(t1 - t0, 1e-12))
        style = "-" if arrays["phase"][i] == 0 else "--"
        ax.plot(*np.array([p["A"], p["B"], p["H"]]).T, style, color=c, lw=2.2)
        ax.plot(*np.array([p["H"], p["C"], p["D"]]).T, style, color=c, lw=1.1, alpha=0.8)
        if "T" in p:  # a torso
            ax.plot(*np.array([p["H"], p["T"]]).T, style, color=c, lw=3.0, alpha=0.8)
        ax.plot(*p["H"], "o", color=c, ms=5)
    ax.plot(arrays["com"][sel, 0], arrays["com"][sel, 1], ":", color="k", lw=1.2, label="CoM path")
    sm = ScalarMappable(cmap=cmap, norm=Normalize(0.0, 1e3 * (t1 - t0)))
    fig.colorbar(sm, ax=ax, label="time from touchdown [ms]", shrink=0.8)
    xs = arrays["com"][sel, 0]
    _draw_ground(ax, result, float(np.min(xs)) - 0.6, float(np.max(xs)) + 0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(
        title
        or f"One stride (step {step}): stance solid, flight dashed; thick: the leg that was in stance"
        + ("; the bar above the hip: the torso" if biped.has_torso else ""),
        fontsize=9,
    )
    return fig


@_styled
def run_steps(result, title=None):
    """Per step: H_G [kg m^2/s], the synchronization error (log) and the apex height [m]."""
    fig = _figure(figsize=(11, 3.6))
    axes = fig.subplots(1, 3)
    steps = result.completed_steps
    k = [s.index for s in steps]
    gait = result.robot_gait or {}

    def around(ax, values, centre, half):  # a readable range: at least +-half around the centre
        lo, hi = min(min(values), centre), max(max(values), centre)
        pad = max(half, 0.1 * (hi - lo))
        ax.set_ylim(lo - pad, hi + pad)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")

    H = [s.angular_momentum_about_com for s in steps]
    H0 = gait.get("angular_momentum_about_com", H[0])
    axes[0].plot(k, H, "o-", color=ROBOT_COLOR)
    around(axes[0], H, H0, 0.05 * abs(H0) + 0.1)
    axes[0].set_ylabel("H_G at touchdown [kg m^2/s]")
    axes[0].set_title("angular momentum about the CoM", fontsize=9)
    err = [max(s.largest_sync_error, 1e-16) for s in steps]
    axes[1].semilogy(k, err, "o-", color="C3")
    axes[1].set_ylim(min(1e-13, min(err) / 3), max(1e-2, max(err) * 3))
    axes[1].set_ylabel("max |rho - l| [m], |gamma - alpha| [rad]")
    axes[1].set_title("synchronization error in stance", fontsize=9)
    apex = [s.apex_height for s in steps]
    apex0 = result.gait["apex_height"]
    axes[2].plot(k, apex, "o-", color=SLIP_COLOR, label="robot's apex")
    axes[2].axhline(apex0, color="k", lw=0.8, ls="--", label="periodic gait's apex")
    around(axes[2], apex, apex0, 0.002)
    axes[2].set_ylabel("apex height [m]")
    axes[2].set_title("apex height after each stance", fontsize=9)
    axes[2].legend(fontsize=7, loc="lower right")
    for ax in axes:
        ax.set_xlabel("step")
    fig.suptitle(
        title or f"Step by step ({result.variant}, {result.gait['speed']:g} m/s{_run_conditions(result)})",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig
