"""The figures of each preset: run it, then draw the (x, y) plane and the time series."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize

from .. import presets
from .._result import turning
from . import _style, plane
from .series import plot_series

RECORD_EVERY = 5  # trajectory rows every 5 ms: smooth curves, a few thousand points


@dataclass(frozen=True)
class Layout:
    """Where things go in the (x, y) figure of one preset."""

    limits: tuple[float, float, float, float]  # x0, x1, y0, y1 of the main axes
    box: tuple[float, float, float, float]  # the zoomed region
    inset: tuple[float, float, float, float]  # the inset, in axes fractions
    size: tuple[float, float] = (6.6, 6.2)


LAYOUTS = {
    "fig4": Layout(
        limits=(-1.1, 1.05, -0.32, 1.1), box=(-0.13, 0.025, -0.025, 0.13), inset=(0.53, 0.05, 0.42, 0.56)
    ),
    "fig5": Layout(
        limits=(-1.15, 1.15, -0.95, 1.15), box=(-0.17, 0.17, -0.05, 0.15), inset=(0.3, 0.025, 0.4, 0.31)
    ),
    "rotating": Layout(
        limits=(-1.15, 1.55, -1.12, 1.12), box=(-0.12, 0.12, -0.12, 0.12), inset=(0.66, 0.03, 0.33, 0.33)
    ),
}


def _inside(box):
    return lambda x, y: box[0] <= x <= box[1] and box[2] <= y <= box[3]


def plot_plane(preset, result, layout: Layout, *, title):
    """The path figure: entities, path, numbered switching points, and an inset on the level set."""
    robot, traj = preset.robots, result.trajectory
    switches = getattr(result, "switches", None)
    s = result.summary.iloc[0]
    fig, ax = plt.subplots(figsize=layout.size)
    plane.finish(ax, layout.limits, title=title)
    inset = plane.zoom(ax, layout.box, bounds=layout.inset)
    clock = ScalarMappable(Normalize(0.0, traj["t"].iloc[-1]), _style.PATH)
    fig.colorbar(clock, ax=ax, fraction=0.035, pad=0.02).set_label("$t$ [s]")
    fig.canvas.draw()  # final layout, so that the switch numbers can be spaced in points
    in_box = _inside(layout.box)
    rotating = turning(traj)
    for target, main in ((ax, True), (inset, False)):
        if rotating:  # only theta_1 is a target: its line is where the robot comes to rest
            plane.draw_line(
                target,
                robot,
                robot["theta1"],
                color=_style.M1,
                label=r"$\mathcal{M}_1$ ($\theta_1$) and its strip" if main else None,
            )
        else:
            plane.draw_submanifolds(target, robot, labels=main)
        plane.draw_level_set(target, robot, label=main)
        plane.draw_path(target, traj, lw=1.3 if main else 1.1)
        if switches is not None and len(switches):
            keep = (lambda x, y: not in_box(x, y)) if main else in_box
            plane.draw_switches(target, switches, robot, traj, keep=keep, label=main,
                                fontsize=6.5 if main else 7, ms=3.2 if main else 4)  # fmt: skip
        if math.isfinite(s["t_enter"]):
            at = traj.loc[(traj["t"] - s["t_enter"]).abs().idxmin()]
            target.plot(at["x"], at["y"], "D", ms=4.5 if main else 5.5, color=_style.ENTER, mec="black",
                        mew=0.5, zorder=9, label=rf"enters $\mathcal{{L}}$ ($t$ = {s['t_enter']:.2f} s)"
                        if main else None)  # fmt: skip
        if rotating and math.isfinite(s["t_stop"]):
            at = traj.loc[(traj["t"] - s["t_stop"]).abs().idxmin()]
            label = rf"$\theta_{{ref}}$ halts ($t$ = {s['t_stop']:.2f} s)" if main else None
            target.plot(
                at["x"],
                at["y"],
                "s",
                ms=4.5 if main else 5.5,
                color=_style.REF,
                mec="black",
                mew=0.5,
                zorder=9,
                label=label,
            )
        if rotating and main:  # the line the robot tracks is that of theta(t) (Sec. IV)
            at = traj.loc[(traj["t"] - s["t_enter"]).abs().idxmin()]
            plane.draw_line(target, robot, at["theta"], color=_style.REF, strip=False, ls="--", lw=0.8,
                            label=r"$\mathcal{M}_{\theta(t)}$ as it enters $\mathcal{L}$")  # fmt: skip
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=7.5)
    return fig


def _title(name, s):
    if name == "rotating":
        turns = (s["theta_ref"] - s["theta1"]) / (2 * math.pi)
        return (rf"Rotating submanifold: $\theta_{{ref}}$ turns {turns:.0f} times at "
                rf"$\omega_r$ = {s['omega_r']:.2f} rad/s, no switch")  # fmt: skip
    fig = {"fig4": "Fig. 4", "fig5": "Fig. 5"}[name]
    angles = {"fig4": r"$\theta_1=0,\ \theta_2=\pi/2$", "fig5": r"$\theta_1=-\pi/2,\ \theta_2=\pi/2$"}[name]
    return f"{fig}: {angles}, {s['n_switch']} switches"


def render_preset(name: str, out: Path) -> list[Path]:
    """<name>_path.png and <name>_series.png for the preset `name`."""
    preset = presets.get(name)
    result = preset.run(record_every=RECORD_EVERY)
    s = result.summary.iloc[0]
    title = _title(name, s)
    with _style.style():
        fig = plot_plane(preset, result, LAYOUTS[name], title=title)
        paths = [_style.save(fig, out / f"{name}_path.png")]
        switches = getattr(result, "switches", result.trajectory.iloc[:0])
        fig = plot_series(result.trajectory, switches, preset.robots, t_enter=s["t_enter"],
                          kappa_max=s.get("kappa_max"), title=title, rotating=name == "rotating")  # fmt: skip
        paths.append(_style.save(fig, out / f"{name}_series.png"))
    return paths
