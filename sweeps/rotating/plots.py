"""The rotating study's figure from its dataset (sweeps/rotating/README.md):

    python sweeps/rotating/plots.py runs/rotating sweeps/rotating

Left: the rotating arm's time to enter L over the quasi-static prediction
ln(phi_v(0)/delta_o^2) k_v / (2 b omega_r^2) (docs/presets.md), against omega_r. Right: each robot's
t_enter under the rotating reference against the same robot under the theorem supervisor.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from passwmr import sweep
from passwmr.figures import _style


def quasi_static(frame):
    """ln(phi_v(0)/delta_o^2) k_v / (2 b omega_r^2): phi_v(0) falling at the rate of (10) on the line."""
    phi0 = frame["k_v"] / 2 * frame["radius"] ** 2
    return np.log(phi0 / frame["delta_o"] ** 2) * frame["k_v"] / (2 * frame["b"] * frame["omega_r"] ** 2)


def main(data: str, out: str) -> Path:
    dataset = sweep.load(data)
    robots = dataset.robots
    rot = robots[robots["supervisor"] == "rotating"].set_index(["sample", "replicate"])
    thm = robots[robots["supervisor"] == "theorem"].set_index(["sample", "replicate"]).loc[rot.index]
    t_end = dataset.spec.t_end
    with _style.style():
        fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.2))
        fig.subplots_adjust(wspace=0.45)
        ratio = rot["t_enter"] / quasi_static(rot)
        points = left.scatter(
            rot["omega_r"], ratio, c=rot["b"], s=5, cmap="viridis", norm=matplotlib.colors.LogNorm()
        )
        fig.colorbar(points, ax=left).set_label("$b$ [N s/m]")
        left.axhline(1.0, color="0.4", ls=":", lw=1.0, label="quasi-static prediction")
        left.set_xscale("log")
        left.set_yscale("log")
        ticks = [2, 4, 8, 15, 30]
        left.set_xticks(ticks, [str(t) for t in ticks])
        left.set_xticks([], minor=True)
        left.set_xlabel(r"$\omega_r$ [rad/s]")
        left.set_ylabel(r"$t_{enter}$ / quasi-static prediction")
        left.set_title("Rotating: time to enter L against the prediction")
        left.legend(loc="upper left", fontsize=7.5)

        both = np.isfinite(rot["t_enter"]) & np.isfinite(thm["t_enter"])
        right.scatter(thm["t_enter"][both], rot["t_enter"][both], s=4, color=_style.REF, label="both in L")
        censored = np.isfinite(thm["t_enter"]) & ~np.isfinite(rot["t_enter"])
        right.scatter(thm["t_enter"][censored], np.full(censored.sum(), t_end * 1.05), s=6, marker="^",
                      color="0.5", label=f"rotating not in L by {t_end:.0f} s")  # fmt: skip
        lim = [0.05, t_end * 1.1]
        right.plot(lim, lim, color="black", lw=0.8, label="equal")
        right.set_xscale("log")
        right.set_yscale("log")
        right.set_xlim(lim)
        right.set_ylim(lim)
        right.set_xlabel(r"$t_{enter}$, theorem supervisor [s]")
        right.set_ylabel(r"$t_{enter}$, rotating [s]")
        right.set_title("The same robots: rotating against switching")
        right.legend(loc="upper left", fontsize=7.5)
        return _style.save(fig, Path(out) / "t_enter.png")


if __name__ == "__main__":
    print(main(sys.argv[1], sys.argv[2]))
