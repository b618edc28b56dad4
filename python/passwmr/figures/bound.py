"""Fig. 3 and the bound (15): c_m <= alpha [sin(psi_o - dpsi) - sin dpsi], sin dpsi = delta_m/(alpha delta_o).

(a) the geometry of Fig. 3 (delta_m exaggerated); (b) c_m/alpha against delta_m/(alpha delta_o) for
several angles psi_o between M_1 and M_2, with the minimum of dist((x, y), strip of M_2)/sqrt(phi_v)
over the strip of M_1 outside L found by brute force (it lies on the curves: (15) is attained where
the strip's edge meets the circle); (c) the map over both, with the presets.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Arc, Circle, Polygon

from .. import presets
from .._bounds import cm_bound
from . import _style

PSI_O = (math.pi / 12, math.pi / 6, math.pi / 4, math.pi / 3, 5 * math.pi / 12, math.pi / 2)


def brute_force_ratio(psi_o: float, s: float, n: int = 401) -> float:
    """min over (x, y) in strip(M_1) - L of alpha dist((x, y), strip(M_2)) / sqrt(phi_v), alpha = delta_o = 1.

    M_1 is the x-axis and M_2 the line at angle psi_o; the strips have half-width s."""
    y = np.linspace(-s, s, 41)[:, None]
    r = np.geomspace(1.0, 30.0, n)[None, :]  # |(x, y)| from the circle outwards
    x = np.sqrt(np.maximum(r**2 - y**2, 0.0))
    best = math.inf
    for sign in (1.0, -1.0):
        line = np.abs(sign * x * math.sin(psi_o) - y * math.cos(psi_o))
        best = min(best, float((np.maximum(line - s, 0.0) / np.hypot(x, y)).min()))
    return best


def _strip(ax, angle, half_width, colour, length=3.0):
    d = np.array([math.cos(angle), math.sin(angle)])
    nrm = np.array([-d[1], d[0]]) * half_width
    ax.add_patch(Polygon([-length * d - nrm, length * d - nrm, length * d + nrm, -length * d + nrm],
                         color=colour, alpha=0.18, lw=0))  # fmt: skip
    ax.plot([-length * d[0], length * d[0]], [-length * d[1], length * d[1]], color=colour, lw=0.9)


def draw_geometry(ax, psi_o=0.9, s=0.16, x=1.75):
    """Fig. 3 with alpha delta_o = 1: the strips, L, the corner (x, delta_m), D(x), psi(x), dpsi."""
    _strip(ax, 0.0, s, _style.M1)
    _strip(ax, psi_o, s, _style.M2)
    ax.add_patch(Circle((0, 0), 1.0, facecolor=_style.LEVEL, alpha=0.1, edgecolor=_style.LEVEL, lw=1.0))
    dpsi = math.asin(s)
    p = np.array([x, s])
    d2 = np.array([math.cos(psi_o), math.sin(psi_o)])
    n2 = np.array([math.sin(psi_o), -math.cos(psi_o)])  # unit normal of M_2, towards p
    foot = p - (p @ n2 - s) * n2  # nearest point of the strip of M_2
    ax.plot(*zip((0, 0), p, strict=True), color="0.35", lw=0.8, ls="--")
    ax.plot(*zip(p, foot, strict=True), color="black", lw=1.2)
    ax.plot(*p, "o", ms=4, color="black")
    ax.text(*(0.5 * (p + foot) + 0.06 * d2), "$D(x)$", fontsize=9, ha="left")
    ax.text(p[0] + 0.05, p[1] - 0.02, r"$(x,\delta_m)$", fontsize=8.5, va="top")
    psi_x = math.degrees(psi_o - math.atan2(s, x))
    base = math.degrees(math.atan2(s, x))
    ax.add_patch(Arc((0, 0), 1.3, 1.3, theta1=base, theta2=base + psi_x, color="black", lw=0.8))
    ax.text(0.72 * math.cos(math.radians(base + psi_x / 2)), 0.72 * math.sin(math.radians(base + psi_x / 2)),
            r"$\psi(x)$", fontsize=8.5)  # fmt: skip
    ax.add_patch(Arc((0, 0), 2.6, 2.6, theta1=0, theta2=math.degrees(psi_o), color=_style.M2, lw=0.8))
    ax.text(1.34 * math.cos(psi_o * 0.72), 1.34 * math.sin(psi_o * 0.72), r"$\psi_o$", color=_style.M2)
    corner = np.array([math.cos(dpsi), s])
    ax.plot(*zip((0, 0), corner, strict=True), color=_style.LEVEL, lw=0.8)
    ax.text(1.03, -0.04, r"$\delta\psi$", color=_style.LEVEL, fontsize=8.5, va="top")
    ax.annotate("", xy=(-1.3, s), xytext=(-1.3, 0), arrowprops={"arrowstyle": "<->", "lw": 0.7,
                "shrinkA": 0, "shrinkB": 0})  # fmt: skip
    ax.text(-1.36, s + 0.08, r"$\delta_m$", fontsize=8.5, ha="center", va="bottom")
    ax.plot([0, 0.5], [0, -math.sqrt(0.75)], color=_style.LEVEL, lw=0.7)
    ax.text(0.3, -0.52, r"$\alpha\delta_o$", color=_style.LEVEL, fontsize=8.5)
    ax.text(2.05, 0.2, r"$\bar{\mathcal{M}}_1$", color=_style.M1)
    ax.text(1.87 * math.cos(psi_o), 1.7 * math.sin(psi_o) + 0.05, r"$\bar{\mathcal{M}}_2$", color=_style.M2)
    ax.set_xlim(-1.8, 2.4)
    ax.set_ylim(-1.15, 2.0)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)
    ax.set_title("(a) Fig. 3 ($\\delta_m$ exaggerated)")


def draw_curves(ax, marks):
    s = np.linspace(0.0, 0.999, 400)
    colours = plt.get_cmap("plasma")(np.linspace(0.05, 0.85, len(PSI_O)))
    for psi, colour in zip(PSI_O, colours, strict=True):
        ratio = cm_bound(2.0, 0.0, psi, 1.0, s)  # alpha = delta_o = 1
        label = rf"$\psi_o$ = {math.degrees(psi):.0f}°"
        ax.plot(s, np.where(ratio > 0, ratio, np.nan), color=colour, label=label)
        probe = np.linspace(0.05, 0.95, 7)
        found = np.array([brute_force_ratio(psi, v) for v in probe])
        ax.plot(probe[found > 0], found[found > 0], "o", ms=3.5, mfc="none", mec=colour, mew=0.9)
    for label, s_at, value in marks:
        ax.plot(s_at, value, "*", ms=11, color="white", mec="black", mew=0.8)
        ax.annotate(label, (s_at, value), xytext=(8, 4), textcoords="offset points", fontsize=8)
    ax.plot([], [], "o", ms=3.5, mfc="none", mec="0.3", label="brute-force min")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel(r"$\delta_m/(\alpha\delta_o)=\sin\delta\psi$")
    ax.set_ylabel(r"$c_m/\alpha$ (15)")
    ax.set_title(r"(b) the bound (15) on $c_m$")
    ax.legend(loc="upper right", fontsize=7, ncol=2)


def draw_map(fig, ax, marks):
    s, psi = np.meshgrid(np.linspace(0.0, 0.999, 300), np.linspace(0.0, math.pi / 2, 300))
    ratio = cm_bound(2.0, 0.0, psi, 1.0, s)
    shown = np.where(ratio > 0, ratio, np.nan)
    mesh = ax.contourf(s, np.degrees(psi), shown, levels=np.linspace(0, 1, 11), cmap="YlGnBu")
    ax.contour(s, np.degrees(psi), shown, levels=[0.25, 0.5, 0.75], colors="0.25", linewidths=0.5)
    edge = np.linspace(0, 0.999, 200)
    ax.plot(edge, np.degrees(2 * np.arcsin(edge)), color=_style.M2, lw=1.0,
            label="$\\psi_o=2\\delta\\psi$: (15) gives\nno $c_m>0$ below")  # fmt: skip
    for label, s_at, value in marks:
        ax.plot(s_at, value, "*", ms=11, color="white", mec="black", mew=0.8)
        ax.annotate(label, (s_at, value), xytext=(8, 5 if value < 45 else -10), textcoords="offset points",
                    fontsize=8)  # fmt: skip
    fig.colorbar(mesh, ax=ax, fraction=0.05, pad=0.03).set_label(r"$c_m/\alpha$")
    ax.set_xlim(0, 1)
    ax.set_ylim(-2, 95)
    ax.set_yticks([0, 15, 30, 45, 60, 75, 90])
    ax.set_xlabel(r"$\delta_m/(\alpha\delta_o)$")
    ax.set_ylabel(r"$\psi_o$ [deg]")
    ax.set_title(r"(c) $c_m/\alpha$ over $\delta_m/(\alpha\delta_o)$ and $\psi_o$")
    ax.legend(loc="upper right", fontsize=7)


def render_cm_bound(out: Path) -> list[Path]:
    """cm_bound.png."""
    r4, r5 = presets.get("fig4").robots, presets.get("fig5").robots
    alpha = math.sqrt(2.0 / r4["k_v"])
    s4 = r4["delta_m"] / (alpha * r4["delta_o"])
    c4 = cm_bound(r4["k_v"], r4["theta1"], r4["theta2"], r4["delta_o"], r4["delta_m"]) / alpha
    s5 = r5["delta_m"] / (alpha * r5["delta_o"])
    with _style.style():
        fig, axes = plt.subplots(1, 3, figsize=(12.5, 3.9), width_ratios=[1.0, 1.1, 1.15])
        draw_geometry(axes[0])
        draw_curves(axes[1], [("fig4", s4, c4)])
        draw_map(fig, axes[2], [("fig4", s4, 90.0), (r"fig5: $\psi_o=0$, $c_m=\alpha$ (Sec. IV)", s5, 0.0)])
        fig.tight_layout()
        return [_style.save(fig, out / "cm_bound.png")]
