"""Figures of a sweep (matplotlib, Agg backend), one PNG each:

- heatmap.png: over two swept columns, per arm, the median switch count, the fractions of robots
  whose switches all met conditions 1)-2) (premise_all), whose phi_v decreased from switch to
  switch outside L (phi_decreasing), and that settled;
- profile.png: the same quantities against the first of the two columns (median and quartiles),
  with the bound (15) on c_m on a second axis when it varies;
- phi_vs_ratio.png: final phi_v/delta_o^2 against ratio_min/c_m, log axes: right of 1 the switches
  outside L kept the separation (13), below 1 the robot ended in L;
- n_switch.png and t_enter.png: the distributions of the switch count and of the time to enter L.

The shared rules of every sweep figure (also used by sweeps/robustness_plots.py):
- an axis follows its grid's spacing (`spacing`): an evenly spaced grid gets a linear axis, a
  geometric one a log axis, a geometric one with 0 a symlog axis; ticks sit at the grid's levels,
  and a line never joins two levels more than 30 times apart (the gap between them is unsampled,
  e.g. a torque limit of 30 N m and 1e4 N m for "no limit");
- every axis has its unit (`label`: UNITS; a dimensionless column says so);
- a metric undefined for a robot (premise_all with no switch, phi_decreasing with fewer than two
  switches outside L: vacuously true) is drawn as not applicable where no robot of a cell or bin
  has it defined, never as 1.0.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker as mticker
import numpy as np
import pandas as pd

from .._robots import COLUMNS
from ..errors import InvalidInputError
from .dataset import Dataset
from .distributions import Distribution, Grid

LABELS = {
    "b": "damping b", "k_v": "k_v", "k_w": "k_w", "b_w": "b_w", "tau_d": r"dwell $\tau_D$",
    "theta2": r"$\theta_2$", "theta1": r"$\theta_1$", "d": "offset d", "m": "mass m", "inertia": "inertia I",
    "delta_o": r"$\delta_o$", "delta_m": r"$\delta_m$", "radius": "initial radius",
    "bearing": "initial bearing",
    "theta0": r"$\theta(0)$", "noise_x": "position noise on x", "noise_y": "position noise on y",
    "noise_theta": "heading noise", "noise_v": "velocity noise on v", "noise_w": "velocity noise on w",
    "tau_max": "wheel-torque limit", "t_c": "control period t_c", "m_hat": r"$\hat m$", "d_hat": r"$\hat d$",
    "inertia_hat": r"$\hat I$",
}  # fmt: skip
# the unit of every input column (the core's registry, passwmr.COLUMNS); "-" for a dimensionless one
UNITS = {
    **{name: column.unit or "-" for name, column in COLUMNS.items()},
    "radius": "m", "bearing": "rad", "cm_bound": "m/sqrt(J)",
}  # fmt: skip
METRICS = (
    ("n_switch", "median switch count", "median", "viridis"),
    ("premise_all", "fraction premise_all (1)-2) at every switch)", "mean", "RdYlGn"),
    ("phi_decreasing", "fraction phi_v decreasing at switches", "mean", "RdYlGn"),
    ("settled", "fraction settled at t_end", "mean", "RdYlGn"),
)
ARM_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
GAP = 30.0  # a line never joins two grid levels further apart than this factor
# where a metric is defined (not vacuously true): premise_all needs a switch, phi_decreasing two
# switches outside L (docs/semantics.md)
DEFINED = {
    "premise_all": lambda r: r["n_switch"] > 0,
    "phi_decreasing": lambda r: (r["n_switch"] - r["n_switch_inside"]) >= 2,
}
NA_COLOR = "0.85"


def spacing(levels) -> str:
    """How a grid's levels are spaced: "linear", "log", "symlog" (0 and geometric levels) or, for
    too few or uneven levels, "log" where they span a factor of 10 or more, else "linear"."""
    levels = np.unique(np.asarray(levels, dtype=float))
    if len(levels) < 3:
        return (
            "log" if len(levels) == 2 and levels.min() > 0 and levels.max() >= 10 * levels.min() else "linear"
        )
    steps = np.diff(levels)
    if np.allclose(steps, steps.mean(), rtol=1e-3):
        return "linear"
    positive = levels[levels > 0]
    if levels.min() < 0:
        return "linear"
    wide = len(positive) >= 2 and positive.max() >= 10 * positive.min()
    if levels.min() == 0:
        return "symlog" if wide else "linear"
    return "log" if wide else "linear"


def label(column: str) -> str:
    """An axis label with the column's unit: 'damping b [N s/m]'."""
    unit = UNITS.get(column)
    name = LABELS.get(column, column)
    if unit is None:
        return name
    return f"{name} (dimensionless)" if unit == "-" else f"{name} [{unit}]"


def scale_axis(ax, levels, how: str, which: str = "x") -> None:
    """Apply `spacing`'s scale to one axis of `ax`, with ticks at the grid's levels."""
    levels = np.unique(np.asarray(levels, dtype=float))
    setter = ax.set_xscale if which == "x" else ax.set_yscale
    axis = ax.xaxis if which == "x" else ax.yaxis
    if how == "log":
        setter("log")
    elif how == "symlog":
        setter("symlog", linthresh=float(levels[levels > 0].min()), linscale=0.6)
    if how != "linear" or len(levels) <= 12:
        shown = levels if len(levels) <= 12 else levels[:: int(np.ceil(len(levels) / 12))]
        if how != "linear":  # labels at least a factor 1.8 apart, so that none overlap
            kept = []
            for v in shown:
                if v <= 0 or not kept or kept[-1] <= 0 or v / kept[-1] >= 1.8:
                    kept.append(v)
            shown = np.asarray(kept)
        axis.set_major_locator(mticker.FixedLocator(shown))
        axis.set_major_formatter(mticker.FixedFormatter([f"{v:.3g}" for v in shown]))
        axis.set_minor_locator(mticker.FixedLocator(np.setdiff1d(levels, shown)))  # every level ticked
        axis.set_minor_formatter(mticker.NullFormatter())


def broken(at: np.ndarray, *columns: np.ndarray):
    """`at` and the columns with a NaN between levels more than GAP apart, so no line joins them."""
    at = np.asarray(at, dtype=float)
    cut = [i + 1 for i in range(len(at) - 1) if at[i] > 0 and at[i + 1] / at[i] > GAP]
    return (
        np.insert(at, cut, np.nan),
        *(np.insert(np.asarray(c, dtype=float), cut, np.nan) for c in columns),
    )


@dataclass
class Axis:
    """A swept column cut into bins: `index` per robot, `labels` and `centers` per bin."""

    column: str
    index: np.ndarray
    labels: list[str]
    centers: np.ndarray
    spacing: str  # linear, log or symlog (`spacing`)
    grid: bool  # the levels are the grid's (else bins of a drawn column)


def _axis(data: Dataset, column: str, bins: int = 10) -> Axis:
    values = data.robots[column].to_numpy(dtype=float)
    entry = data.spec.params.get(column, data.spec.initial.get(column))
    levels = None
    if isinstance(entry, Grid):
        levels = np.asarray(entry.values)
    elif isinstance(entry, Distribution) and entry.dist == "choice":
        levels = np.unique(entry.values)
    if levels is not None:
        levels = np.unique(levels)
        index = np.searchsorted(levels, values)
        return Axis(column, index, [f"{v:.3g}" for v in levels], levels, spacing(levels), True)
    log = isinstance(entry, Distribution) and entry.dist == "loguniform"
    lo, hi = np.nanmin(values), np.nanmax(values)
    edges = np.geomspace(lo, hi, bins + 1) if log else np.linspace(lo, hi, bins + 1)
    index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, bins - 1)
    centers = np.sqrt(edges[:-1] * edges[1:]) if log else (edges[:-1] + edges[1:]) / 2
    return Axis(column, index, [f"{c:.3g}" for c in centers], centers, "log" if log else "linear", False)


def _label(column: str) -> str:
    return label(column)


def _arms(data: Dataset):
    for arm in range(len(data.spec.arms)):
        yield arm, data.spec.arm_name(arm), data.robots["arm"].to_numpy() == arm


def _defined(robots: pd.DataFrame, metric: str) -> np.ndarray:
    rule = DEFINED.get(metric)
    return np.ones(len(robots), bool) if rule is None else np.asarray(rule(robots), bool)


def swept(data: Dataset, column: str, flag: str = "--heatmap") -> None:
    """Refuse a figure over a column that is not swept (one value, or not a column at all)."""
    if column not in data.robots.columns:
        raise InvalidInputError(f"{flag} {column}: not a column of the robots table")
    if column not in data.spec.varied:
        raise InvalidInputError(
            f"{flag} {column}: not a swept column of {data.spec.name}; the swept ones are"
            f" {', '.join(data.spec.varied) or 'none'}"
        )


def _title(data: Dataset) -> str:
    done = "" if data.complete else f" (INCOMPLETE: {len(data.robots)} of {data.spec.n_robots} robots)"
    return f"{data.spec.name}: {len(data.robots)} robots{done}, t_end = {data.spec.t_end:g} s"


def heatmap(data: Dataset, x: str, y: str, path: Path) -> None:
    swept(data, x)
    swept(data, y)
    ax_x, ax_y = _axis(data, x), _axis(data, y)
    arms = list(_arms(data))
    fig, axes = plt.subplots(
        len(arms), len(METRICS), figsize=(4.4 * len(METRICS), 3.6 * len(arms) + 0.9), squeeze=False,
        constrained_layout=True,
    )  # fmt: skip
    frame = pd.DataFrame({"ix": ax_x.index, "iy": ax_y.index})
    for row, (_, name, mask) in enumerate(arms):
        for col, (metric, title, how, cmap) in enumerate(METRICS):
            cells = np.full((len(ax_y.labels), len(ax_x.labels)), np.nan)
            values = data.robots[metric].to_numpy(dtype=float)
            defined = _defined(data.robots, metric)
            cell = pd.DataFrame({**frame, "v": values, "ok": defined})[mask].groupby(["iy", "ix"])
            grouped, any_defined = cell["v"].agg(how), cell["ok"].any()
            na = np.zeros_like(cells, bool)
            for (iy, ix), v in grouped.items():
                cells[iy, ix] = v
                na[iy, ix] = not any_defined[(iy, ix)]
            cells[na] = np.nan
            ax = axes[row, col]
            ax.set_facecolor("white")
            if na.any():  # not applicable: grey, hatched, never a colour of the scale
                ax.imshow(np.where(na, 1.0, np.nan), origin="lower", aspect="auto", cmap="Greys", vmin=0,
                          vmax=6, interpolation="nearest")  # fmt: skip
            vmin, vmax = (0, 1) if how == "mean" else (np.nanmin(cells), np.nanmax(cells))
            if not np.isfinite(vmin):
                vmin, vmax = 0, 1
            image = ax.imshow(cells, origin="lower", aspect="auto", cmap=cmap, vmin=vmin, vmax=vmax)
            fig.colorbar(image, ax=ax, shrink=0.9)
            if cells.size <= 150:
                for (iy, ix), v in np.ndenumerate(cells):
                    if na[iy, ix]:
                        ax.text(ix, iy, "n/a", ha="center", va="center", fontsize=7, color="0.35")
                    elif np.isfinite(v):
                        text = f"{v:.0f}" if how == "median" else f"{v:.2f}"
                        shade = (v - vmin) / (vmax - vmin) if vmax > vmin else 0.5
                        color = "white" if how == "median" and shade < 0.5 else "black"
                        ax.text(ix, iy, text, ha="center", va="center", fontsize=7, color=color)
            elif na.all():
                ax.text(0.5, 0.5, "not applicable", transform=ax.transAxes, ha="center", color="0.35")
            _ticks(ax, ax_x, ax_y)
            ax.set_title(f"{name}: {title}" if len(arms) > 1 else title, fontsize=9)
            ax.set_xlabel(_label(x))
            ax.set_ylabel(_label(y))
    fig.suptitle(
        f"{_title(data)}\nn/a (grey): no robot of the cell switched, so premise_all or phi_decreasing is"
        " vacuous; cells: the grid's levels or bins of a drawn column", fontsize=10,
    )  # fmt: skip
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _ticks(ax, ax_x: Axis, ax_y: Axis) -> None:
    for axis, setter, rotate in ((ax_x, ax.set_xticks, 45), (ax_y, ax.set_yticks, 0)):
        step = max(1, len(axis.labels) // 10)
        positions = np.arange(0, len(axis.labels), step)
        setter(positions, [axis.labels[i] for i in positions], rotation=rotate, fontsize=7)


def profile(data: Dataset, x: str, path: Path) -> None:
    swept(data, x)
    axis = _axis(data, x, bins=16)
    fig, axes = plt.subplots(3, 1, figsize=(10.5, 9.5), sharex=True, constrained_layout=True)
    robots = data.robots
    arms = list(_arms(data))
    missing = []
    # the arms' quartile bars side by side around each level, in the axis' own spacing
    positive = axis.centers[axis.centers > 0]
    span = np.diff(np.log(positive)).min() if len(positive) > 1 else 0.0
    step = np.diff(axis.centers).min() if len(axis.centers) > 1 else 1.0
    linthresh = positive.min() if len(positive) else 1.0

    def shift(at, offset):
        if axis.spacing == "linear":
            return at + offset * step
        # log and symlog: a factor on positive levels; 0 (symlog) moves within the linear part
        return np.where(at > 0, at * np.exp(offset * span), offset * linthresh)

    for arm, name, mask in arms:
        color = ARM_COLORS[arm % len(ARM_COLORS)]
        offset = (arm - (len(arms) - 1) / 2) * 0.12
        sub = pd.DataFrame({"bin": axis.index, "n_switch": robots["n_switch"], "t_enter": robots["t_enter"]})
        sub = sub[mask]
        groups = sub.groupby("bin")
        at = axis.centers[np.asarray(list(groups.groups))]
        shifted = shift(at, offset)
        for ax, metric in ((axes[0], "n_switch"), (axes[1], "t_enter")):
            q = groups[metric].quantile([0.25, 0.5, 0.75]).unstack()
            xs, lo, mid, hi = broken(shifted, q[0.25], q[0.5], q[0.75])
            ax.plot(xs, mid, "o-", color=color, label=f"{name}: median, bar: quartiles", ms=3)
            ax.errorbar(xs, mid, yerr=[mid - lo, hi - mid], fmt="none", ecolor=color, elinewidth=1, capsize=2)
        for metric, style in (("settled", "-"), ("premise_all", "--"), ("phi_decreasing", ":")):
            frame = pd.DataFrame(
                {"bin": axis.index, "v": robots[metric].to_numpy(dtype=float), "ok": _defined(robots, metric)}
            )[mask].groupby("bin")
            means = frame["v"].mean().where(frame["ok"].any())  # NaN: not applicable
            if means.isna().all():  # vacuous everywhere: nothing to draw, said in the legend below
                missing.append(f"{metric} of {name}")
                continue
            xs, ys = broken(axis.centers[means.index], means.to_numpy())
            axes[2].plot(xs, ys, style, color=color, marker=".", label=f"{name}: {metric}")
    for what in missing:
        axes[2].plot([], [], " ", label=f"not applicable (vacuous in every bin): {what}")
    axes[0].set_ylabel("switch count")
    axes[1].set_ylabel("time to enter L [s]\n(robots that entered)")
    axes[2].set_ylabel("fraction of robots")
    axes[2].set_ylim(-0.03, 1.03)
    axes[2].set_title(
        "not drawn where vacuous: no robot of the bin switched (premise_all), or twice outside L"
        " (phi_decreasing)", fontsize=8,
    )  # fmt: skip
    bound = pd.DataFrame({"bin": axis.index, "c": robots["cm_bound"]}).groupby("bin")["c"].median()
    if bound.nunique() > 1:
        twin = axes[2].twinx()
        xs, ys = broken(axis.centers[bound.index], bound.to_numpy())
        twin.plot(xs, ys, color="black", lw=2, alpha=0.5, label="bound (15)")
        twin.axhline(0, color="black", lw=0.5)
        twin.set_ylabel(f"c_m bound (15) [{UNITS['cm_bound']}]")
        twin.legend(loc="lower right", fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
        right = 1.1 if ax is axes[2] and bound.nunique() > 1 else 1.02  # clear of the twin axis
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(right, 1.0), handlelength=3)
    if axis.grid:
        scale_axis(axes[2], axis.centers, axis.spacing)
    elif axis.spacing == "log":
        axes[2].set_xscale("log")
    if axis.spacing != "linear":  # the margins of a log or symlog axis, not its negative decades
        lo, hi = axis.centers.min(), axis.centers.max()
        axes[2].set_xlim(lo / 1.5 if lo > 0 else -0.6 * linthresh, hi * 1.5)
    axes[2].set_xlabel(_label(x) + ("" if axis.grid else "  (binned)"))
    fig.suptitle(f"{_title(data)}: against {x}", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def phi_vs_ratio(data: Dataset, path: Path) -> None:
    robots = data.robots
    arms = list(_arms(data))
    fig, axes = plt.subplots(
        1, len(arms), figsize=(4.6 * len(arms) + 1.2, 5.2), sharex=True, sharey=True, squeeze=False,
        constrained_layout=True,
    )  # fmt: skip
    floor = 1e-8
    ratios = robots["ratio_min_over_c_m"].to_numpy()
    ratios = ratios[np.isfinite(ratios) & (ratios > 0)]
    # a fixed geometry (one theta2) gives one ratio: a log axis over a few per cent has no ticks to show
    narrow = ratios.size == 0 or ratios.max() < 2 * ratios.min()
    for ax, (arm, name, mask) in zip(axes[0], arms, strict=True):  # one panel per arm: none hides another
        sub = robots[mask]
        ratio = sub["ratio_min_over_c_m"].to_numpy()
        rel = np.maximum(sub["phi"].to_numpy() / sub["delta_o"].to_numpy() ** 2, floor)
        shown = np.isfinite(ratio) & (ratio > 0) & np.isfinite(rel)
        if shown.any():
            ax.scatter(ratio[shown], rel[shown], s=4, alpha=0.35, color=ARM_COLORS[arm % len(ARM_COLORS)],
                       rasterized=True)  # fmt: skip
        rest = len(sub) - int(shown.sum())
        note = (
            "no robot switched outside L: not applicable"
            if not shown.any()
            else f"{shown.sum()} of {len(sub)} robots"
            + (f"; {rest} never switched outside L" if rest else " (every one switched outside L)")
        )
        ax.set_title(f"{name}\n{note}", fontsize=9)
        ax.axvline(1, color="black", lw=0.8, ls="--")
        ax.axhline(1, color="black", lw=0.8, ls="--")
        ax.text(0.99, 0.01, "(13) held", transform=ax.transAxes, ha="right", va="bottom", fontsize=8)
        ax.grid(alpha=0.3)
    ax0 = axes[0, 0]
    if not narrow:
        ax0.set_xscale("log")
        ax0.xaxis.set_major_locator(mticker.LogLocator(numticks=6))
    else:
        ax0.xaxis.set_major_locator(mticker.MaxNLocator(4))
    ax0.set_yscale("log")
    ax0.yaxis.set_major_locator(mticker.LogLocator(numticks=8))
    for ax in axes[0]:
        ax.set_xlabel(r"ratio_min / $c_m$ (dimensionless)")
    ax0.set_ylabel(r"final $\varphi_v / \delta_o^2$ (dimensionless; < 1: in L at t_end)")
    fig.suptitle(
        f"{_title(data)}: separation (13) at switches against the final potential\n"
        r"ratio_min: min over switches outside L of dist$(p, M_{new})/\sqrt{\varphi_v}$", fontsize=10,
    )  # fmt: skip
    fig.savefig(path, dpi=110)
    plt.close(fig)


def distributions(data: Dataset, folder: Path) -> None:
    robots = data.robots
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    top = int(robots["n_switch"].max())
    edges = np.arange(-0.5, top + 1.5, max(1, (top + 1) // 80))
    for arm, name, mask in _arms(data):
        ax.hist(robots.loc[mask, "n_switch"], bins=edges, histtype="step", lw=1.5,
                color=ARM_COLORS[arm % len(ARM_COLORS)], label=name)  # fmt: skip
    ax.set_xlabel("switch count over the run")
    ax.set_ylabel("robots")
    ax.set_title(f"{_title(data)}: switch counts", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(folder / "n_switch.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    edges = np.linspace(0, data.spec.t_end, 61)
    for arm, name, mask in _arms(data):
        t = robots.loc[mask, "t_enter"]
        ax.hist(t.dropna(), bins=edges, histtype="step", lw=1.5, color=ARM_COLORS[arm % len(ARM_COLORS)],
                label=f"{name} ({int(t.isna().sum())} of {len(t)} not in L at t_end)")  # fmt: skip
    ax.set_xlabel("time to enter L for good, t_enter [s]")
    ax.set_ylabel("robots")
    ax.set_title(f"{_title(data)}: time to enter the level set", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(folder / "t_enter.png", dpi=110)
    plt.close(fig)


def plot_all(data: Dataset, folder, heatmap_axes: tuple[str, str] | None = None) -> list[Path]:
    """Write every figure into `folder`; returns the paths written."""
    folder = Path(folder)
    axes = heatmap_axes or data.spec.heatmap
    if axes is not None:
        for column in axes:
            swept(data, column)
    folder.mkdir(parents=True, exist_ok=True)
    if not data.complete:
        print(
            f"plot: {data.root} is incomplete ({len(data.robots)} of {data.spec.n_robots} robots):"
            " the figures show the finished chunks only",
            file=sys.stderr,
        )
    written = []
    if axes is not None:
        heatmap(data, axes[0], axes[1], folder / "heatmap.png")
        profile(data, axes[0], folder / "profile.png")
        written += [folder / "heatmap.png", folder / "profile.png"]
    phi_vs_ratio(data, folder / "phi_vs_ratio.png")
    distributions(data, folder)
    return [*written, folder / "phi_vs_ratio.png", folder / "n_switch.png", folder / "t_enter.png"]
