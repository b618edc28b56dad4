"""The (x, y) plane as in Figs. 2-3: submanifolds M_1, M_2 with their strips, the level set, the path
coloured by time, and the switching points numbered t_1, t_2, ...; an inset zooms on the level set."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle, Polygon
from matplotlib.ticker import MaxNLocator

from . import _style


def alpha_delta_o(robot) -> float:
    """The radius alpha delta_o of L = {phi_v <= delta_o^2}, alpha = sqrt(2/k_v) (Fig. 3)."""
    return math.sqrt(2.0 / robot["k_v"]) * robot["delta_o"]


def same_line(theta_a: float, theta_b: float) -> bool:
    """Whether the normals at theta_a and theta_b give one line (M_1 = M_2, as in Fig. 5)."""
    return abs(math.sin(theta_a - theta_b)) < 1e-12


def draw_line(ax, robot, theta, *, color, label, half_length=50.0, strip=True, **kw):
    """The line {(x - x_d) cos theta + (y - y_d) sin theta = 0} and its strip of half-width delta_m."""
    c = np.array([robot["x_d"], robot["y_d"]])
    normal = np.array([math.cos(theta), math.sin(theta)])
    along = np.array([-normal[1], normal[0]]) * half_length
    ends = np.array([c - along, c + along])
    ax.plot(ends[:, 0], ends[:, 1], color=color, lw=kw.pop("lw", 0.9), label=label, zorder=2, **kw)
    if strip:
        dm = normal * robot["delta_m"]
        band = [c - along - dm, c + along - dm, c + along + dm, c - along + dm]
        ax.add_patch(Polygon(band, closed=True, color=color, alpha=0.18, lw=0, zorder=1))


def draw_submanifolds(ax, robot, *, labels=True):
    """M_1 and M_2 (a single line when they coincide) with their strips."""
    t1, t2 = robot["theta1"], robot["theta2"]
    if same_line(t1, t2):
        draw_line(ax, robot, t1, color=_style.M1, label=r"$\mathcal{M}_1=\mathcal{M}_2$" if labels else None)
        return
    draw_line(ax, robot, t1, color=_style.M1, label=r"$\mathcal{M}_1$ and its strip" if labels else None)
    draw_line(ax, robot, t2, color=_style.M2, label=r"$\mathcal{M}_2$ and its strip" if labels else None)


def draw_level_set(ax, robot, *, label=True):
    r = alpha_delta_o(robot)
    text = rf"$\mathcal{{L}}_{{\delta_o^2}}$ (radius $\alpha\delta_o$ = {r:g})" if label else None
    ax.add_patch(Circle((robot["x_d"], robot["y_d"]), r, facecolor=_style.LEVEL, alpha=0.12, lw=0, zorder=1))
    ax.add_patch(Circle((robot["x_d"], robot["y_d"]), r, fill=False, edgecolor=_style.LEVEL, lw=1.0,
                        label=text, zorder=3))  # fmt: skip


def draw_path(ax, traj, *, t_max=None, lw=1.3):
    """The (x, y) path as a line coloured by time; returns the mappable for a colour bar."""
    xy = np.column_stack([traj["x"], traj["y"]])
    segments = np.stack([xy[:-1], xy[1:]], axis=1)
    t = traj["t"].to_numpy()
    lc = LineCollection(segments, cmap=_style.PATH, lw=lw, zorder=4, capstyle="round")
    lc.set_array(t[:-1])
    lc.set_clim(0.0, t_max if t_max is not None else t[-1])
    ax.add_collection(lc)
    ax.plot(xy[0, 0], xy[0, 1], "o", ms=5, mfc="white", mec="black", mew=0.9, zorder=6, label="start")
    return lc


def _label_offsets(switches, robot, traj, points=7.0):
    """Offsets (points) of the switch numbers: along the normal of the submanifold the robot sits on,
    on the side away from the bulk of the path."""
    centre = np.array([traj["x"].mean() - robot["x_d"], traj["y"].mean() - robot["y_d"]])
    offsets = []
    for sigma_new in switches["sigma"]:
        theta_old = robot["theta1"] if sigma_new == 2 else robot["theta2"]
        normal = np.array([math.cos(theta_old), math.sin(theta_old)])
        side = -1.0 if normal @ centre > 0 else 1.0
        offsets.append(side * points * normal)
    return offsets


def draw_switches(ax, switches, robot, traj, *, keep=None, gap=11.0, fontsize=6.5, ms=3.2, label=True):
    """Switching points as dots, numbered with their ordinal i (t_i of the paper).

    All are drawn; a number is written where keep(x, y) holds and it would sit at least `gap` points
    from every number already written (in order of i), so crowded ones near the goal stay legible.
    Call after the axes limits are final."""
    ax.plot(switches["x"], switches["y"], "o", ms=ms, color=_style.SWITCH, zorder=7, mec="white", mew=0.4,
            label="switching points $t_i$" if label else None)  # fmt: skip
    points_per_pixel = 72.0 / ax.figure.dpi
    written: list[np.ndarray] = []
    offsets = _label_offsets(switches, robot, traj)
    for (i, x, y), off in zip(switches[["i", "x", "y"]].itertuples(index=False), offsets, strict=True):
        if keep is not None and not keep(x, y):
            continue
        at = ax.transData.transform((x, y)) * points_per_pixel + off
        if any(np.hypot(*(at - w)) < gap for w in written):
            continue
        written.append(at)
        ax.annotate(str(i), (x, y), xytext=tuple(off), textcoords="offset points", fontsize=fontsize,
                    ha="center", va="center", zorder=8, color=_style.SWITCH)  # fmt: skip


def zoom(ax, box, *, bounds=(0.58, 0.05, 0.4, 0.4)):
    """An inset of `ax` showing `box` = (x0, x1, y0, y1), with the usual connector lines."""
    inset = ax.inset_axes(list(bounds))
    inset.set_xlim(box[0], box[1])
    inset.set_ylim(box[2], box[3])
    inset.set_aspect("equal", adjustable="box")
    inset.tick_params(labelsize=6.5, labelleft=False, labelright=True)
    inset.xaxis.set_major_locator(MaxNLocator(4))
    inset.yaxis.set_major_locator(MaxNLocator(5))
    inset.grid(True)
    ax.indicate_inset_zoom(inset, edgecolor="0.45", lw=0.7)
    return inset


def finish(ax, limits, *, title=None):
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("$x$ [m]")
    ax.set_ylabel("$y$ [m]")
    if title:
        ax.set_title(title)
