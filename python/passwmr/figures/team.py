"""Figures of team runs. `fig6(out_dir)` redraws the paper's Fig. 6 from the fig6 preset: the four
paths converging to a common point with a common heading, and the time series of ||p_e||,
||theta_e|| and sigma."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import ConnectionPatch, Rectangle

from ..team import presets
from ..team._result import TeamResult
from ..team._simulate import simulate_team
from ._style import ENTER, LEVEL, SWITCH, style

__all__ = ["fig6", "paths_figure", "series_figure"]

COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")


def _arrow(ax, x, y, theta, length, color, **kw):
    ax.annotate(
        "", xy=(x + length * np.cos(theta), y + length * np.sin(theta)), xytext=(x, y),
        arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.4, "shrinkA": 0, "shrinkB": 0, **kw},
    )  # fmt: skip


def paths_figure(result: TeamResult, team: int | None = None) -> Figure:
    """The (x, y) paths of one team's robots: the whole run, and a close-up of the end.

    Open circles and arrows: initial positions and headings; crosses: positions at the switches;
    filled dots and arrows: final positions and headings.
    """
    traj, summary = result.trajectory, result.summary
    if traj is None:
        raise ValueError("paths_figure needs a result run with record_every")
    team = int(summary["team"].iloc[0]) if team is None else team
    traj = traj[traj["team"] == team]
    row = summary[summary["team"] == team].iloc[0]
    switch_k = result.switches.loc[result.switches["team"] == team, "k"].to_numpy()
    robots = sorted(traj["robot"].unique())

    fig = Figure(figsize=(11, 5.2), layout="constrained")
    whole, close = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.35, 1]})
    finals, tails = [], []
    for r in robots:
        path = traj[traj["robot"] == r]
        color = COLORS[r % len(COLORS)]
        x, y, th, k = (path[c].to_numpy() for c in ("x", "y", "theta", "k"))
        whole.plot(x, y, color=color, lw=1.4, label=f"robot {r + 1}")
        whole.plot(x[0], y[0], "o", mfc="white", mec=color, ms=8, mew=1.6)
        _arrow(whole, x[0], y[0], th[0], 0.5, color)
        at = np.clip(np.searchsorted(k, switch_k), 0, k.size - 1)  # the sample at or after each switch
        whole.plot(x[at], y[at], "X", mfc=color, mec=SWITCH, ms=7, mew=0.6)
        whole.plot(x[-1], y[-1], "o", color=color, ms=5)
        tail = k >= (switch_k[-1] if switch_k.size else 0)
        close.plot(x[tail], y[tail], color=color, lw=1.2)
        close.plot(x[-1], y[-1], "o", color=color, ms=7)
        finals.append((x[-1], y[-1], th[-1], color))
        tails.append((x[tail], y[tail]))
    span = max(np.ptp([f[0] for f in finals]), np.ptp([f[1] for f in finals]), 1e-3)
    for x, y, th, color in finals:
        _arrow(close, x, y, th, 0.6 * span + 0.004, color)
    whole.set_aspect("equal", adjustable="datalim")
    whole.set_xlabel(r"$x$ [m]")
    whole.set_ylabel(r"$y$ [m]")
    whole.set_title(f"Paths of the {len(robots)} robots")
    whole.grid(alpha=0.3)
    tx, ty = np.concatenate([a for a, _ in tails]), np.concatenate([b for _, b in tails])
    cx, cy = (tx.min() + tx.max()) / 2, (ty.min() + ty.max()) / 2
    half = 0.6 * max(np.ptp(tx), np.ptp(ty), 2.5 * span) + 0.005
    close.set_xlim(cx - half, cx + half)
    close.set_ylim(cy - half, cy + half)
    close.set_aspect("equal")
    close.set_xlabel(r"$x$ [m]")
    close.set_ylabel(r"$y$ [m]")
    # the close-up's region on the whole run, joined to the close-up's corners
    whole.add_patch(Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ec="black", lw=1.0,
                              zorder=10))  # fmt: skip
    for (xa, ya), (xb, yb) in (((cx + half, cy + half), (0, 1)), ((cx + half, cy - half), (0, 0))):
        fig.add_artist(ConnectionPatch((xa, ya), (xb, yb), coordsA=whole.transData, coordsB=close.transAxes,
                                       color="0.45", lw=0.7, ls="--"))  # fmt: skip
    gray = "0.35"
    whole.legend(
        handles=[
            *whole.get_legend_handles_labels()[0],
            Line2D([], [], ls="", marker="o", mfc="white", mec=gray, ms=8, mew=1.6, label="start"),
            Line2D([], [], ls="", marker=r"$\rightarrow$", color=gray, ms=14, label="initial heading"),
            Line2D([], [], ls="", marker="X", mfc=gray, mec=SWITCH, ms=7, mew=0.6, label="at a switch"),
            Line2D([], [], ls="", marker="o", color=gray, ms=5, label="end"),
            Rectangle((0, 0), 1, 1, fill=False, ec="black", lw=1.0, label="region of the close-up"),
        ],
        loc="best", fontsize=8.5,
    )  # fmt: skip
    t_last = row["t_last_switch"] if np.isfinite(row["t_last_switch"]) else 0.0
    close.set_title(f"Close-up from the last switch (t = {t_last:.1f} s) to t = {traj['t'].max():g} s")
    close.grid(alpha=0.3)
    close.legend(
        handles=[
            Line2D([], [], ls="", marker="o", color=gray, ms=7, label="final position"),
            Line2D([], [], ls="", marker=r"$\rightarrow$", color=gray, ms=14, label="final heading"),
        ],
        loc="lower right", fontsize=8.5,
    )  # fmt: skip
    bound = np.sqrt(2 / row["k_v"]) * row["delta_o"]
    close.text(
        0.03, 0.97,
        f"$t$ = {traj['t'].max():g} s\n"
        f"$\\|p_e\\|$ = {row['p_e_norm']:.2g}  (level set: $\\leq$ {bound:.2g})\n"
        f"$\\|\\theta_e\\|$ = {row['theta_e_norm']:.1e}\nheadings \u2192 $\\theta_1$ = {row['theta1']:g}",
        transform=close.transAxes, va="top", fontsize=9,
        bbox={"boxstyle": "round", "fc": "white", "ec": "0.7"},
    )  # fmt: skip
    return fig


def series_figure(result: TeamResult, team: int | None = None) -> Figure:
    """||p_e||, ||theta_e|| and sigma against time for one team, switches marked."""
    series, summary = result.team_trajectory, result.summary
    if series is None:
        raise ValueError("series_figure needs a result run with record_every")
    team = int(summary["team"].iloc[0]) if team is None else team
    series = series[series["team"] == team]
    row = summary[summary["team"] == team].iloc[0]
    switches = result.switches.loc[result.switches["team"] == team, "t"].to_numpy()
    t = series["t"].to_numpy()

    fig = Figure(figsize=(9, 7), layout="constrained")
    pe, te, sg = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [2, 2, 1]})
    bound = np.sqrt(2 / row["k_v"]) * row["delta_o"]  # ||p_e|| at phi_bar_v = delta_o^2 (chain)
    pe.semilogy(t, series["p_e_norm"], color="#1f77b4", lw=1.5, label=r"$\|p_e\|$")
    if _is_chain(row, series):
        label = rf"level set: $\sqrt{{2/k_v}}\,\delta_o$ = {bound:.3g}"
        pe.axhline(bound, color=LEVEL, ls="--", lw=1, label=label)
    theta_e = np.maximum(series["theta_e_norm"], 1e-16)  # exact zeros have no place on a log axis
    te.semilogy(t, theta_e, color="#d62728", lw=1.5, label=r"$\|\theta_e\|$")
    sg.step(t, series["sigma"], where="post", color="k", lw=1.5)
    for ax in (pe, te, sg):
        for ts in switches:
            ax.axvline(ts, color=SWITCH, lw=0.6, ls=":")
        ax.grid(alpha=0.3)
    if np.isfinite(row["t_enter"]):
        label = f"enters the level set, t = {row['t_enter']:.2f} s"
        pe.axvline(row["t_enter"], color=ENTER, lw=1.2, label=label)
    pe.set_ylabel(r"$\|p_e\|$ [m]")
    pe.legend(loc="upper right", fontsize=9)
    title = f"A team of {int(row['n'])} robots: {int(row['n_switch'])} switches (dotted)"
    if row["n_switch_inside"] == 1 and np.isfinite(row["t_enter"]):
        title += ", the last inside the level set to correct the heading"
    pe.set_title(title)
    te.set_ylabel(r"$\|\theta_e\|$ [rad]")
    te.legend(loc="upper right", fontsize=9)
    sg.set_yticks([1, 2])
    sg.set_ylim(0.7, 2.3)
    sg.set_ylabel(r"$\sigma$")
    sg.set_xlabel(r"$t$ [s]")
    return fig


def _is_chain(row, series) -> bool:
    """The dashed bound is the level set only where phi_bar_v = k_v/2 ||p_e||^2 (the chain)."""
    ratio = series["phi_v"] / (row["k_v"] / 2 * series["p_e_norm"] ** 2)
    return bool(np.allclose(ratio[series["p_e_norm"] > 0], 1.0))


def fig6(out_dir) -> list[Path]:
    """Run the fig6 preset and write fig6_paths.png and fig6_series.png into out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = presets.fig6()
    result = simulate_team(p.robots, **p.settings)
    written = []
    with style():  # the look of the project's other figures (passwmr.figures)
        for name, draw in (("fig6_paths.png", paths_figure), ("fig6_series.png", series_figure)):
            path = out / name
            draw(result).savefig(path)
            written.append(path)
    return written
