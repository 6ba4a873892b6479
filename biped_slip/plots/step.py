"""The paper's figures of one step (Fig. 3-5) and the synchronization error, from a
:class:`~biped_slip.running.result.Result` of one step."""

from __future__ import annotations

import math

import numpy as np

from .style import MOTOR_COLORS, ROBOT_COLOR, SLIP_COLOR, _figure, _styled


def _polar(points, foot):
    """(rho [m], gamma [rad]) of points (N, 2) about ``foot`` (N, 2), gamma from the vertical."""
    rel = np.asarray(points) - np.asarray(foot)
    return np.hypot(rel[:, 0], rel[:, 1]), np.arctan2(-rel[:, 0], rel[:, 1])


def motor_labels(result) -> list[str]:
    """The motors' names with spaces, in the order of u."""
    return [m.replace("_", " ") for m in result.motors]


@_styled
def com_trajectories(result, title=None):
    """Fig. 3a: CoM of the robot (thick) and the SLIP (thin) over one step; leg angles dashed.

    Top: to scale, with the legs at touchdown and take-off; bottom: the CoM height magnified.
    """
    fig = _figure(figsize=(8, 6.2))
    ax, zoom = fig.subplots(2, 1, gridspec_kw={"height_ratios": [1.25, 1]})
    stance, flight = result.phase(0, 0), result.phase(0, 1)
    com = np.vstack([stance["com"], flight["com"]])
    slip = result.arrays["slip"]
    if result.kind == "run":  # the SLIP of the first step only (a single step's goes on to its touchdown)
        slip = slip[result.arrays["slip_t"] <= np.r_[stance["t"], flight["t"]][-1]]
    l0 = result.leg_length
    for a in (ax, zoom):
        a.plot(com[:, 0], com[:, 1], color=ROBOT_COLOR, lw=3.2, label="kneed robot CoM (thick)")
        a.plot(slip[:, 0], slip[:, 1], color=SLIP_COLOR, lw=1.1, label="SLIP CoM (thin)")
        a.plot(*stance["com"][0], "o", color=ROBOT_COLOR, ms=5, label="touchdown")
        a.plot(*stance["com"][-1], "s", color=ROBOT_COLOR, ms=5, label="take-off")
        if flight["t"].size:
            a.plot(*flight["com"][-1], "v", color=ROBOT_COLOR, ms=7, label="robot touchdown (swing foot)")
        a.plot(slip[-1, 0], slip[-1, 1], "v", color=SLIP_COLOR, ms=7, label="SLIP touchdown")
    slip_alpha = _polar(stance["slip_com"], stance["stance_foot"])[1]
    for alpha, name in ((slip_alpha[0], "touchdown"), (slip_alpha[-1], "take-off")):
        x, y = -l0 * math.sin(alpha), l0 * math.cos(alpha)
        ax.plot([0, x], [0, y], "--", color="0.4", lw=1)
        ax.annotate(
            f"{name} angle\n{alpha:+.3f} rad",
            (0.5 * x, 0.5 * y),
            xytext=(-78 if x < 0 else 8, 0),
            textcoords="offset points",
            fontsize=8,
            color="0.3",
        )
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_ylim(-0.05, max(0.9, float(np.max(com[:, 1])) + 0.1))
    ax.set_aspect("equal", adjustable="box")
    ax.set_ylabel("CoM height y [m]")
    ax.set_title(title or "Fig. 3a: CoM over one step, parallel springs (stance foot at x = 0)", fontsize=10)
    lo, hi = float(np.min(com[:, 1])), float(np.max(np.r_[com[:, 1], slip[:, 1]]))
    pad = 0.1 * (hi - lo) + 1e-3
    zoom.set_ylim(lo - pad, hi + pad)
    zoom.set_xlabel("horizontal CoM position x [m] (stance foot at 0)")
    zoom.set_ylabel("CoM height y [m] (magnified)")
    zoom.legend(loc="lower right", fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


@_styled
def stick_diagram(result, biped, n_frames: int = 9, title=None):
    """Fig. 3b: the robot in stance, touchdown to take-off (stance leg dark, swing leg light)."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    fig = _figure(figsize=(6, 5))
    ax = fig.subplots()
    stance = result.phase(0, 0)
    t = stance["t"]
    idx = np.unique(np.linspace(0, t.size - 1, n_frames).round().astype(int))
    cmap = colormaps["viridis"]
    for k, i in enumerate(idx):
        p = biped.joint_positions(stance["q"][i, : biped.n], stance["stance_foot"][i])
        c = cmap(k / max(1, len(idx) - 1))
        ax.plot(*np.array([p["A"], p["B"], p["H"]]).T, "-", color=c, lw=2.4)
        ax.plot(*np.array([p["H"], p["C"], p["D"]]).T, "-", color=c, lw=1.2, alpha=0.7)
        if "T" in p:  # a torso
            ax.plot(*np.array([p["H"], p["T"]]).T, "-", color=c, lw=3.5, alpha=0.8)
        ax.plot(*p["H"], "o", color=c, ms=6)
    ax.plot(stance["com"][:, 0], stance["com"][:, 1], ":", color="k", lw=1.2, label="CoM path")
    sm = ScalarMappable(cmap=cmap, norm=Normalize(1e3 * t[0], 1e3 * t[-1]))
    fig.colorbar(sm, ax=ax, label="time from touchdown [ms]", shrink=0.75)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(
        title
        or "Fig. 3b: the robot in stance, touchdown to take-off\n(thick: stance leg, thin: swing leg, dot: hip; above it the torso, if any)",
        fontsize=10,
    )
    return fig


@_styled
def motor_series(result, quantity: str = "torque", title=None, ax=None):
    """Fig. 4/5: motor (rotor-side) torques [N m] or mechanical powers [kW] in stance."""
    fig = None
    if ax is None:
        fig = _figure(figsize=(7, 3.8))
        ax = fig.subplots()
    stance = result.phase(0, 0)
    data = stance["u"] if quantity == "torque" else stance["power"] / 1e3
    what = "|u| {:.1f} N m" if quantity == "torque" else "|P| {:.1f} kW"
    t = stance["t"] - stance["t"][0]
    for i, (name, color) in enumerate(zip(motor_labels(result), MOTOR_COLORS)):
        peak = np.max(np.abs(data[:, i]))
        ax.plot(1e3 * t, data[:, i], color=color, lw=1.8, label=f"{name} (u{i + 1}), peak {what.format(peak)}")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time from touchdown [ms]")
    ax.set_ylabel("motor torque u [N m]" if quantity == "torque" else "motor power [kW]")
    ax.legend(fontsize=8)
    ax.set_title(title or "", fontsize=10)
    return fig if fig is not None else ax.figure


@_styled
def sync_error(results: dict, title=None):
    """abs(rho - l) [m] and abs(gamma - alpha) [rad] over the stance, log scale, for each case."""
    fig = _figure(figsize=(10, 3.8))
    axes = fig.subplots(1, 2, sharex=True)
    floor = 1e-17
    for k, (label, r) in enumerate(results.items()):
        style = dict(lw=1.4, color=f"C{k}", label=label)
        st = r.phase(0, 0)
        (rho, gamma), (l, alpha) = _polar(st["com"], st["stance_foot"]), _polar(st["slip_com"], st["stance_foot"])
        t = 1e3 * (st["t"] - st["t"][0])
        axes[0].semilogy(t, np.maximum(np.abs(rho - l), floor), **style)
        axes[1].semilogy(t, np.maximum(np.abs(gamma - alpha), floor), **style)
    axes[0].set_ylabel("|rho - l| [m]")
    axes[1].set_ylabel("|gamma - alpha| [rad]")
    for ax in axes:
        ax.set_xlabel("time from touchdown [ms]")
        ax.set_ylim(floor, 1e-6)
    axes[0].legend(fontsize=7)
    fig.suptitle(title or "Synchronization error, robot CoM vs SLIP (RK45, rtol = atol = 1e-9)", fontsize=10)
    fig.tight_layout()
    return fig
