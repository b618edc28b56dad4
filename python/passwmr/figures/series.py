"""Time series as in Figs. 4-5: theta, phi_v, kappa_v and sigma (or theta_ref for the rotating design),
with the switching times, the bound delta_o^2 of L, and the entry into L."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from . import _style


def _positive(values, floor):
    """values with zeros and tiny values lifted to floor, for a log axis."""
    return np.maximum(np.asarray(values, dtype=float), floor)


def _mark_times(axes, switches, t_enter):
    for ax in axes:
        for t in switches["t"]:
            ax.axvline(t, color="0.6", lw=0.4, zorder=0)
        if t_enter is not None and math.isfinite(t_enter):
            ax.axvline(t_enter, color=_style.ENTER, lw=1.0, ls="--", zorder=1)


def plot_series(traj, switches, robot, *, t_enter, kappa_max=None, title=None, rotating=False):
    """A 4-row figure sharing the time axis; `switches` may be empty (the rotating design)."""
    fig = Figure(figsize=(6.4, 6.6))  # not pyplot's: a notebook shows the returned figure once
    axes = fig.subplots(4, 1, sharex=True, height_ratios=[1.1, 1.2, 1.0, 0.7])
    t = traj["t"].to_numpy()
    delta_o2 = robot["delta_o"] ** 2

    ax = axes[0]
    if rotating:
        ax.plot(t, traj["theta_ref"], color=_style.REF, lw=1.0, ls="--", label=r"$\theta_{ref}(t)$")
    ax.plot(t, traj["theta"], color="black", label=r"$\theta$")
    if not rotating:
        ax.axhline(robot["theta1"], color=_style.M1, lw=0.8, ls=":", label=r"$\theta_1$")
        ax.axhline(robot["theta2"], color=_style.M2, lw=0.8, ls=":", label=r"$\theta_2$")
    ax.set_ylabel(r"$\theta$ [rad]")
    ax.legend(loc="center right", ncol=1 if not rotating else 2)

    ax = axes[1]
    phi = traj["phi"].to_numpy()
    ax.semilogy(t, _positive(phi, delta_o2 * 1e-3), color="black", label=r"$\varphi_v$")
    ax.axhline(delta_o2, color=_style.LEVEL, lw=1.0, label=r"$\delta_o^2$")
    ax.fill_between(t, delta_o2 * 1e-3, delta_o2, color=_style.LEVEL, alpha=0.1, lw=0)
    if len(switches):
        ax.semilogy(switches["t"], switches["phi"], "o", ms=2.6, color=_style.SWITCH, label=r"at $t_i$")
    if t_enter is not None and math.isfinite(t_enter):
        label = rf"enters $\mathcal{{L}}$ ({t_enter:.2f} s)"
        ax.plot([], [], color=_style.ENTER, lw=1.0, ls="--", label=label)
    ax.set_ylim(min(phi.min(), delta_o2) * 0.5, phi.max() * 2)
    ax.set_ylabel(r"$\varphi_v$ [J]")
    ax.legend(loc="best", ncol=2)

    ax = axes[2]
    kappa = traj["kappa_v"].to_numpy()
    floor = max(kappa.max(), 1e-300) * 1e-9
    ax.semilogy(t, _positive(kappa, floor), color="black", lw=0.9, label=r"$\kappa_v=\frac{1}{2}mv^2$")
    if kappa_max is not None and math.isfinite(kappa_max):
        ax.axhline(kappa_max, color="0.3", lw=0.8, ls="--", label=r"$2b^2c_m^2\delta_o^2/m$ (cond. 1)")
    if len(switches):
        ax.semilogy(switches["t"], _positive(switches["kappa_v"], floor), "o", ms=2.6, color=_style.SWITCH)
    ax.set_ylim(floor, kappa.max() * 20)
    ax.set_ylabel(r"$\kappa_v$ [J]")
    ax.legend(loc="best", ncol=1)

    ax = axes[3]
    if rotating:
        turns = (traj["theta_ref"] - robot["theta1"]) / (2 * math.pi)
        ax.plot(t, turns, color=_style.REF)
        ax.set_ylabel(r"$(\theta_{ref}-\theta_1)/2\pi$")
    else:
        ax.step(t, traj["sigma"], where="post", color="black")
        ax.set_yticks([1, 2])
        ax.set_ylim(0.6, 2.4)
        ax.set_ylabel(r"$\sigma$")
    ax.set_xlabel("$t$ [s]")
    ax.set_xlim(t[0], t[-1])

    _mark_times(axes, switches, t_enter)
    if title:
        axes[0].set_title(title)
    fig.align_ylabels(axes)
    return fig
