"""The report's figures, as PNG files.

Figures are built with ``matplotlib.figure.Figure`` and rendered by the Agg canvas
directly, so no display, no pyplot state and no global backend switch are involved: the
analysis can run headless and inside a notebook without disturbing its backend. Text from
the data goes through :func:`label` so a ``$`` cannot start mathtext.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from scipy import stats

from sins.analysis.data import Study
from sins.analysis.design import Standardisation
from sins.analysis.ols import OLSFit
from sins.analysis.result import Outcome
from sins.analysis.surface import SurfacePoint, contour_grid
from sins.fileio import atomic_write_bytes

DPI = 110
#: Groups drawn as separate lines in the case profile before falling back to quartiles.
MAX_GROUP_LINES = 8


def label(value: object) -> str:
    """Data-derived text for a figure: one line, ``$`` escaped (no mathtext)."""
    return " ".join(str(value).split()).replace("$", r"\$")


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    atomic_write_bytes(path, buf.getvalue())
    return path


def _unit(unit: str) -> str:
    return f" ({unit})" if unit else ""


def residuals_vs_fitted(fit: OLSFit, path: Path, response: str = "time",
                        unit: str = "s") -> Path:
    """Paper Fig. 5 left: residuals against fitted values, with the zero line."""
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.add_subplot()
    ax.scatter(fit.fitted, fit.resid, s=10, alpha=0.6, color="tab:blue", edgecolors="none")
    ax.axhline(0.0, color="black", lw=0.8)
    ax.set_xlabel(f"fitted median {label(response)}{_unit(unit)}")
    ax.set_ylabel(f"residual{_unit(unit)}")
    ax.set_title("Residuals vs fitted")
    return _save(fig, path)


def residuals_vs_factors(fit: OLSFit, medians: pd.DataFrame, study: Study, path: Path,
                         unit: str = "s") -> Path:
    """Residuals against each factor (experience included), one panel per factor.

    Numeric factors on their own scale (points jittered by 1 % of the range so repeated
    levels stay visible), categorical ones at positions 0, 1, … labelled by level; the
    median residual at each level is drawn as a line. A pattern means the model misses a
    shape in that factor.
    """
    factors = list(study.all_factors)
    cols = min(3, len(factors))
    rows = -(-len(factors) // cols)
    fig = Figure(figsize=(4.2 * cols, 3.4 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    rng = np.random.default_rng(0)  # fixed: jitter is cosmetic and must not change per run
    for ax, f in zip(axes, factors, strict=False):
        values = medians[f.name]
        if f.numeric:
            x = values.to_numpy(dtype=float)
            span = float(np.ptp(x)) or 1.0
            xj = x + rng.uniform(-0.01, 0.01, x.size) * span
            levels = np.asarray(f.levels, dtype=float)
        else:
            index = {lv: i for i, lv in enumerate(f.levels)}
            x = values.astype(str).map(index).to_numpy(dtype=float)
            xj = x + rng.uniform(-0.08, 0.08, x.size)
            levels = np.arange(len(f.levels), dtype=float)
            ax.set_xticks(levels, [label(lv) for lv in f.levels], rotation=20, fontsize=7)
        ax.scatter(xj, fit.resid, s=8, alpha=0.5, color="tab:blue", edgecolors="none")
        med = [float(np.median(fit.resid[x == lv])) for lv in levels]
        ax.plot(levels, med, color="tab:red", lw=1.2, marker="o", ms=3, label="median")
        ax.axhline(0.0, color="black", lw=0.8)
        ax.set_xlabel(label(f.name))
        ax.set_ylabel(f"residual{_unit(unit)}")
    for ax in axes[len(factors):]:
        ax.set_visible(False)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle("Residuals against each factor")
    return _save(fig, path)


def normal_probability(fit: OLSFit, path: Path) -> Path:
    """Paper Fig. 5 right: ordered residuals against normal quantiles, with the fitted line."""
    (osm, osr), (slope, intercept, _) = stats.probplot(fit.resid, dist="norm")
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.add_subplot()
    ax.scatter(osm, osr, s=10, alpha=0.6, color="tab:blue", edgecolors="none")
    ax.plot(osm, slope * np.asarray(osm) + intercept, color="black", lw=0.8)
    ax.set_xlabel("theoretical normal quantile")
    ax.set_ylabel("ordered residual")
    ax.set_title("Normal probability plot")
    return _save(fig, path)


def contour(points: Sequence[SurfacePoint], std: Standardisation, path: Path,
            design_points: pd.DataFrame | None = None, response: str = "time",
            unit: str = "s") -> Path:
    """Predicted response over the first two design factors, one panel per experience level.

    All panels share one colour scale (and the same contour levels, labelled) so they can be
    compared. Each marks the observed design points (``design_points``: columns of the two
    factors), the stationary point when in view and the constrained optimum; the axes
    extend a little beyond the design region so no marker is cut by the frame, and the
    legend sits below the panels.
    """
    grids = [contour_grid(pt.form, pt.lower, pt.upper, std) for pt in points]
    zmin = min(float(np.nanmin(z)) for _, _, z in grids)
    zmax = max(float(np.nanmax(z)) for _, _, z in grids)
    if zmax <= zmin:
        zmax = zmin + 1.0
    levels = MaxNLocator(nbins=14).tick_values(zmin, zmax)
    fig = Figure(figsize=(4.0 * len(points) + 1.2, 4.6), layout="constrained")
    axes = fig.subplots(1, len(points), squeeze=False)[0]
    filled = None
    for ax, pt, (u, v, z) in zip(axes, points, grids, strict=True):
        filled = ax.contourf(u, v, z, levels=levels, cmap="viridis", vmin=zmin, vmax=zmax)
        lines = ax.contour(u, v, z, levels=levels[::2], colors="white", linewidths=0.5)
        ax.clabel(lines, fontsize=6, fmt="%.0f", inline=True)
        f0, f1 = pt.form.factors[0], pt.form.factors[1]
        if design_points is not None and {f0, f1} <= set(design_points.columns):
            grid = design_points[[f0, f1]].drop_duplicates().to_numpy(dtype=float)
            ax.scatter(grid[:, 0], grid[:, 1], s=12, color="black", marker=".",
                       label="design points", zorder=4, clip_on=False)
        if pt.inside:
            xs = std.original(f0, pt.canon.stationary[0])
            ys = std.original(f1, pt.canon.stationary[1])
            ax.plot(xs, ys, marker="x", color="red", ms=9, mew=2, ls="none",
                    label=f"stationary point ({pt.canon.verdict})", zorder=5)
        bx = std.original(f0, pt.best[0])
        by = std.original(f1, pt.best[1])
        ax.plot(bx, by, marker="o", color="white", mec="black", ms=8, ls="none",
                label="best in region (model)", zorder=6)
        dx, dy = float(u[-1] - u[0]) * 0.05, float(v[-1] - v[0]) * 0.05
        ax.set_xlim(float(u[0]) - dx, float(u[-1]) + dx)
        ax.set_ylim(float(v[0]) - dy, float(v[-1]) + dy)
        ax.set_xlabel(label(f0))
        ax.set_ylabel(label(f1))
        ax.set_title(f"experience = {pt.experience:g} ({pt.canon.verdict})", fontsize=9)
    if filled is not None:
        fig.colorbar(filled, ax=list(axes), shrink=0.85,
                     label=f"predicted median {label(response)}{_unit(unit)}")
    seen: dict[str, Artist] = {}
    for ax in axes:
        handles, names = ax.get_legend_handles_labels()
        for handle, name in zip(handles, names, strict=True):
            seen.setdefault(name, handle)
    fig.legend(list(seen.values()), list(seen.keys()), loc="outside lower center",
               ncol=len(seen), fontsize=7, frameon=False)
    return _save(fig, path)


def learning_curve(table: pd.DataFrame, labels: dict[str, str], path: Path,
                   response: str = "time", unit: str = "s", level: float = 0.95) -> Path:
    """Paper Fig. 7: medians with quartile bars and the fitted curve with its intervals.

    The legend says what each median is over (the learners of a cell, or the cells'
    medians) and how many. Interval bands that are NaN (a fit with too few residual df)
    are not drawn or listed; a single-cell study's own curve is the full model, so it is
    drawn once.
    """
    panels = list(dict.fromkeys(table["panel"]))
    fig = Figure(figsize=(5.5 * len(panels), 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    pct = f"{100 * level:g}%"
    for ax, panel in zip(axes, panels, strict=True):
        t = table[table["panel"] == panel]
        e = t["experience"].to_numpy(dtype=float)
        med = t["median"].to_numpy(dtype=float)
        err = np.vstack([med - t["q1"].to_numpy(dtype=float), t["q3"].to_numpy(dtype=float) - med])
        n = int(t["n"].max()) if "n" in t and t["n"].notna().any() else 0
        over = ("" if not n else f" of {n} learners" if panel == "cell"
                else f" of {n} configurations' medians")
        ax.errorbar(e, med, yerr=err, fmt="o", ms=4, color="tab:blue", capsize=2, lw=0.8,
                    label=f"median{over} (bars: interquartile range)")
        ax.plot(e, t["fitted"], color="black", lw=1.2, label="fitted (full model)")
        if t["ci_low"].notna().any():
            ax.fill_between(e, t["ci_low"], t["ci_high"], color="black", alpha=0.15,
                            label=f"{pct} CI (mean)")
        if t["pi_low"].notna().any():
            ax.plot(e, t["pi_low"], color="black", lw=0.6, ls="--", label=f"{pct} prediction")
            ax.plot(e, t["pi_high"], color="black", lw=0.6, ls="--")
        if t["fitted_single"].notna().any() and len(panels) > 1:
            ax.plot(e, t["fitted_single"], color="tab:orange", lw=1.2,
                    label="fitted (this cell only)")
        ax.set_xlabel("experience (trials)")
        ax.set_ylabel(f"median {label(response)}{_unit(unit)}")
        ax.set_title(label(labels.get(panel, panel)), fontsize=9)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.legend(fontsize=7)
    return _save(fig, path)


def _count_axis(ax: Axes, values: np.ndarray) -> None:
    # A count starts at 0; a constant count must not get a ±0.4 axis around its value.
    top = float(np.nanmax(values)) if np.isfinite(values).any() else 1.0
    ax.set_ylim(0.0, max(1.0, top) * 1.1)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))


def case_profile(table: pd.DataFrame, labels: dict[str, str], path: Path) -> Path:
    """Paper Fig. 6: library size and mean case length against experience.

    Two panels (number of cases, mean case length), one line per group of the ``all``
    panel (a cell, or a ``max_cases`` level; a single-cell study: that cell), medians over
    trials with the interquartile band. Configurations are never pooled, since each
    library's size is bounded by its own ``max_cases``.
    """
    panel = "all" if (table["panel"] == "all").any() else "cell"
    t = table[table["panel"] == panel]
    groups = list(dict.fromkeys(t["group"]))
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    axes = fig.subplots(1, 2)
    cmap = matplotlib.colormaps["viridis"]
    for ax, col, name in ((axes[0], "n_cases", "number of cases"),
                          (axes[1], "mean_case_length", "mean case length (associations)")):
        if f"{col}_median" not in t:
            ax.set_visible(False)
            continue
        for i, group in enumerate(groups):
            g = t[t["group"] == group]
            e = g["experience"].to_numpy(dtype=float)
            colour = cmap(i / max(1, len(groups) - 1) * 0.9)
            ax.plot(e, g[f"{col}_median"], color=colour, marker="o", ms=3, label=label(group))
            ax.fill_between(e, g[f"{col}_q1"], g[f"{col}_q3"], color=colour, alpha=0.12)
        _count_axis(ax, t[[f"{col}_q3", f"{col}_median"]].to_numpy(dtype=float))
        if col == "mean_case_length":
            ax.yaxis.set_major_locator(MaxNLocator())
        ax.set_xlabel("experience (trials)")
        ax.set_ylabel(name)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=min(len(names), 4), fontsize=7,
               title="median over trials (band: interquartile range)", title_fontsize=7,
               frameon=False)
    fig.suptitle("Case library" + ("" if panel == "all" else f": {label(labels.get('cell', ''))}"),
                 fontsize=10)
    return _save(fig, path)


def render_all(o: Outcome, out_dir: Path) -> dict[str, Path]:
    """Write every figure that applies to ``o`` into ``out_dir``; returns ``{name: path}``.

    Names: ``residuals_vs_fitted``, ``residuals_vs_factors``, ``normal_probability``,
    ``contour`` (two or more numeric design factors), ``learning_curve`` (not for a static
    run), ``case_profile`` (when trials.csv has case columns and the run learns).
    """
    written: dict[str, Path] = {}
    if not o.options.plots:
        return written
    response, unit = o.study.response, o.study.unit
    if not o.info.get("too_small"):  # else the residuals are all but fixed by the design
        written["residuals_vs_fitted"] = residuals_vs_fitted(
            o.fit, out_dir / "residuals_vs_fitted.png", response, unit)
        written["residuals_vs_factors"] = residuals_vs_factors(
            o.fit, o.medians, o.study, out_dir / "residuals_vs_factors.png", unit)
        written["normal_probability"] = normal_probability(
            o.fit, out_dir / "normal_probability.png")
    if o.contour_points:
        written["contour"] = contour(o.contour_points, o.std, out_dir / "contour.png",
                                     o.medians, response, unit)
    if "learning_curve" in o.tables:
        written["learning_curve"] = learning_curve(
            o.tables["learning_curve"], o.labels, out_dir / "learning_curve.png", response,
            unit, 1.0 - o.options.alpha)
    if "case_profile" in o.tables:
        written["case_profile"] = case_profile(
            o.tables["case_profile"], o.labels, out_dir / "case_profile.png"
        )
    return written
