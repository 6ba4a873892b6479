"""Figures of the study (the paper's Fig. 3-5, and the synchronization error).

Every function takes results (:class:`~biped_slip.sim.StepResult`) and returns a
matplotlib Figure; :func:`save` writes it. The same colour is used for the same motor in every
figure (:data:`MOTOR_COLORS`).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from .model import MOTOR_NAMES

#: One colour per motor (hip, stance knee, swing knee), the same in every figure.
MOTOR_COLORS = ("#1f77b4", "#d62728", "#2ca02c")
ROBOT_COLOR = "#222222"
SLIP_COLOR = "#ff7f0e"
#: Stability-map cells whose fixed-point search did not converge.
NOT_CONVERGED_COLOR = "#9467bd"


#: The figures' style, applied only while a figure is drawn (``matplotlib.rc_context``): no
#: function of this module changes matplotlib's global state.
STYLE = {"font.size": 10, "axes.grid": True, "grid.alpha": 0.3}


def _styled(fn):
    """Run a figure function inside :data:`STYLE` (rc_context restores the caller's settings)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        import matplotlib

        with matplotlib.rc_context(STYLE):
            return fn(*args, **kwargs)

    return wrapper


def _figure(**kwargs):
    """A Figure that belongs to no pyplot window and no backend (saved with :func:`save`, shown
    inline by Jupyter's figure formatter)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def save(fig, path) -> Path:
    """Write ``fig`` to ``path`` (PNG, 130 dpi)."""
    path = Path(path)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    return path


@_styled
def com_trajectories(result, title=None):
    """Fig. 3a: CoM of the robot (thick) and the SLIP (thin) over one step; leg angles dashed.

    Top: to scale, with the legs at touchdown and take-off; bottom: the CoM height magnified.
    """
    fig = _figure(figsize=(8, 6.2))
    ax, zoom = fig.subplots(2, 1, gridspec_kw={"height_ratios": [1.25, 1]})
    com = np.vstack([result.com, result.com_flight])
    n_st = result.t.size
    l0 = result.gait["slip"]["leg_length"]
    for a in (ax, zoom):
        a.plot(com[:, 0], com[:, 1], color=ROBOT_COLOR, lw=3.2, label="kneed robot CoM (thick)")
        a.plot(result.slip[:, 0], result.slip[:, 1], color=SLIP_COLOR, lw=1.1, label="SLIP CoM (thin)")
        a.plot(*result.com[0], "o", color=ROBOT_COLOR, ms=5, label="touchdown")
        a.plot(*result.com[n_st - 1], "s", color=ROBOT_COLOR, ms=5, label="take-off")
        if result.t_flight.size:
            a.plot(*result.com_flight[-1], "v", color=ROBOT_COLOR, ms=7, label="robot touchdown (swing foot)")
        a.plot(result.slip[-1, 0], result.slip[-1, 1], "v", color=SLIP_COLOR, ms=7, label="SLIP touchdown")
    for alpha, name in ((result.slip_state[0, 1], "touchdown"), (result.slip_state[-1, 1], "take-off")):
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
    lo, hi = float(np.min(com[:, 1])), float(np.max(np.r_[com[:, 1], result.slip[:, 1]]))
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
    idx = np.unique(np.linspace(0, result.t.size - 1, n_frames).round().astype(int))
    cmap = colormaps["viridis"]
    for k, i in enumerate(idx):
        p = biped.joint_positions(result.q[i, : biped.n])
        c = cmap(k / max(1, len(idx) - 1))
        ax.plot(*np.array([p["A"], p["B"], p["H"]]).T, "-", color=c, lw=2.4)
        ax.plot(*np.array([p["H"], p["C"], p["D"]]).T, "-", color=c, lw=1.2, alpha=0.7)
        ax.plot(*p["H"], "o", color=c, ms=6)
    ax.plot(result.com[:, 0], result.com[:, 1], ":", color="k", lw=1.2, label="CoM path")
    sm = ScalarMappable(cmap=cmap, norm=Normalize(1e3 * result.t[0], 1e3 * result.t[-1]))
    fig.colorbar(sm, ax=ax, label="time from touchdown [ms]", shrink=0.75)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(
        title or "Fig. 3b: the robot in stance, touchdown to take-off\n(thick: stance leg, thin: swing leg, dot: hip)",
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
    data = result.u if quantity == "torque" else result.motor_power / 1e3
    what = "|u| {:.1f} N m" if quantity == "torque" else "|P| {:.1f} kW"
    for i, (name, color) in enumerate(zip(MOTOR_NAMES, MOTOR_COLORS)):
        peak = np.max(np.abs(data[:, i]))
        ax.plot(1e3 * result.t, data[:, i], color=color, lw=1.8, label=f"{name} (u{i + 1}), peak {what.format(peak)}")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time from touchdown [ms]")
    ax.set_ylabel("motor torque u [N m]" if quantity == "torque" else "motor power [kW]")
    ax.legend(fontsize=8)
    ax.set_title(title or "", fontsize=10)
    return fig if fig is not None else ax.figure


@_styled
def sync_error(results: dict, title=None):
    """|rho - l| [m] and |gamma - alpha| [rad] over the stance, log scale, for each case."""
    fig = _figure(figsize=(10, 3.8))
    axes = fig.subplots(1, 2, sharex=True)
    floor = 1e-17
    for k, (label, r) in enumerate(results.items()):
        style = dict(lw=1.4, color=f"C{k}", label=label)
        axes[0].semilogy(1e3 * r.t, np.maximum(np.abs(r.rho - r.slip_state[:, 0]), floor), **style)
        axes[1].semilogy(1e3 * r.t, np.maximum(np.abs(r.gamma - r.slip_state[:, 1]), floor), **style)
    axes[0].set_ylabel("|rho - l| [m]")
    axes[1].set_ylabel("|gamma - alpha| [rad]")
    for ax in axes:
        ax.set_xlabel("time from touchdown [ms]")
        ax.set_ylim(floor, 1e-6)
    axes[0].legend(fontsize=7)
    fig.suptitle(title or "Synchronization error, robot CoM vs SLIP (RK45, rtol = atol = 1e-9)", fontsize=10)
    fig.tight_layout()
    return fig


@_styled
def stability_map(smap, ax=None, title=None):
    """A :class:`~biped_slip.gait.StabilityMap`: colour = largest non-energy |eigenvalue| (stable
    below 1, black contour at 1), light grey = no periodic gait, violet = a gait seems to exist but
    its search did not converge. Returns the Figure."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap, TwoSlopeNorm
    from matplotlib.patches import Patch

    fig = None
    if ax is None:
        fig = _figure(figsize=(7, 5), dpi=120)
        ax = fig.subplots()
    scale = 1e-3 if smap.axis == "stiffness" else 1.0
    x, y = smap.touchdown_angles, smap.values * scale
    no_gait = np.ma.masked_where(smap.status != 0, np.ones(smap.status.shape))
    failed = np.ma.masked_where(~smap.not_converged, np.ones(smap.status.shape))
    ax.pcolormesh(x, y, no_gait, cmap=ListedColormap(["0.85"]), shading="nearest")
    ax.pcolormesh(x, y, failed, cmap=ListedColormap([NOT_CONVERGED_COLOR]), shading="nearest")
    data = np.ma.masked_where(~smap.exists, smap.max_abs_eigenvalue)
    norm = TwoSlopeNorm(vmin=0.0, vcenter=1.0, vmax=3.0)  # |lambda| > 3 saturates
    im = ax.pcolormesh(x, y, data, cmap=colormaps["RdYlGn_r"], norm=norm, shading="nearest")
    if np.any(smap.exists) and x.size > 1 and y.size > 1:
        ax.contour(x, y, np.where(smap.exists, smap.max_abs_eigenvalue, 10.0), levels=[1.0], colors="k", linewidths=1.2)
    cb = ax.figure.colorbar(im, ax=ax, extend="max")
    cb.set_label("largest |eigenvalue| of the step map (energy mode removed)")
    ax.set_xlabel("touchdown angle alpha_td [rad]")
    ax.set_ylabel("forward speed [m/s]" if smap.axis == "speed" else "leg stiffness k [kN/m]")
    counts = smap.counts()
    handles = [
        Patch(color="0.85", label=f"no periodic gait ({counts['no_gait']})"),
        Patch(color=NOT_CONVERGED_COLOR, label=f"search not converged ({counts['not_converged']})"),
    ]
    ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.9)
    at = f" at {smap.speed:g} m/s" if smap.axis == "stiffness" else ""
    ax.set_title(title or f"SLIP self-stability{at} ({smap.policy} touchdown angle); black: |lambda| = 1", fontsize=9)
    if fig is not None:
        fig.tight_layout()
    return fig if fig is not None else ax.figure


# ---------------------------------------------------------------------------- runs
def _phase_shading(ax, t, phase):
    """Shade the flight intervals (phase 1) of a run's time axis [s]."""
    edges = np.flatnonzero(np.diff(np.r_[0, phase.astype(int), 0]))
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(t[a], t[min(b, t.size - 1)], color="0.9", lw=0)


def _run_conditions(summary: dict) -> str:
    """ ", model error -5 %, apex +10 mm": what set the run apart from the periodic gait, for titles."""
    out = ""
    if summary.get("model_error"):
        out += f", model error {100 * summary['model_error']:+g} %"
    if summary.get("perturb_apex"):
        out += f", apex {1e3 * summary['perturb_apex']:+g} mm"
    return out


@_styled
def run_com(summary: dict, arrays: dict, title=None):
    """The CoM of the robot (thick) and the SLIP (thin) over a whole run, the stance feet marked."""
    fig = _figure(figsize=(10, 3.6))
    ax = fig.subplots()
    com, slip = arrays["com"], arrays["slip_com"]
    ax.plot(com[:, 0], com[:, 1], color=ROBOT_COLOR, lw=3.0, label="robot CoM (thick)")
    ax.plot(slip[:, 0], slip[:, 1], color=SLIP_COLOR, lw=1.1, label="SLIP CoM (thin)")
    feet = arrays["stance_foot"][arrays["phase"] == 0]
    ax.plot(np.unique(feet[:, 0]), np.zeros(np.unique(feet[:, 0]).size), "^", color="k", ms=5, label="stance feet")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_ylim(-0.05, max(1.0, float(np.max(com[:, 1])) + 0.25))
    ax.set_xlabel("x [m] (from the first stance foot)")
    ax.set_ylabel("CoM height y [m]")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    n = summary["steps_completed"]
    ax.set_title(
        title
        or f"Running: {n} steps at {summary['gait']['speed']:g} m/s, {summary['variant']}{_run_conditions(summary)} "
        f"(end: {summary['end']})",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


@_styled
def run_torques(summary: dict, arrays: dict, title=None):
    """Motor torques [N m] over a run, flight phases shaded."""
    fig = _figure(figsize=(10, 3.8))
    ax = fig.subplots()
    t, u = arrays["t"], arrays["u"]
    _phase_shading(ax, t, arrays["phase"])
    for i, (name, color) in enumerate(zip(MOTOR_NAMES, MOTOR_COLORS)):
        ax.plot(t, u[:, i], color=color, lw=1.2, label=f"{name} (u{i + 1}), peak |u| {np.max(np.abs(u[:, i])):.1f} N m")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time [s] (grey: flight)")
    ax.set_ylabel("motor torque u [N m]")
    ax.legend(fontsize=8, loc="upper right", ncol=3)
    ax.set_title(
        title
        or "Motor torques over the run (names and senses follow the current stance leg: "
        "at each touchdown the knees swap and the hip's sense q3 - q1 flips)",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


@_styled
def run_stride(summary: dict, arrays: dict, biped, step: int = 1, n_frames: int = 14, title=None):
    """Stick diagram of one full stride (stance then flight) of step ``step``."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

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
        ax.plot(*p["H"], "o", color=c, ms=5)
    ax.plot(arrays["com"][sel, 0], arrays["com"][sel, 1], ":", color="k", lw=1.2, label="CoM path")
    sm = ScalarMappable(cmap=cmap, norm=Normalize(0.0, 1e3 * (t1 - t0)))
    fig.colorbar(sm, ax=ax, label="time from touchdown [ms]", shrink=0.8)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(
        title or f"One stride (step {step}): stance solid, flight dashed; thick: the leg that was in stance", fontsize=9
    )
    return fig


@_styled
def run_steps(summary: dict, title=None):
    """Per step: H_G [kg m^2/s], the synchronization error (log) and the apex height [m]."""
    fig = _figure(figsize=(11, 3.6))
    axes = fig.subplots(1, 3)
    steps = summary["steps"]
    k = [s["index"] for s in steps]

    def around(ax, values, centre, half):  # a readable range: at least +-half around the centre
        lo, hi = min(min(values), centre), max(max(values), centre)
        pad = max(half, 0.1 * (hi - lo))
        ax.set_ylim(lo - pad, hi + pad)
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")

    H = [s["angular_momentum_about_com"] for s in steps]
    axes[0].plot(k, H, "o-", color=ROBOT_COLOR)
    around(axes[0], H, summary["angular_momentum_about_com"], 0.05 * abs(summary["angular_momentum_about_com"]) + 0.1)
    axes[0].set_ylabel("H_G at touchdown [kg m^2/s]")
    axes[0].set_title("angular momentum about the CoM", fontsize=9)
    err = [max(s["sync_error"], 1e-16) for s in steps]
    axes[1].semilogy(k, err, "o-", color="C3")
    axes[1].set_ylim(min(1e-13, min(err) / 3), max(1e-2, max(err) * 3))
    axes[1].set_ylabel("max |rho - l| [m], |gamma - alpha| [rad]")
    axes[1].set_title("synchronization error in stance", fontsize=9)
    apex = [s["apex_height"] for s in steps]
    axes[2].plot(k, apex, "o-", color=SLIP_COLOR, label="robot's apex")
    axes[2].axhline(summary["gait"]["slip_apex_height"], color="k", lw=0.8, ls="--", label="periodic gait's apex")
    around(axes[2], apex, summary["gait"]["slip_apex_height"], 0.002)
    axes[2].set_ylabel("apex height [m]")
    axes[2].set_title("apex height after each stance", fontsize=9)
    axes[2].legend(fontsize=7, loc="lower right")
    for ax in axes:
        ax.set_xlabel("step")
    fig.suptitle(
        title or f"Step by step ({summary['variant']}, {summary['gait']['speed']:g} m/s{_run_conditions(summary)})",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


# ---------------------------------------------------------------------------- series springs
@_styled
def series_torques(results: dict, title=None):
    """Motor torques [N m] of the series robot synchronized by the dynamic extension, one panel
    per stiffness (``results``: label -> StepResult)."""
    fig = _figure(figsize=(11, 3.8))
    axes = fig.subplots(1, len(results), sharey=False, squeeze=False)[0]
    for ax, (label, r) in zip(axes, results.items()):
        motor_series(r, "torque", label, ax=ax)
    fig.suptitle(title or "Series springs synchronized (dynamic extension of the law): motor torques", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


@_styled
def series_stiffness(rows: list, title=None):
    """Peak motor torque, peak power and peak spring deflection against the series stiffness
    (log scale), the paper's 200 / 500 / 1000 and an ATRIAS-like 3000 N m/rad marked."""
    fig = _figure(figsize=(12, 3.9))
    axes = fig.subplots(1, 3)
    k = np.array([r["stiffness"] for r in rows])
    series = (
        ("peak_torque", 1.0, "peak motor torque [N m]"),
        ("peak_power", 1e-3, "peak motor power [kW]"),
        ("spring_deflection_peak", 1.0, "peak spring deflection [rad]"),
    )
    for ax, (key, scale, label) in zip(axes, series):
        values = np.array([r[key] for r in rows]) * scale
        for i, (name, color) in enumerate(zip(MOTOR_NAMES, MOTOR_COLORS)):
            ax.loglog(k, values[:, i], "o-", color=color, lw=1.4, ms=4, label=name)
        for mark in (200.0, 500.0, 1000.0, 3000.0):  # the paper's three, and an ATRIAS-like one (dashed)
            ax.axvline(mark, color="0.5", lw=0.8, ls=":" if mark < 3000 else "--")
        ax.set_xlabel("series stiffness K [N m/rad]")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=8)
    fig.suptitle(
        title
        or "Series springs (dynamic extension), the same K on the three springs: what soft springs "
        "cost the motors\n(dotted: the paper's 200, 500, 1000 N m/rad; dashed: an ATRIAS-like 3000)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    return fig


# ---------------------------------------------------------------------------- design studies
_VARIANT_COLORS = {"parallel": "#1f77b4", "nospring": "#d62728", "series": "#2ca02c"}


@_styled
def gear_ratio_study(d: dict, title=None):
    """Peak motor torque and power against the gear ratio, per variant, the optimum marked."""
    fig = _figure(figsize=(11, 3.9))
    ax_t, ax_p = fig.subplots(1, 2)
    kg = np.array(d["gear_ratios"])
    for v, r in d["variants"].items():
        c = _VARIANT_COLORS.get(v, "k")
        name = {"series": "series (dynamic extension, 3000 N m/rad)"}.get(v, v)
        t = np.array(r["peak_torque"], float)
        ax_t.loglog(
            kg,
            t,
            "o-",
            color=c,
            ms=3,
            lw=1.4,
            label=f"{name}: optimum Kg {r['optimal_gear_ratio']:.0f}, {r['optimal_peak_torque']:.1f} N m",
        )
        ax_p.loglog(kg, np.array(r["peak_power"], float) / 1e3, "o-", color=c, ms=3, lw=1.4, label=name)
        ax_t.plot(r["optimal_gear_ratio"], r["optimal_peak_torque"], "*", color=c, ms=12)
    ax_t.axvline(50, color="0.5", ls="--", lw=0.8)
    ax_p.axvline(50, color="0.5", ls="--", lw=0.8)
    ax_t.set_xlabel("gear ratio Kg (dashed: ATRIAS's 50)")
    ax_p.set_xlabel("gear ratio Kg (dashed: ATRIAS's 50)")
    ax_t.set_ylabel("peak motor torque, largest motor [N m]")
    ax_p.set_ylabel("peak motor power, largest motor [kW]")
    ax_t.legend(fontsize=7)
    ax_p.legend(fontsize=7)
    fig.suptitle(
        title
        or f"Gear ratio at {d['speed']:g} m/s, rotor inertia {d['rotor_inertia']:g} kg m^2: the joint "
        "torque falls as 1/Kg, the reflected inertia grows as Kg^2",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig


@_styled
def speed_study(d: dict, title=None):
    """Required peak torque and power against speed beside the motor's limits."""
    fig = _figure(figsize=(11, 3.9))
    ax_t, ax_p = fig.subplots(1, 2)
    v = np.array(d["speeds"])
    for name, r in d["variants"].items():
        c = _VARIANT_COLORS.get(name, "k")
        t = np.array([np.nan if x is None else x for x in r["peak_torque"]], float)
        p = np.array([np.nan if x is None else x for x in r["peak_power"]], float)
        fast = r["fastest_feasible_speed"]
        label = (
            f"{name} (Kg {d['gear_ratios'][name]:.0f}): fastest feasible {'none' if fast is None else f'{fast:g} m/s'}"
        )
        ax_t.plot(v, t, "o-", color=c, label=label)
        ax_p.plot(v, p / 1e3, "o-", color=c, label=label)
    m = d["motor"]
    ax_p.axhline(
        m["peak_power"] / 1e3, color="k", ls="--", lw=1, label=f"motor: {m['peak_power'] / 1e3:g} kW, {m['mass']:g} kg"
    )
    if np.isfinite(m["peak_torque"]):
        ax_t.axhline(m["peak_torque"], color="k", ls="--", lw=1, label=f"motor: {m['peak_torque']:g} N m")
    ax_t.set_xlabel("forward speed [m/s] (touchdown angle: the most stable SLIP gait's)")
    ax_p.set_xlabel("forward speed [m/s]")
    ax_t.set_ylabel("peak motor torque, largest motor [N m]")
    ax_p.set_ylabel("peak motor power, largest motor [kW]")
    ax_t.legend(fontsize=7)
    ax_p.legend(fontsize=7)
    fig.suptitle(title or "How fast can it run with these motors?", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig


@_styled
def paper_posture_study(d: dict, title=None):
    """Contours of the no-spring robot's peak torque with and without rotor inertia over the swing
    leg's touchdown posture, the paper's 74 and 27 N m drawn thick, the best posture marked."""
    fig = _figure(figsize=(7.5, 5.2))
    ax = fig.subplots()
    q3, q4 = np.array(d["q3"]), np.array(d["q4"])
    a = np.array(d["peak_with_rotor"], float).T
    b = np.array(d["peak_without_rotor"], float).T
    ca = ax.contour(q3, q4, a, levels=12, colors="#d62728", linewidths=0.7)
    cb = ax.contour(q3, q4, b, levels=12, colors="#1f77b4", linewidths=0.7, linestyles="--")
    ax.clabel(ca, fontsize=6, fmt="%.0f")
    ax.clabel(cb, fontsize=6, fmt="%.0f")
    ax.contour(q3, q4, a, levels=[d["targets"][0]], colors="#d62728", linewidths=2.5)
    ax.contour(q3, q4, b, levels=[d["targets"][1]], colors="#1f77b4", linewidths=2.5)
    best = d["best_posture"]
    ax.plot(best[2], best[3], "k*", ms=14, label=f"best: peaks {d['best_peaks'][0]:.1f} / {d['best_peaks'][1]:.1f} N m")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color="#d62728", lw=2.5, label=f"with rotor inertia (thick: {d['targets'][0]:g} N m)"),
        Line2D([], [], color="#1f77b4", lw=2.5, ls="--", label=f"without (thick: {d['targets'][1]:g} N m)"),
        ax.get_legend_handles_labels()[0][0],
    ]
    ax.legend(handles=handles, fontsize=7, loc="lower left")
    ax.set_xlabel("swing thigh q3 at touchdown [rad] (q1, q2 put the CoM at the SLIP's touchdown point)")
    ax.set_ylabel("swing knee q4 at touchdown [rad]")
    ax.xaxis.label.set_fontsize(8)
    ax.set_title(
        title or "Which touchdown posture gives the paper's peaks? No springs, peak motor torque [N m]", fontsize=9
    )
    fig.tight_layout()
    return fig


@_styled
def springs_study(results: list, title=None):
    """The paper's stiffnesses against the optimized ones: peak torque and positive work."""
    fig = _figure(figsize=(10, 3.8))
    axes = fig.subplots(1, 2)
    for ax, key, unit in (
        (axes[0], "peak_torque", "peak motor torque, largest motor [N m]"),
        (axes[1], "positive_work", "positive motor work per step [J]"),
    ):
        labels = ["paper 200/1000/500"] + [
            f"min {r['objective'].replace('_', ' ')}\n" + "/".join(f"{k:.0f}" for k in r["optimal_stiffness"])
            for r in results
        ]
        values = [results[0]["paper"][key]] + [r["optimum"][key] for r in results]
        ax.bar(range(len(values)), values, color=["0.6"] + [MOTOR_COLORS[i % 3] for i in range(len(results))])
        ax.set_xticks(range(len(values)), labels, fontsize=7)
        ax.set_ylabel(unit)
        for i, val in enumerate(values):
            ax.text(i, val, f"{val:.0f}", ha="center", va="bottom", fontsize=8)
    fig.suptitle(
        title
        or "Parallel springs at 10 m/s: hip / stance knee / swing knee stiffness [N m/rad] chosen for "
        "the peak torque or for the work",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    return fig
