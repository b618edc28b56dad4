"""The rotating submanifold against Fig. 5, with the same robot and gains: phi_v(t) of both, and the
time to enter L as the turning rate omega_r varies, against the quasi-static prediction."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .. import _simulate, presets
from . import _style

RATES = np.geomspace(3.0, 40.0, 15)  # rad/s: from slower than fig5's mean turning rate to 4 turns/s


def quasi_static_t_enter(robot, phi_start, omega_r):
    """The time for phi_v to fall from phi_start to delta_o^2 at d(ln phi_v)/dt = -2 b omega_r^2/k_v."""
    decay = 2 * robot["b"] * np.asarray(omega_r) ** 2 / robot["k_v"]
    return math.log(phi_start / robot["delta_o"] ** 2) / decay


def render_comparison(out: Path) -> list[Path]:
    """rotating_vs_fig5.png."""
    fig5, rot = presets.get("fig5"), presets.get("rotating")
    a = fig5.run(record_every=5)
    b = rot.run(record_every=5)
    rates = {**rot.robots, "omega_r": RATES}
    sweep = _simulate.simulate(rates, dt=rot.settings["dt"], t_end=30.0, supervisor="rotating").summary
    robot, omega = rot.robots, rot.robots["omega_r"]
    delta_o2 = robot["delta_o"] ** 2
    t5, tr = a.summary["t_enter"].iloc[0], b.summary["t_enter"].iloc[0]
    n5 = int(a.summary["n_switch"].iloc[0])
    with _style.style():
        fig, (left, right) = plt.subplots(1, 2, figsize=(10.0, 3.9), width_ratios=[1.25, 1.0])
        for result, colour, text, t_in in (
            (a, "black", f"Fig. 5: {n5} switches", t5),
            (b, _style.REF, rf"rotating, $\omega_r$ = {omega:.2f} rad/s: no switch", tr),
        ):
            traj = result.trajectory
            label = rf"{text}, in $\mathcal{{L}}$ at {t_in:.2f} s"
            left.semilogy(traj["t"], traj["phi"] / delta_o2, color=colour, label=label)
            left.axvline(t_in, color=colour, ls="--", lw=0.8)
        left.axhline(1.0, color=_style.LEVEL, lw=1.0)
        left.fill_between([0, 15], 1e-2, 1.0, color=_style.LEVEL, alpha=0.1, lw=0)
        left.text(14.6, 0.55, r"$\mathcal{L}_{\delta_o^2}$", color=_style.LEVEL, ha="right", va="center")
        left.set_xlim(0, 15)
        left.set_ylim(0.3, 300)
        left.set_xlabel("$t$ [s]")
        left.set_ylabel(r"$\varphi_v/\delta_o^2$")
        left.set_title(r"Same robot and gains: $\varphi_v(t)$")
        left.legend(loc="upper right")

        phi_start = robot["k_v"] / 2 * robot["x0"] ** 2  # on M_1 at (x0, 0) after the first approach
        fine = np.geomspace(RATES[0], RATES[-1], 200)
        right.loglog(fine, quasi_static_t_enter(robot, phi_start, fine), color="0.5", ls=":",
                     label=r"quasi-static: $\ln(\varphi_0/\delta_o^2)\,k_v/(2b\omega_r^2)$")  # fmt: skip
        right.loglog(sweep["omega_r"], sweep["t_enter"], "o-", ms=3.5, color=_style.REF, label="rotating")
        right.loglog([omega], [tr], "*", ms=12, color=_style.REF, mec="black", mew=0.6, label="the preset")
        right.axhline(t5, color="black", ls="--", lw=1.0, label=f"Fig. 5 ({n5} switches)")
        tau_d = fig5.robots["tau_d"]
        right.axvline(math.pi / tau_d, color="0.4", lw=0.7, ls="-.")
        right.text(math.pi / tau_d * 1.05, 0.25, "Fig. 5's mean turning rate\n(a half turn per dwell)",
                   fontsize=7, color="0.3", va="bottom")  # fmt: skip
        ticks = [3, 5, 10, 20, 40]
        right.set_xticks(ticks, [str(t) for t in ticks])
        right.set_xticks([], minor=True)
        right.set_yticks([0.3, 1, 3, 10, 30], ["0.3", "1", "3", "10", "30"])
        right.set_xlabel(r"$\omega_r$ [rad/s]")
        right.set_ylabel(r"time to enter $\mathcal{L}$ [s]")
        right.set_title(r"Rotating faster enters sooner")
        right.set_ylim(0.2, 40)
        right.legend(loc="upper right", fontsize=7.2)
        return [_style.save(fig, out / "rotating_vs_fig5.png")]
