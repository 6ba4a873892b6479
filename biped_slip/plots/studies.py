"""Figures of the studies: the SLIP's stability map, the series robot, the design studies."""

from __future__ import annotations

import numpy as np

from .step import motor_series
from .style import MOTOR_COLORS, NOT_CONVERGED_COLOR, _figure, _styled


@_styled
def stability_map(smap, ax=None, title=None):
    """A :class:`~biped_slip.template.gait.StabilityMap`: colour = largest non-energy abs(eigenvalue) (stable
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


@_styled
def series_torques(results: dict, title=None):
    """Motor torques [N m] of the series robot synchronized by the dynamic extension, one panel
    per stiffness (``results``: label -> a step's Result)."""
    fig = _figure(figsize=(11, 3.8))
    axes = fig.subplots(1, len(results), sharey=False, squeeze=False)[0]
    for ax, (label, r) in zip(axes, results.items()):
        motor_series(r, "torque", label, ax=ax)
    fig.suptitle(title or "Series springs synchronized (dynamic extension of the law): motor torques", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


@_styled
def series_stiffness(rows: list, motors=("hip", "stance knee", "swing knee"), title=None):
    """Peak motor torque, peak power and peak spring deflection against the series stiffness
    (log scale), the paper's 200 / 500 / 1000 and an ATRIAS-like 3000 N m/rad marked; ``motors``:
    the legend's names, in the order of the rows' per-motor values."""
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
        for i, (name, color) in enumerate(zip(motors, MOTOR_COLORS)):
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


_VARIANT_COLORS = {"parallel": "#1f77b4", "nospring": "#d62728", "series": "#2ca02c"}


def _motor_label(m: dict) -> str:
    parts = []
    if m.get("stall_torque") is not None:
        parts.append(f"stall {m['stall_torque']:g} N m")
    if m.get("no_load_speed") is not None:
        parts.append(f"no-load {m['no_load_speed']:g} rad/s")
    if m.get("peak_torque") is not None:
        parts.append(f"{m['peak_torque']:g} N m")
    if m.get("largest_power") is not None:
        parts.append(f"{m['largest_power'] / 1e3:g} kW")
    return "motor: " + ", ".join(parts)


@_styled
def gear_ratio_study(d: dict, title=None):
    """Peak motor torque and power against the gear ratio, per variant, the optimum marked; with a
    motor, a third panel: the share of the motor the stance needs, 1 (its bound) dashed, the
    ratios where it fits shaded."""
    motor = d.get("motor")
    fig = _figure(figsize=(15 if motor else 11, 3.9))
    axes = fig.subplots(1, 3 if motor else 2)
    ax_t, ax_p = axes[0], axes[1]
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
        if motor:
            share = np.array([np.nan if x is None else x for x in r["peak_utilization"]], float)
            fit = r.get("feasible_range_interpolated") or r.get("feasible_range")
            label = f"{name}: fits for Kg {fit[0]:.0f} to {fit[1]:.0f}" if fit else f"{name}: fits nowhere"
            axes[2].semilogx(kg, share, "o-", color=c, ms=3, lw=1.4, label=label)
            if fit:
                axes[2].axvspan(fit[0], fit[1], color=c, alpha=0.12)
    for ax in axes:
        ax.axvline(50, color="0.5", ls=":", lw=0.8)
        ax.set_xlabel("gear ratio Kg (dotted: ATRIAS's 50)")
    ax_t.set_ylabel("peak motor torque, largest motor [N m]")
    ax_p.set_ylabel("peak motor power, largest motor [kW]")
    ax_t.legend(fontsize=7)
    ax_p.legend(fontsize=7)
    if motor:
        ax = axes[2]
        ax.axhline(1.0, color="k", ls="--", lw=1)
        ax.set_ylabel("share of the motor needed (1: its bound)")
        ax.set_title(_motor_label(motor), fontsize=8)
        ax.legend(fontsize=7, loc="upper center")
    fig.suptitle(
        title
        or f"Gear ratio at {d['speed']:g} m/s, rotor inertia {d['rotor_inertia']:g} kg m^2: the joint "
        "torque falls as 1/Kg, the reflected inertia and the rotor speed grow with Kg",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig


@_styled
def speed_study(d: dict, title=None):
    """What running needs against speed (peak torque, power, share of the motor) and whether the
    motor runs it: filled markers where every step completed with the motor's bounds, open where
    the run fell."""
    fig = _figure(figsize=(15, 4.1))
    ax_t, ax_p, ax_u = fig.subplots(1, 3)
    v = np.array(d["speeds"])
    m = d["motor"]
    steps = d.get("steps")

    def values(r, key, scale=1.0):
        return np.array([np.nan if x is None else x * scale for x in r[key]], float)

    for name, r in d["variants"].items():
        c = _VARIANT_COLORS.get(name, "k")
        fast = r["fastest_feasible_speed"]
        label = f"{name} (Kg {d['gear_ratios'][name]:.0f}): runs {steps} steps up to {'none' if fast is None else f'{fast:g} m/s'}"
        done = np.array([n == steps for n in r["steps_completed"]])
        for ax, y in (
            (ax_t, values(r, "peak_torque")),
            (ax_p, values(r, "peak_power", 1e-3)),
            (ax_u, values(r, "peak_utilization")),
        ):
            ax.semilogy(v, y, "-", color=c, lw=1.4)
            ax.plot(v[done], y[done], "o", color=c, ms=6, label=label if ax is ax_u else None)
            ax.plot(v[~done], y[~done], "o", mfc="white", color=c, ms=6)
    if m.get("largest_power") is not None:
        ax_p.axhline(
            m["largest_power"] / 1e3,
            color="k",
            ls="--",
            lw=1,
            label=f"the motor's largest power, {m['largest_power'] / 1e3:g} kW",
        )
        ax_p.legend(fontsize=7)
    ax_u.axhline(1.0, color="k", ls="--", lw=1)
    from matplotlib.ticker import FuncFormatter

    plain = FuncFormatter(lambda y, _: f"{y:g}")
    for ax in (ax_t, ax_p, ax_u):
        ax.yaxis.set_major_formatter(plain)
        ax.yaxis.set_minor_formatter(plain)
        ax.tick_params(axis="y", which="minor", labelsize=6)
        ax.set_xlabel("forward speed [m/s]")
    ax_t.set_ylabel("needed: peak motor torque, largest motor [N m]")
    ax_p.set_ylabel("needed: peak motor power, largest motor [kW]")
    ax_u.set_ylabel("needed: share of the motor (1: its bound)")
    ax_u.set_title(_motor_label(m), fontsize=8)
    ax_u.legend(fontsize=7, title=f"filled: all {steps} steps run with the motor; open: it fell", title_fontsize=7)
    fig.suptitle(
        (title or "How fast can it run with these motors?")
        + " (touchdown angle per speed: the most self-stable SLIP gait's; log scales)",
        fontsize=10,
    )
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


def _motor_text(motor: dict | None) -> str:
    """The robustness figure's note of the motor its runs had (none: no limits)."""
    if not motor:
        return ""
    names = {"peak_torque": "peak {:g} N m", "stall_torque": "stall {:g} N m", "no_load_speed": "no-load {:g} rad/s"}
    names.update({"peak_power": "peak power {:g} W", "max_speed": "max speed {:g} rad/s"})
    parts = [names[k].format(v) for k, v in motor.items() if v is not None]
    return "\nunder a motor (rotor side, every joint): " + ", ".join(parts)


@_styled
def robustness_study(d: dict, title=None):
    """The largest blind and sighted step down and up each robot survived, in % of the leg length,
    against speed, with the anchors (ATRIAS, MABEL, Wu & Geyer) as dashed lines (the series a few
    hundredths of a m/s apart, so none hides another); a cross at 0 marks a speed with no gait."""
    from matplotlib import transforms

    fig = _figure(figsize=(9, 4.2))
    axes = fig.subplots(1, 2, sharey=True)
    styles = {("parallel", "blind"): ("C0", "o", "-"), ("parallel", "known"): ("C0", "s", ":")}
    styles.update({("nospring", "blind"): ("C3", "o", "-"), ("nospring", "known"): ("C3", "s", ":")})
    styles.update({("series", "blind"): ("C2", "o", "-"), ("series", "known"): ("C2", "s", ":")})
    rows = [r for r in d["largest"] if r["share_of_leg"] is not None]  # speeds with a gait
    top = max([100 * a["share"] for a in d["anchors"]] + [100 * r["share_of_leg"] for r in rows] + [1.0])
    offsets = dict(zip(styles, (-0.15, -0.09, -0.03, 0.03, 0.09, 0.15)))  # [m/s] apart: none hides another
    for ax, direction in zip(axes, ("down", "up")):
        for (variant, ground), (color, marker, ls) in styles.items():
            sel = sorted(
                (r for r in rows if r["variant"] == variant and r["ground"] == ground and r["direction"] == direction),
                key=lambda r: r["speed"],
            )
            if sel:
                label = f"{variant}, {'blind' if ground == 'blind' else 'ground known'}"
                ax.plot(
                    [r["speed"] + offsets[(variant, ground)] for r in sel],
                    [100 * r["share_of_leg"] for r in sel],
                    ls,
                    marker=marker,
                    color=color,
                    label=label,
                )
        no_gait = sorted({(r["variant"], r["speed"]) for r in d["largest"] if r["share_of_leg"] is None})
        for k, (variant, speed) in enumerate(no_gait):
            color = styles[(variant, "blind")][0]
            label = "no gait (the flat run fails)" if k == 0 else None
            ax.plot(
                [speed + offsets[(variant, "blind")]], [0], "x", ms=8, mew=2, color=color, label=label, clip_on=False
            )
        for a in d["anchors"]:
            ax.axhline(100 * a["share"], color="0.4", lw=0.9, ls="--")
            at_left = transforms.blended_transform_factory(ax.transAxes, ax.transData)  # x in the axes, y in %
            ax.text(
                0.01, 100 * a["share"], a["label"], fontsize=7, va="bottom", ha="left", color="0.3", transform=at_left
            )
        ax.set_xlabel("speed [m/s]")
        ax.set_title(f"step {direction}", fontsize=10)
        ax.set_ylim(0, 1.15 * top)
        ax.set_xlim(min(d["speeds"]) - 0.5, max(d["speeds"]) + 0.5)  # every speed, with a gait or not
    axes[0].set_ylabel("largest step survived [% of leg length l0]")
    for ax in axes:
        ax.axhline(100 * max(d["rungs"]), color="0.75", lw=6, alpha=0.4, zorder=0)  # the ladder's top
    if axes[1].get_legend_handles_labels()[0]:  # none where no speed has a gait
        axes[1].legend(loc="upper right", fontsize=8)  # above the step-up data, which stays under 30 %
    fig.suptitle(
        title
        or f"Robustness: the largest single step survived ({d['steps_after']} steps after it, back on the gait; "
        f"grey band: the ladder's top, {100 * max(d['rungs']):g} %)"
        + _motor_text(d.get("motor")),
        fontsize=10,
    )
    fig.tight_layout()
    return fig


#: [m] the random ground's amplitude at which the terrain issue asks for 100 steps for any seed.
MUST_SHOW_AMPLITUDE = 0.05


@_styled
def random_ground_study(d: dict, title=None):
    """Steps completed over the random ground against its amplitude, one marker per seed (a few
    per cent apart in amplitude so that none hides another), one panel per robot; the dashed line
    is the steps each run asked for (a marker on it: that seed's run completed), the star what the
    terrain issue asks: every seed's 100 steps at +-5 cm."""
    fig = _figure(figsize=(9, 4.2))
    rows = d["cases"]
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    axes = np.atleast_1d(fig.subplots(1, max(len(variants), 1), sharey=True))
    seeds = d["seeds"]
    spread = np.linspace(-0.06, 0.06, len(seeds)) if len(seeds) > 1 else np.zeros(1)
    for ax, variant in zip(axes, variants):
        for k, seed in enumerate(seeds):
            sel = sorted(
                (r for r in rows if r["variant"] == variant and r["seed"] == seed), key=lambda r: r["amplitude"]
            )
            x = [100 * r["amplitude"] * 10 ** spread[k] for r in sel]
            ax.plot(
                x, [r["steps_completed"] for r in sel], "o-", ms=4, lw=0.8, color=f"C{k % 10}", label=f"seed {seed}"
            )
        ax.axhline(d["steps"], color="0.4", lw=0.9, ls="--")
        ax.plot([100 * MUST_SHOW_AMPLITUDE], [d["steps"]], "*", ms=13, color="k", label="the issue's must-show")
        ax.set_xscale("log")
        ax.set_xticks([100 * a for a in d["amplitudes"]], [f"{100 * a:g}" for a in d["amplitudes"]])
        ax.minorticks_off()
        ax.set_xlabel("amplitude H [cm] (heights uniform in [-H, H])")
        best = next((r["largest"] for r in d["largest"] if r["variant"] == variant), 0.0)
        ax.set_title(f"{variant}: every seed survives to \u00b1{100 * best:g} cm", fontsize=10)
        ax.set_ylim(0, 1.12 * d["steps"])
    axes[0].set_ylabel(f"steps completed (of {d['steps']})")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", fontsize=8, ncol=len(labels))  # under the panels, on no data
    fig.suptitle(
        title
        or f"Random ground, blind, {d['speed']:g} m/s, {d['touchdown_angle']:g} rad: a new height every stride"
        + _motor_text(d.get("motor")),
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig
