"""Figures of any Result: one robot's path and time series in the style of the paper's figures, and
quantile bands of a trajectory over many robots (as DifferentialEquations.jl's EnsembleSummary).

    r = passwmr.simulate(robots, record_every=10)
    passwmr.plot.path(r, 3)              # robot 3 (its row in `robots`): the (x, y) plane
    passwmr.plot.series(r, 3)            # theta, phi_v, kappa_v and sigma against t
    passwmr.plot.quantiles(r, "phi")     # median and 5-95 %, 25-75 % bands of phi_v over the robots

Each returns a matplotlib Figure (shown by a notebook, saved with `fig.savefig("x.png")`). A
TeamResult gives the team figures of Fig. 6 (`path(team_result, team)`, `series(team_result, team)`).
The plots need the trajectory: run with `record_every` (every 5-20 steps gives smooth curves).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ._result import turning
from .errors import InvalidInputError
from .figures import _style, plane
from .figures.series import plot_series

if TYPE_CHECKING:
    import numpy.typing as npt
    from matplotlib.axes import Axes

    from ._types import AnyResult

__all__ = ["path", "quantiles", "series"]

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
_LOG = ("phi", "kappa_v", "phi_v", "p_e_norm", "theta_e_norm", "rho")  # spans decades: a log axis


def _trajectory(result, who: str) -> pd.DataFrame:
    traj = getattr(result, "trajectory", None)
    if traj is None:
        raise InvalidInputError(f"{who}: the result has no trajectory; run it with record_every=N (e.g. 10)")
    return traj


def _is_team(result) -> bool:
    return hasattr(result, "team_trajectory")


def _robot(result, robot: int, who: str) -> tuple[pd.Series, pd.DataFrame, pd.DataFrame]:
    """The robot's summary row, trajectory and switch log."""
    n = len(result.summary)
    if not 0 <= robot < n:
        raise InvalidInputError(f"{who}: robot = {robot}: the result has robots 0..{n - 1}")
    traj = _trajectory(result, who)
    row = result.summary.iloc[robot]
    mine = traj[traj["robot"].to_numpy() == robot].reset_index(drop=True)
    switches = getattr(result, "switches", None)
    if switches is None:  # the rotating design has no switch log
        switches = traj.iloc[:0]
    else:
        switches = switches[switches["robot"].to_numpy() == robot].reset_index(drop=True)
    return row, mine, switches


def _title(row, robot: int, switches: pd.DataFrame) -> str:
    kept = "" if len(switches) == row["n_switch"] else f" ({len(switches)} logged)"
    status = "" if row["status"] == "ok" else f", {row['status']}"
    return f"Robot {robot}: {int(row['n_switch'])} switches{kept}{status}"


def path(result: AnyResult, robot: int = 0, *, inset: bool | None = None, title: str | None = None) -> Figure:
    """The (x, y) plane of one robot, as Figs. 4-5: M_1, M_2 and their strips, the level set L,
    the path coloured by time, the numbered switching points and the entry into L.

    Parameters
    ----------
    result : Result or TeamResult
        Run with ``record_every``. For a TeamResult, `robot` is the team id and the figure is
        that of Fig. 6 (every robot's path and a close-up of the end).
    robot : int, default 0
        The robot's row in the input table (as in ``result.summary``).
    inset : bool or None, default None
        Add an inset zoomed on L; None: when the path reaches more than 6 radii of L away.
    title : str or None
        Default: the robot, its switch count and its status.
    """
    if _is_team(result):
        from .figures.team import paths_figure

        with _style.style():
            return paths_figure(result, robot)
    row, traj, switches = _robot(result, robot, "passwmr.plot.path")
    radius = plane.alpha_delta_o(row)
    gx, gy = row["x_d"], row["y_d"]
    x, y = traj["x"].to_numpy(), traj["y"].to_numpy()
    finite = np.isfinite(x) & np.isfinite(y)
    lo_x, hi_x = min(x[finite].min(), gx - radius), max(x[finite].max(), gx + radius)
    lo_y, hi_y = min(y[finite].min(), gy - radius), max(y[finite].max(), gy + radius)
    pad = 0.08 * max(hi_x - lo_x, hi_y - lo_y)
    limits = (lo_x - pad, hi_x + pad, lo_y - pad, hi_y + pad)
    far = np.hypot(x[finite] - gx, y[finite] - gy).max() > 6 * radius
    with _style.style():
        fig = Figure(figsize=(6.4, 6.0), layout="constrained")
        ax = fig.subplots()
        plane.finish(ax, limits, title=title or _title(row, robot, switches))
        targets = [(ax, True)]
        box = (gx - 2.5 * radius, gx + 2.5 * radius, gy - 2.5 * radius, gy + 2.5 * radius)
        if (far and inset is None) or inset:
            corner = _emptiest_corner(x[finite], y[finite], limits)
            targets.append((plane.zoom(ax, box, bounds=corner), False))
        fig.canvas.draw()  # final limits, so that the switch numbers can be spaced in points
        inside = None
        if len(targets) > 1:
            inside = lambda px, py: box[0] <= px <= box[1] and box[2] <= py <= box[3]  # noqa: E731
        for target, main in targets:
            plane.draw_submanifolds(target, row, labels=main)
            plane.draw_level_set(target, row, label=main)
            lc = plane.draw_path(target, traj, lw=1.3 if main else 1.1)
            if len(switches):
                keep = (lambda px, py: not inside(px, py)) if main and inside else inside
                plane.draw_switches(target, switches, row, traj, keep=keep, label=main)
            if math.isfinite(row["t_enter"]):
                at = traj.loc[(traj["t"] - row["t_enter"]).abs().idxmin()]
                label = rf"enters $\mathcal{{L}}$ ($t$ = {row['t_enter']:.2f} s)" if main else None
                target.plot(at["x"], at["y"], "D", ms=5, color=_style.ENTER, mec="black", mew=0.5, zorder=9,
                            label=label)  # fmt: skip
            if main:
                fig.colorbar(lc, ax=ax, fraction=0.035, pad=0.02).set_label("$t$ [s]")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=3, fontsize=7.5)
    return fig


def _emptiest_corner(x, y, limits, size: float = 0.37) -> tuple[float, float, float, float]:
    """Inset bounds (axes fractions) in the corner the path crosses least."""
    fx = (x - limits[0]) / (limits[1] - limits[0])
    fy = (y - limits[2]) / (limits[3] - limits[2])
    corners = [(a, b) for b in (0.04, 1 - size - 0.04) for a in (1 - size - 0.03, 0.03)]
    counts = [np.count_nonzero((fx >= a) & (fx <= a + size) & (fy >= b) & (fy <= b + size))
              for a, b in corners]  # fmt: skip
    a, b = corners[int(np.argmin(counts))]
    return (a, b, size, size)


def series(result: AnyResult, robot: int = 0, *, title: str | None = None) -> Figure:
    """One robot's time series, as Figs. 4-5: theta, phi_v (with delta_o^2), kappa_v (with the
    bound of condition 1)) and sigma, the switching times and the entry into L marked.

    Parameters
    ----------
    result : Result or TeamResult
        Run with ``record_every``. For a TeamResult, `robot` is the team id and the figure shows
        ||p_e||, ||theta_e|| and sigma (Fig. 6).
    robot : int, default 0
        The robot's row in the input table.
    title : str or None
        Default: the robot, its switch count and its status.
    """
    if _is_team(result):
        from .figures.team import series_figure

        with _style.style():
            return series_figure(result, robot)
    row, traj, switches = _robot(result, robot, "passwmr.plot.series")
    with _style.style():
        title = title or _title(row, robot, switches)
        return plot_series(traj, switches, row, t_enter=row["t_enter"], kappa_max=row.get("kappa_max"),
                           title=title, rotating=turning(traj))  # fmt: skip


def quantiles(result: AnyResult, column: str = "phi", *, q: Sequence[float] = QUANTILES,
              robots: npt.ArrayLike | None = None, log: bool | None = None,
              ax: Axes | None = None) -> Figure:  # fmt: skip
    """Quantile bands of a trajectory column over the robots at every recorded time: the median as a
    line and each pair (q[i], q[-1-i]) as a band, as DifferentialEquations.jl's EnsembleSummary.

    Parameters
    ----------
    result : Result or TeamResult
        Run with ``record_every`` (a TeamResult: the columns of ``team_trajectory``, over teams).
    column : str, default "phi"
        A trajectory column (x, y, theta, v, w, sigma, phi, kappa_v; for teams p_e_norm,
        theta_e_norm, phi_v, ...), or "rho", the distance to the goal [m].
    q : sequence of float, default (0.05, 0.25, 0.5, 0.75, 0.95)
        Quantiles, symmetric about the median.
    robots : array of int or None
        The robots (rows) to include; None: all. A robot that diverged counts until it stops.
    log : bool or None
        A log y axis; None: for phi, kappa_v, rho and the team norms.
    ax : matplotlib Axes or None
        Draw into these axes (their figure is returned) instead of a new figure.
    """
    q = sorted(float(v) for v in q)
    if not q or q[0] < 0 or q[-1] > 1:
        raise InvalidInputError(f"q = {q}: quantiles must lie in [0, 1]")
    team = _is_team(result)
    traj = result.team_trajectory if team else _trajectory(result, "passwmr.plot.quantiles")
    if traj is None:
        raise InvalidInputError("passwmr.plot.quantiles: no team_trajectory; run it with record_every=N")
    who = "team" if team else "robot"
    if robots is not None:
        traj = traj[np.isin(traj[who].to_numpy(), np.asarray(robots))]
    values = _column(traj, result.summary, column, who)
    table = pd.DataFrame({"t": traj["t"].to_numpy(), who: traj[who].to_numpy(), "v": values})
    grid = table.pivot(index="t", columns=who, values="v")  # time x robot; NaN after a robot stops
    t = grid.index.to_numpy()
    with np.errstate(all="ignore"):
        bands = np.nanquantile(grid.to_numpy(dtype=float), q, axis=1)
    log = column in _LOG if log is None else log
    n = grid.shape[1]
    with _style.style():
        if ax is None:
            fig = Figure(figsize=(6.4, 3.6), layout="constrained")
            ax = fig.subplots()
        fig = ax.figure
        for i in range(len(q) // 2):
            lo, hi = bands[i], bands[-1 - i]
            ax.fill_between(t, lo, hi, color="#1f5fa8", alpha=0.18 + 0.12 * i, lw=0,
                            label=f"{q[i]:.0%}-{q[-1 - i]:.0%}")  # fmt: skip
        if len(q) % 2:
            ax.plot(t, bands[len(q) // 2], color="black", lw=1.2, label=f"{q[len(q) // 2]:.0%} (median)")
        if log:
            ax.set_yscale("log")
        ax.set_xlabel("$t$ [s]")
        ax.set_ylabel(_LABELS.get(column, column))
        ax.set_xlim(t[0], t[-1])
        ax.set_title(f"{column} over {n} {who}s: quantiles at each recorded time")
        ax.legend(loc="best", fontsize=8)
    return fig


_LABELS = {
    "phi": r"$\varphi_v$ [J]", "kappa_v": r"$\kappa_v$ [J]", "x": "$x$ [m]", "y": "$y$ [m]",
    "theta": r"$\theta$ [rad]", "v": "$v$ [m/s]", "w": r"$w$ [rad/s]", "sigma": r"$\sigma$",
    "rho": r"$\rho = |p - p_d|$ [m]", "p_e_norm": r"$\|p_e\|$ [m]", "theta_e_norm": r"$\|\theta_e\|$ [rad]",
    "phi_v": r"$\bar\varphi_v$ [J]", "phi_w": r"$\bar\varphi_w$",
}  # fmt: skip


def _column(traj: pd.DataFrame, summary: pd.DataFrame, column: str, who: str) -> np.ndarray:
    if column in traj:
        return traj[column].to_numpy(dtype=float)
    if column == "rho" and who == "robot":
        rows = traj["robot"].to_numpy()
        return np.hypot(traj["x"].to_numpy() - summary["x_d"].to_numpy()[rows],
                        traj["y"].to_numpy() - summary["y_d"].to_numpy()[rows])  # fmt: skip
    raise InvalidInputError(
        f"column = {column!r}: not a trajectory column; the columns are {', '.join(traj.columns)}"
        + (", rho" if who == "robot" else "")
    )
