"""Figures of a sweep (matplotlib, Agg backend), one PNG each:

- heatmap.png: over two swept columns, per arm, the median switch count, the fractions of robots
  whose switches all met conditions 1)-2) (premise_all), whose phi_v decreased from switch to
  switch outside L (phi_decreasing), and that settled;
- profile.png: the same quantities against the first of the two columns (median and quartiles),
  with the bound (15) on c_m on a second axis when it varies;
- phi_vs_ratio.png: final phi_v/delta_o^2 against ratio_min/c_m, log axes: right of 1 the switches
  outside L kept the separation (13), below 1 the robot ended in L;
- n_switch.png and t_enter.png: the distributions of the switch count and of the time to enter L.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..errors import InvalidInputError
from .dataset import Dataset
from .distributions import Distribution, Grid

LABELS = {
    "b": "damping b", "k_v": "k_v", "k_w": "k_w", "b_w": "b_w", "tau_d": r"dwell $\tau_D$ [s]",
    "theta2": r"$\theta_2$ [rad]", "theta1": r"$\theta_1$ [rad]", "d": "offset d", "m": "mass m",
    "inertia": "inertia I", "delta_o": r"$\delta_o$", "delta_m": r"$\delta_m$", "radius": "initial radius",
    "bearing": "initial bearing [rad]", "theta0": r"$\theta(0)$ [rad]",
}  # fmt: skip
METRICS = (
    ("n_switch", "median switch count", "median", "viridis"),
    ("premise_all", "fraction premise_all (1)-2) at every switch)", "mean", "RdYlGn"),
    ("phi_decreasing", "fraction phi_v decreasing at switches", "mean", "RdYlGn"),
    ("settled", "fraction settled at t_end", "mean", "RdYlGn"),
)
ARM_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


@dataclass
class Axis:
    """A swept column cut into bins: `index` per robot, `labels` and `centers` per bin."""

    column: str
    index: np.ndarray
    labels: list[str]
    centers: np.ndarray
    log: bool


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
        log = bool(levels.min() > 0 and levels.max() >= 20 * levels.min())  # e.g. dwell times 0.05..2
        return Axis(column, index, [f"{v:.3g}" for v in levels], levels, log)
    log = isinstance(entry, Distribution) and entry.dist == "loguniform"
    lo, hi = np.nanmin(values), np.nanmax(values)
    edges = np.geomspace(lo, hi, bins + 1) if log else np.linspace(lo, hi, bins + 1)
    index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, bins - 1)
    centers = np.sqrt(edges[:-1] * edges[1:]) if log else (edges[:-1] + edges[1:]) / 2
    return Axis(column, index, [f"{c:.3g}" for c in centers], centers, log)


def _label(column: str) -> str:
    return LABELS.get(column, column)


def _arms(data: Dataset):
    for arm in range(len(data.spec.arms)):
        yield arm, data.spec.arm_name(arm), data.robots["arm"].to_numpy() == arm


def heatmap(data: Dataset, x: str, y: str, path: Path) -> None:
    ax_x, ax_y = _axis(data, x), _axis(data, y)
    arms = list(_arms(data))
    fig, axes = plt.subplots(
        len(arms), len(METRICS), figsize=(4.4 * len(METRICS), 3.6 * len(arms) + 0.6), squeeze=False,
        constrained_layout=True,
    )  # fmt: skip
    frame = pd.DataFrame({"ix": ax_x.index, "iy": ax_y.index})
    for row, (_, name, mask) in enumerate(arms):
        for col, (metric, title, how, cmap) in enumerate(METRICS):
            cells = np.full((len(ax_y.labels), len(ax_x.labels)), np.nan)
            values = data.robots[metric].to_numpy(dtype=float)
            grouped = pd.DataFrame({**frame, "v": values})[mask].groupby(["iy", "ix"])["v"].agg(how)
            for (iy, ix), v in grouped.items():
                cells[iy, ix] = v
            ax = axes[row, col]
            vmin, vmax = (0, 1) if how == "mean" else (np.nanmin(cells), np.nanmax(cells))
            image = ax.imshow(cells, origin="lower", aspect="auto", cmap=cmap, vmin=vmin, vmax=vmax)
            fig.colorbar(image, ax=ax, shrink=0.9)
            if cells.size <= 150:
                for (iy, ix), v in np.ndenumerate(cells):
                    if np.isfinite(v):
                        text = f"{v:.0f}" if how == "median" else f"{v:.2f}"
                        shade = (v - vmin) / (vmax - vmin) if vmax > vmin else 0.5
                        color = "white" if how == "median" and shade < 0.5 else "black"
                        ax.text(ix, iy, text, ha="center", va="center", fontsize=7, color=color)
            _ticks(ax, ax_x, ax_y)
            ax.set_title(f"{name}: {title}" if len(arms) > 1 else title, fontsize=9)
            ax.set_xlabel(_label(x))
            ax.set_ylabel(_label(y))
    fig.suptitle(f"{data.spec.name}: {len(data.robots)} robots, t_end = {data.spec.t_end:g} s", fontsize=11)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _ticks(ax, ax_x: Axis, ax_y: Axis) -> None:
    for axis, setter, rotate in ((ax_x, ax.set_xticks, 45), (ax_y, ax.set_yticks, 0)):
        step = max(1, len(axis.labels) // 10)
        positions = np.arange(0, len(axis.labels), step)
        setter(positions, [axis.labels[i] for i in positions], rotation=rotate, fontsize=7)


def profile(data: Dataset, x: str, path: Path) -> None:
    axis = _axis(data, x, bins=16)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 9), sharex=True, constrained_layout=True)
    robots = data.robots
    for arm, name, mask in _arms(data):
        color = ARM_COLORS[arm % len(ARM_COLORS)]
        sub = pd.DataFrame(
            {
                "bin": axis.index,
                **{k: robots[k] for k in ("n_switch", "t_enter", "premise_all", "settled", "phi_decreasing")},
            }
        )[mask]
        groups = sub.groupby("bin")
        at = axis.centers[np.asarray(list(groups.groups))]
        for ax, metric in ((axes[0], "n_switch"), (axes[1], "t_enter")):
            q = groups[metric].quantile([0.25, 0.5, 0.75]).unstack()
            ax.plot(at, q[0.5], "o-", color=color, label=f"{name}: median", ms=3)
            ax.fill_between(at, q[0.25], q[0.75], color=color, alpha=0.2, label=f"{name}: quartiles")
        means = groups[["premise_all", "settled", "phi_decreasing"]].mean()
        for metric, style in (("settled", "-"), ("premise_all", "--"), ("phi_decreasing", ":")):
            axes[2].plot(at, means[metric], style, color=color, label=f"{name}: {metric}")
    axes[0].set_ylabel("switch count")
    axes[1].set_ylabel("time to enter L [s]\n(robots that entered)")
    axes[2].set_ylabel("fraction of robots")
    axes[2].set_ylim(-0.03, 1.03)
    bound = pd.DataFrame({"bin": axis.index, "c": robots["cm_bound"]}).groupby("bin")["c"].median()
    if bound.nunique() > 1:
        twin = axes[2].twinx()
        twin.plot(
            axis.centers[bound.index], bound.to_numpy(), color="black", lw=2, alpha=0.5, label="bound (15)"
        )
        twin.axhline(0, color="black", lw=0.5)
        twin.set_ylabel("c_m bound (15)")
        twin.legend(loc="lower right", fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        if axis.log:
            ax.set_xscale("log")
    axes[2].set_xlabel(_label(x))
    fig.suptitle(f"{data.spec.name}: against {x}", fontsize=11)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def phi_vs_ratio(data: Dataset, path: Path) -> None:
    robots = data.robots
    fig, ax = plt.subplots(figsize=(7, 5.5), constrained_layout=True)
    floor = 1e-8
    ratios = robots["ratio_min_over_c_m"].to_numpy()
    ratios = ratios[np.isfinite(ratios) & (ratios > 0)]
    # a fixed geometry (one theta2) gives one ratio: a log axis over a few per cent has no ticks to show
    narrow = ratios.size == 0 or ratios.max() < 2 * ratios.min()
    for arm, name, mask in _arms(data):
        sub = robots[mask]
        ratio = sub["ratio_min_over_c_m"].to_numpy()
        rel = np.maximum(sub["phi"].to_numpy() / sub["delta_o"].to_numpy() ** 2, floor)
        shown = np.isfinite(ratio) & (ratio > 0) & np.isfinite(rel)
        ax.scatter(ratio[shown], rel[shown], s=4, alpha=0.35, color=ARM_COLORS[arm % len(ARM_COLORS)],
                   label=f"{name} ({shown.sum()} of {len(sub)}; the rest never switched outside L)",
                   rasterized=True)  # fmt: skip
    ax.axvline(1, color="black", lw=0.8, ls="--")
    ax.axhline(1, color="black", lw=0.8, ls="--")
    if not narrow:
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"ratio_min / $c_m$   (min over switches outside L of dist$(p, M_{new})/\sqrt{\varphi_v}$)")
    ax.set_ylabel(r"final $\varphi_v / \delta_o^2$   (< 1: in L at t_end)")
    ax.set_title(f"{data.spec.name}: separation (13) at switches against the final potential", fontsize=10)
    ax.text(0.99, 0.01, "(13) held", transform=ax.transAxes, ha="right", va="bottom", fontsize=8)
    ax.legend(fontsize=7, loc="upper left", markerscale=3)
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
    ax.set_title(f"{data.spec.name}: switch counts", fontsize=10)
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
    ax.set_title(f"{data.spec.name}: time to enter the level set", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(folder / "t_enter.png", dpi=110)
    plt.close(fig)


def plot_all(data: Dataset, folder, heatmap_axes: tuple[str, str] | None = None) -> list[Path]:
    """Write every figure into `folder`; returns the paths written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    axes = heatmap_axes or data.spec.heatmap
    written = []
    if axes is not None:
        for column in axes:
            if column not in data.robots.columns:
                raise InvalidInputError(f"--heatmap {column}: not a column of the robots table")
        heatmap(data, axes[0], axes[1], folder / "heatmap.png")
        profile(data, axes[0], folder / "profile.png")
        written += [folder / "heatmap.png", folder / "profile.png"]
    phi_vs_ratio(data, folder / "phi_vs_ratio.png")
    distributions(data, folder)
    return [*written, folder / "phi_vs_ratio.png", folder / "n_switch.png", folder / "t_enter.png"]
