"""Matplotlib figures of plumesim: the plume over the operational area, and a mission's figures.

A mission's figures are the seed paper's (section IV): the trajectory over the plume with the
detection dots, the LCDP-S points, the declared and the true source (Figs. 5, 8, 10); the
estimated centreline direction over time (Figs. 6, 9, 11); the heading over time (Fig. 7).
And the Monte Carlo summaries: success rates with their 95 % intervals, the distributions of
localisation error and time to declaration, and a parameter sweep as a curve.

Figures are written to a temporary file in the target folder and renamed into place, so a
reader never sees half a file. Axes are world metres (x along the plume development, y to the
left, z up); angles on plots are in degrees.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # figures are files; no display is needed or assumed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from plumesim.atomic import atomic_path
from plumesim.evaluation.batch_spec import hashable  # noqa: E402
from plumesim.geometry import area_corners  # noqa: E402
from plumesim.mission.log import BEHAVIOUR_COLOURS  # noqa: E402
from plumesim.mission.registry import scenario_order  # noqa: E402

__all__ = [
    "OPERATIONAL_AREA",
    "save_figure",
    "plot_plume_plan",
    "plot_plume_side",
    "plume_figure",
    "trajectory_figure",
    "cl_dir_figure",
    "heading_figure",
    "mission_figures",
    "success_rate_figure",
    "distributions_figure",
    "sweep_figure",
    "geometry_draws_figure",
]

OPERATIONAL_AREA = ((0.0, 500.0), (-250.0, 250.0))
"""The paper's operational area [Xmin, Xmax] x [Ymin, Ymax] (m), section IV."""


def _outline(ax, area, **kwargs):
    corners = area_corners(area)
    ax.add_patch(Polygon(corners, closed=True, fill=False, ec="k", lw=1.0, ls="--", **kwargs))
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))


def save_figure(fig, path) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix) through a temporary file and a rename."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=fig.dpi)
    return Path(path)


def _save_and_close(fig, path) -> Path:
    """:func:`save_figure`, then free the figure whatever happened."""
    try:
        return save_figure(fig, path)
    finally:
        plt.close(fig)


def _particle_histogram(ax, a, b, range_ab, cell_m, mass_g, depth_m):
    """Column mass per unit area (g/m^2) of the particles on a ``cell_m`` grid, log colour scale."""
    bins = [max(1, int(round((hi - lo) / cell_m))) for lo, hi in range_ab]
    counts, ea, eb = np.histogram2d(a, b, bins=bins, range=range_ab)
    density = counts.T * (mass_g / (cell_m * cell_m * depth_m))
    density[density <= 0] = np.nan
    finite = density[np.isfinite(density)]
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size else None
    return ax.pcolormesh(ea, eb, density, cmap="viridis", norm=norm, shading="flat")


def plot_plume_plan(ax, plume, *, area=OPERATIONAL_AREA, depth_band_m=None, cell_m=5.0, flow_arrows=True):
    """Plan view (x, y) of the plume over the operational area, with the source and the current.

    Colour: tracer mass per volume (g/m^3) averaged over the depth band ``(z_low, z_high)``
    (default: the whole water column of the plume's domain), on ``cell_m`` square cells. ``area``:
    ranges ``((x0, x1), (y0, y1))`` or the polygon's corners (:func:`area_corners`).
    """
    cfg = plume.config
    pos = plume.positions
    zlo, zhi = depth_band_m if depth_band_m is not None else cfg.domain[2]
    sel = pos[(pos[:, 2] >= zlo) & (pos[:, 2] <= zhi)]
    corners = area_corners(area)
    (x0, y0), (x1, y1) = corners.min(axis=0), corners.max(axis=0)
    pad = 0.05 * (x1 - x0)
    view = ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad))
    mesh = None
    if len(sel):
        mesh = _particle_histogram(ax, sel[:, 0], sel[:, 1], view, cell_m, cfg.particle_mass_g, zhi - zlo)
    if flow_arrows:
        gx, gy = np.meshgrid(np.linspace(x0, x1, 11), np.linspace(y0, y1, 11))
        zmid = 0.5 * (zlo + zhi)
        pts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, zmid)], axis=1)
        vel = plume.flow.sample(pts)
        ax.quiver(gx.ravel(), gy.ravel(), vel[:, 0], vel[:, 1], color="0.45", width=0.002, scale=12, scale_units="width")
    _outline(ax, corners, label="operational area")
    ax.plot(
        *cfg.source[:2],
        marker="*",
        ms=14,
        mfc="red",
        mec="k",
        ls="none",
        label=f"source ({cfg.source[0]:.0f}, {cfg.source[1]:.0f})",
    )
    ax.set_xlim(view[0])
    ax.set_ylim(view[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper right", fontsize=8)
    return mesh


def plot_plume_side(ax, plume, *, area=OPERATIONAL_AREA, cell_m=2.0):
    """Side view (x, z) of the plume: tracer mass per volume averaged over the operational area's width
    (the y extent of its bounding box)."""
    cfg = plume.config
    pos = plume.positions
    corners = area_corners(area)
    (x0, y0), (x1, y1) = corners.min(axis=0), corners.max(axis=0)
    zlo, zhi = cfg.domain[2]
    mesh = None
    if len(pos):
        counts_range = ((x0, x1), (zlo, zhi))
        mesh = _particle_histogram(ax, pos[:, 0], pos[:, 2], counts_range, cell_m, cfg.particle_mass_g, y1 - y0)
    ax.plot(cfg.source[0], cfg.source[2], marker="*", ms=12, mfc="red", mec="k", ls="none")
    ax.axhline(zhi, color="tab:blue", lw=0.8)
    ax.axhline(zlo, color="saddlebrown", lw=0.8)
    ax.set_xlim(x0, x1)
    ax.set_ylim(zlo - 1, zhi + 1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    return mesh


def plume_figure(plume, path, *, title: str = "", depth_band_m=None, area=OPERATIONAL_AREA):
    """Write the plume figure (plan view over the operational area and side view) to ``path``; returns the path."""
    fig, (ax_plan, ax_side) = plt.subplots(
        2, 1, figsize=(8.5, 10.5), gridspec_kw={"height_ratios": [4.2, 1.3]}, layout="constrained"
    )
    mesh = plot_plume_plan(ax_plan, plume, depth_band_m=depth_band_m, area=area)
    band = depth_band_m if depth_band_m is not None else plume.config.domain[2]
    if mesh is not None:
        fig.colorbar(mesh, ax=ax_plan, shrink=0.8, label=f"tracer (g/m$^3$), mean over z in [{band[0]:g}, {band[1]:g}] m")
    side = plot_plume_side(ax_side, plume, area=area)
    if side is not None:
        fig.colorbar(side, ax=ax_side, label="tracer (g/m$^3$), mean over y")
    ax_plan.set_title(title or f"Lagrangian plume at t = {plume.time:.0f} s, {plume.n_particles} particles")
    return _save_and_close(fig, path)


def _behaviour_segments(ax, xy, behaviours, lw=1.2):
    """The trajectory as line segments coloured by the behaviour active on each."""
    start = 0
    drawn = set()
    for i in range(1, len(behaviours) + 1):
        if i == len(behaviours) or behaviours[i] != behaviours[start]:
            name = str(behaviours[start])
            seg = xy[start : min(i + 1, len(xy))]
            label = name.replace("_", "-") if name not in drawn else None
            drawn.add(name)
            ax.plot(seg[:, 0], seg[:, 1], color=BEHAVIOUR_COLOURS.get(name, "k"), lw=lw, label=label)
            start = i


def trajectory_figure(arrays, planner_log, summary, path, *, plume=None, title="", zoom=False, area=OPERATIONAL_AREA):
    """Figs. 5, 8, 10: the trajectory over the plume, detections, LCDP-S, declared and true source.

    ``arrays`` and ``planner_log`` are a mission recorder's ``arrays()`` and ``planner_log.to_dict()``;
    ``plume`` (optional) is drawn as a plan view under the trajectory; ``zoom`` frames the
    trajectory's end around the source instead of the whole area; ``area`` is outlined (ranges or corners).
    """
    fig, ax = plt.subplots(figsize=(8.5, 8.0), layout="constrained")
    if plume is not None:
        mesh = plot_plume_plan(ax, plume, flow_arrows=False, cell_m=2.0 if zoom else 5.0, area=area)
        if mesh is not None:
            fig.colorbar(mesh, ax=ax, shrink=0.75, label="tracer (g/m$^3$), depth mean")
    xy = np.asarray(arrays["position_xy"])
    if len(xy):
        _behaviour_segments(ax, xy, arrays["behaviour"])
        hits = np.asarray(arrays["detect_left"]) | np.asarray(arrays["detect_right"])
        ax.plot(xy[hits, 0], xy[hits, 1], ".", ms=2.0, color="k", alpha=0.5, label="detection (either sensor)")
    lcdp_s = np.array([p["position_xy"] for p in planner_log.get("lcdp_s", [])]).reshape(-1, 2)
    if len(lcdp_s):
        ax.plot(lcdp_s[:, 0], lcdp_s[:, 1], "o", ms=5, mfc="red", mec="darkred", ls="none", label="LCDP-S")
    forgets = np.array([p["position_xy"] for p in planner_log.get("forgets", [])]).reshape(-1, 2)
    if len(forgets):
        ax.plot(forgets[:, 0], forgets[:, 1], "P", ms=9, mfc="white", mec="k", ls="none", label="plume forgotten: re-mapped")
    true = summary["source_true"]
    ax.plot(*true, marker="*", ms=16, mfc="gold", mec="k", ls="none", label=f"true source ({true[0]:.0f}, {true[1]:.0f})")
    if summary.get("source_estimate") is not None:
        est = summary["source_estimate"]
        ax.plot(
            *est,
            marker="X",
            ms=11,
            mfc="red",
            mec="k",
            ls="none",
            label=f"declared ({est[0]:.1f}, {est[1]:.1f}), error {summary['error_m']:.1f} m",
        )
    if zoom and len(xy):
        centre = np.asarray(true, dtype=float)
        ax.set_xlim(centre[0] - 40, centre[0] + 80)
        ax.set_ylim(centre[1] - 60, centre[1] + 60)
    elif plume is None:
        (x0, x1), (y0, y1) = _outline(ax, area)
        ax.set_xlim(x0 - 25, x1 + 25)
        ax.set_ylim(y0 - 25, y1 + 25)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)
    ax.set_title(title)
    return _save_and_close(fig, path)


def cl_dir_figure(planner_log, summary, path, *, title=""):
    """Figs. 6, 9, 11: the estimated centreline angle atan2(k, 1) (deg; CL_dir = it + 180 deg) over time."""
    fig, ax = plt.subplots(figsize=(8.0, 3.6), layout="constrained")
    est = planner_log.get("cl_estimates", [])
    if est:
        t = np.array([e["time_s"] for e in est])
        # A vertical fit has no slope: its angle is CL_dir - 180 deg, wrapped.
        a = np.array([e["cl_angle_deg"] if e["cl_angle_deg"] is not None else (e["cl_dir_deg"] % 360.0) - 180.0 for e in est])
        t_end = summary.get("sim_time_s") or t[-1]
        ax.step(np.append(t, t_end), np.append(a, a[-1]), where="post", color="tab:green")
        ax.plot(t, a, "o", ms=3, color="tab:green")
        for k, forget in enumerate(planner_log.get("forgets", [])):
            ax.axvline(forget["time_s"], color="k", ls="--", lw=0.9, label="plume forgotten: re-mapped" if k == 0 else None)
        if planner_log.get("forgets"):
            ax.legend(loc="best", fontsize=7)
        ax.set_title(title or f"estimated centreline direction: {a[0]:.2f} deg by mapping, {a[-1]:.2f} deg at the end")
    else:
        ax.set_title(title or "no centreline estimate")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("atan2(k, 1) (deg)")
    return _save_and_close(fig, path)


def heading_figure(arrays, path, *, title=""):
    """Fig. 7: the vehicle's heading over time (deg, counter-clockwise from +x, in [0, 360): up-flow is 180)."""
    fig, ax = plt.subplots(figsize=(8.0, 3.6), layout="constrained")
    t = np.asarray(arrays["time_s"])
    heading = np.degrees(np.asarray(arrays["heading_rad"])) % 360.0
    ax.plot(t, heading, lw=0.8, color="tab:blue")
    ax.set_ylim(0, 360)
    ax.set_yticks(range(0, 361, 45))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("heading (deg)")
    ax.set_title(title or "heading")
    return _save_and_close(fig, path)


def mission_figures(recorder, out_dir, *, plume=None, prefix="", area=OPERATIONAL_AREA) -> list[Path]:
    """All of a mission's figures (see the module docstring) into ``out_dir``; returns their paths.
    ``area``: the operational area, ranges or the polygon's corners (``Scenario.area.vertices``)."""
    out_dir = Path(out_dir)
    arrays, log, summary = recorder.arrays(), recorder.planner_log.to_dict(), recorder.summary()
    name = f"{summary['task']} / {summary['strategy']} / seed {summary['seed']}"
    result = "declared" if summary["declared"] else "not declared"
    if summary["declared"]:
        result += f" at {summary['t_declared_s']:.0f} s, error {summary['error_m']:.1f} m"
    return [
        trajectory_figure(
            arrays, log, summary, out_dir / f"{prefix}trajectory.png", plume=plume, title=f"{name}: {result}", area=area
        ),
        trajectory_figure(
            arrays,
            log,
            summary,
            out_dir / f"{prefix}trajectory_source.png",
            plume=plume,
            title=f"{name}: near the source",
            zoom=True,
            area=area,
        ),
        cl_dir_figure(log, summary, out_dir / f"{prefix}cl_dir.png"),
        heading_figure(arrays, out_dir / f"{prefix}heading.png", title=f"{name}: heading"),
    ]


def geometry_draws_figure(scenario, seeds, path, *, title: str = ""):
    """A random task's geometries for ``seeds``: each source (star), start (dot) and the current's direction at
    the source (arrow, its length the speed), over the area; returns the path."""
    fig, ax = plt.subplots(figsize=(7.5, 7.0), layout="constrained")
    (x0, x1), (y0, y1) = _outline(ax, scenario.area.vertices, label="operational area")
    for k, seed in enumerate(seeds):
        d = scenario.for_seed(seed)
        (sx, sy), (px, py), (u, v) = d.source_xy, d.start_xy, d.mean_current_xy
        ax.plot([sx, px], [sy, py], color="0.75", lw=0.6, zorder=1)
        ax.arrow(
            sx,
            sy,
            60.0 * u,
            60.0 * v,
            width=1.2,
            head_width=7.0,
            color="tab:blue",
            alpha=0.7,
            zorder=2,
            label="current (60 s of it)" if k == 0 else None,
        )
        ax.plot(sx, sy, "*", ms=9, mfc="gold", mec="k", mew=0.5, zorder=3, label="source" if k == 0 else None)
        ax.plot(px, py, "o", ms=4, mfc="tab:red", mec="none", zorder=3, label="start" if k == 0 else None)
    ax.set_xlim(x0 - 30, x1 + 30)
    ax.set_ylim(y0 - 30, y1 + 30)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_title(title or f"{scenario.name}: {len(seeds)} episodes' geometry", fontsize=10)
    return _save_and_close(fig, path)


STRATEGY_COLOURS = {"dual": "tab:green", "dual_robust": "tab:red", "flow": "tab:blue", "blind": "0.45", "infotaxis": "tab:purple"}


def _groups(summary):
    tasks = list(dict.fromkeys(s["task"] for s in summary))
    tasks.sort(key=scenario_order)
    strategies = list(dict.fromkeys(s["strategy"] for s in summary))
    return tasks, strategies


def success_rate_figure(summary, path, *, title="success rate (declared within 5 m), 95 % Wilson interval"):
    """Success rate per task and strategy as bars with their confidence intervals (rows of ``evaluation.summarize``)."""
    tasks, strategies = _groups(summary)
    fig, ax = plt.subplots(figsize=(7.5, 4.0), layout="constrained")
    width = 0.8 / max(len(strategies), 1)
    for j, strategy in enumerate(strategies):
        for i, task in enumerate(tasks):
            rows = [s for s in summary if s["task"] == task and s["strategy"] == strategy and s["n"]]
            if not rows:
                continue
            s = rows[0]
            x = i + (j - (len(strategies) - 1) / 2) * width
            rate = 100 * s["success_rate"]
            # The interval holds the rate; rounding may put an end a hair inside it (never below zero).
            err = [[max(rate - 100 * s["ci95_low"], 0.0)], [max(100 * s["ci95_high"] - rate, 0.0)]]
            ax.bar(x, rate, width * 0.9, color=STRATEGY_COLOURS.get(strategy, "0.5"), label=strategy if i == 0 else None)
            ax.errorbar(x, rate, yerr=err, color="k", capsize=4, lw=1)
            ax.text(x, 2, f"{s['successes']}/{s['n']}", ha="center", va="bottom", fontsize=8, color="w")
    ax.set_xticks(range(len(tasks)), tasks)
    ax.set_ylim(0, 105)
    ax.set_ylabel("success (%)")
    ax.legend(title="strategy", loc="upper left", bbox_to_anchor=(1.01, 1.0))  # outside: never over a bar
    ax.set_title(title, fontsize=10)
    return _save_and_close(fig, path)


def distributions_figure(rows, path):
    """Localisation error and time to declaration of the declared missions, per task and strategy (box plots)."""
    ok = [r for r in rows if r.get("status", "ok") == "ok" and r.get("declared")]
    keys = list(dict.fromkeys((r["task"], r["strategy"]) for r in rows))
    fig, (ax_e, ax_t) = plt.subplots(1, 2, figsize=(11.0, 4.2), layout="constrained")
    for ax, field, label in ((ax_e, "error_m", "localisation error (m)"), (ax_t, "t_declared_s", "time to declaration (s)")):
        data = [[r[field] for r in ok if (r["task"], r["strategy"]) == k and r.get(field) is not None] for k in keys]
        parts = ax.boxplot([d if d else [np.nan] for d in data], whis=(5, 95), showfliers=True, patch_artist=True)
        for patch, (_, strategy) in zip(parts["boxes"], keys):
            patch.set_facecolor(STRATEGY_COLOURS.get(strategy, "0.7"))
            patch.set_alpha(0.6)
        ax.set_xticks(range(1, len(keys) + 1), [f"{t}\n{s}" for t, s in keys], fontsize=8)
        ax.set_ylabel(label)
    ax_e.set_yscale("log")  # near misses of metres and false declarations hundreds of metres off, on one axis
    ax_e.axhline(5.0, color="tab:red", lw=0.8, ls="--")
    ax_e.set_title("declared missions; whiskers 5-95 %, red: the 5 m success radius", fontsize=9)
    return _save_and_close(fig, path)


def _value_text(value) -> str:
    """An override's value as the command line writes it: a vector in brackets."""
    return "[" + ", ".join(_value_text(v) for v in value) + "]" if isinstance(value, tuple) else str(value)


def sweep_figure(summary, parameter: str, path):
    """Success rate (with its interval) and the median and 90th-percentile error against one swept
    parameter, one curve per task, strategy and value of any other swept parameter (a log x axis
    when the values span more than a decade; one tick per value, in the summary's order, when a
    value is not a number: a vector or a name)."""
    rows = [s for s in summary if parameter in s["overrides"] and s["n"]]
    fig, (ax_s, ax_e) = plt.subplots(1, 2, figsize=(11.0, 4.0), layout="constrained")
    values = []
    swept = list(dict.fromkeys(hashable(s["overrides"][parameter]) for s in rows))
    numeric = all(isinstance(v, (int, float)) for v in swept)

    def position(value):
        return float(value) if numeric else float(swept.index(hashable(value)))

    def curve(s):  # one curve per task, strategy and value of every other swept parameter
        others = tuple(sorted((k, hashable(v)) for k, v in s["overrides"].items() if k != parameter))
        return s["task"], s["strategy"], others

    for key in dict.fromkeys(curve(s) for s in rows):
        task, strategy, others = key
        pts = sorted(((position(s["overrides"][parameter]), s) for s in rows if curve(s) == key), key=lambda p: p[0])
        x = np.array([p for p, _ in pts])
        values.extend(x)
        rate = np.array([100 * s["success_rate"] for _, s in pts])
        lo = np.array([100 * s["ci95_low"] for _, s in pts])
        hi = np.array([100 * s["ci95_high"] for _, s in pts])
        colour = STRATEGY_COLOURS.get(strategy)
        label = ", ".join([f"{task} / {strategy}", *(f"{k}={_value_text(v)}" for k, v in others)])
        ax_s.plot(x, rate, "o-", color=colour, label=label)
        ax_s.fill_between(x, lo, hi, color=colour, alpha=0.2)

        def column(key):
            return [np.nan if s.get(key) is None else s[key] for _, s in pts]

        ax_e.plot(x, column("error_median_m"), "o-", color=colour, label=f"{label}, median")
        ax_e.plot(x, column("error_p90_m"), "s--", color=colour, label=f"{label}, 90th percentile")
    if not numeric:
        for ax in (ax_s, ax_e):
            ax.set_xticks(range(len(swept)), [_value_text(v) for v in swept])
    positive = [v for v in values if v > 0]
    for ax in (ax_s, ax_e):
        ax.set_xlabel(parameter)
        if numeric and positive and len(positive) == len(values) and max(positive) > 10 * min(positive):
            ax.set_xscale("log")
            ticks = sorted(set(values))
            ax.set_xticks(ticks, [f"{v:g}" for v in ticks])
            ax.minorticks_off()
        ax.legend(fontsize=8)
    ax_s.set_ylim(0, 105)
    ax_s.set_ylabel("success (%), 95 % interval shaded")
    ax_e.set_yscale("log")
    ax_e.axhline(5.0, color="tab:red", lw=0.8, ls="--")
    ax_e.set_ylabel("localisation error of declared missions (m)")
    return _save_and_close(fig, path)
