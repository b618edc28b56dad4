"""The purpose-made figures of the robustness and baseline studies (beside `passwmr plot`'s).

    python sweeps/robustness_plots.py STUDY RUN_DIR OUT_DIR

STUDY is one of mismatch, noise, saturation, sampled, baseline, obstacles; RUN_DIR the dataset that
`passwmr sweep sweeps/<study>.toml` wrote. Each writes one or two PNGs into OUT_DIR.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import passwmr
from passwmr.sweep import load
from passwmr.sweep.plots import broken, scale_axis, spacing
from passwmr.sweep.plots import label as axis_label

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
# u_v is a force and u_w a torque, so the effort's two terms have their own units
EFFORT_UNIT = r"$\int (u_v^2 + u_w^2)\,dt$ [N$^2$ s + N$^2$ m$^2$ s]"
SUPERVISOR_STYLE = {"theorem": ("tab:blue", "theorem"), "dwell": ("tab:orange", "dwell")}


def _arm_label(robots: pd.DataFrame) -> pd.Series:
    return np.where(
        robots["controller"] == "polar", "polar baseline", "switching, " + robots["supervisor"].astype(str)
    )


def _save(fig, path: Path) -> None:
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(path)


def mismatch(data, out: Path) -> None:
    """Outcomes against p = m_hat d_hat / (m d), the share of the coupling that (6) cancels."""
    r = data.robots.copy()
    r["p"] = (r["m_hat"] * r["d_hat"] / (r["m"] * r["d"])).round(4)
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8), constrained_layout=True)
    for i, (m_hat, sub) in enumerate(r.groupby("m_hat")):
        g = sub.groupby("p")[["settled", "phi_decreasing"]].mean()
        style = {"color": COLORS[i % len(COLORS)], "marker": "o", "ms": 4, "label": f"m_hat/m = {m_hat:g}"}
        axes[0].plot(g.index, g["settled"], **style)
        axes[1].plot(g.index, g["phi_decreasing"], **style)
    for ax, title in ((axes[0], "settled by t_end"), (axes[1], "phi_v decreasing at switches outside L")):
        ax.axvspan(0.5, 1.5, color="green", alpha=0.08, label="|1 - p| <= 0.5")
        ax.axvline(1, color="black", lw=0.8, ls="--")
        ax.set_xlabel(
            r"p = $\hat m \hat d / (m d)$ (dimensionless; 1: the coupling cancelled exactly; 0: decouple off)"
        )
        ax.set_ylabel("fraction of robots")
        ax.set_ylim(-0.03, 1.03)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    prem = r.groupby("m_hat")["premise_all"].mean()
    axes[2].bar([f"{m:g}" for m in prem.index], prem.to_numpy(), color="tab:gray")
    for x, v in enumerate(prem.to_numpy()):
        axes[2].text(x, v + 0.01, f"{v:.2f}", ha="center", fontsize=8)
    axes[2].set_xlabel(r"$\hat m / m$   (condition 1) is checked with $\hat m$)")
    axes[2].set_ylabel("fraction of robots whose switches all met 1)-2)")
    axes[2].set_ylim(0, 1.08)
    axes[2].set_title("premise_all (conditions 1)-2) as they truly held)", fontsize=10)
    fig.suptitle(
        f"{data.spec.name}: {len(r)} robots, theorem supervisor, m = 1, d = 0.3,"
        f" t_end = {data.spec.t_end:g} s"
    )
    _save(fig, out / "coupling.png")


def noise(data, out: Path) -> None:
    """One noise channel at a time (the other two at zero), per supervisor."""
    r = data.robots
    channels = (("noise_x", "position noise on x and y [m]"), ("noise_theta", "heading noise [rad]"),
                ("noise_v", "velocity noise on v and w [m/s, rad/s]"))  # fmt: skip
    fig, axes = plt.subplots(2, 3, figsize=(18, 8.5), constrained_layout=True, sharey="row")
    for col, (channel, label) in enumerate(channels):
        others = [c for c, _ in channels if c != channel]
        sub = r[(r[others[0]] == 0) & (r[others[1]] == 0)]
        levels = np.sort(sub[channel].unique())
        at = levels  # the grid's own spacing: 0 and geometric levels, a symlog axis
        metrics = (("settled", "o-"), ("entered", "s--"), ("at_most_one_inside", "^:"),
                   ("phi_decreasing", "x-."), ("premise_all", "d-"))  # fmt: skip
        for supervisor, (color, name) in SUPERVISOR_STYLE.items():
            g = sub[sub["supervisor"] == supervisor].groupby(channel)
            means = g[[m for m, _ in metrics]].mean().reindex(levels)
            for metric, style in metrics:
                axes[0, col].plot(at, means[metric], style, color=color, label=f"{name}: {metric}", ms=4,
                                  lw=2.2 if metric == "premise_all" else 1.2)  # fmt: skip
            counts = g[["n_switch", "n_switch_inside"]].median().reindex(levels)
            axes[1, col].plot(at, counts["n_switch"], "o-", color=color, label=f"{name}: switches")
            axes[1, col].plot(at, counts["n_switch_inside"], "s--", color=color, label=f"{name}: inside L")
        for row in (0, 1):
            scale_axis(axes[row, col], levels, spacing(levels))
            axes[row, col].grid(alpha=0.3)
        axes[1, col].set_xlabel(label)
        n = int((sub["supervisor"] == "theorem").sum() / len(levels))
        title = f"{label}\nthe other two at 0; {n} robots per point and supervisor"
        axes[0, col].set_title(title, fontsize=9)
    axes[0, 0].set_ylabel("fraction of robots")
    axes[0, 0].set_ylim(-0.03, 1.03)
    axes[1, 0].set_ylabel("median count over the run")
    axes[1, 0].set_yscale("symlog", linthresh=1)
    axes[1, 0].set_ylim(0, None)
    axes[0, 2].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))  # beside: covers no line
    axes[1, 2].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.suptitle(f"{data.spec.name}: {len(r)} robots, fig4 setup, noise i.i.d. every dt = {data.spec.dt:g} s")
    _save(fig, out / "channels.png")


def saturation(data, out: Path) -> None:
    r = data.robots
    levels = np.sort(r["tau_max"].unique())
    names = [f"{v:g}" if v < 1e4 else "none" for v in levels]
    at = np.arange(len(levels))
    fig, axes = plt.subplots(2, 2, figsize=(13, 8.5), constrained_layout=True, sharex=True)

    def gapped(*columns):
        # evenly spaced levels, but no line across the unsampled gap from 100 N m to "none" (1e4)
        lv, *cols = broken(levels, *columns)
        return (np.interp(lv, levels, at), *cols)

    for i, (supervisor, (color, name)) in enumerate(SUPERVISOR_STYLE.items()):
        g = r[r["supervisor"] == supervisor].groupby("tau_max")
        means = g[["settled", "phi_decreasing"]].mean().reindex(levels)
        axes[0, 0].plot(*gapped(means["settled"]), "o-", color=color, label=f"{name}: settled")
        axes[0, 0].plot(*gapped(means["phi_decreasing"]), "x:", color=color, label=f"{name}: phi_v decr.")
        q = g["t_enter"].quantile([0.25, 0.5, 0.75]).unstack().reindex(levels)
        x, lo, mid, hi = gapped(q[0.25], q[0.5], q[0.75])
        x = x + (i - 0.5) * 0.1  # the two supervisors' bars side by side
        axes[0, 1].plot(x, mid, "o-", color=color, label=f"{name}: median, bar: quartiles")
        axes[0, 1].errorbar(x, mid, yerr=[mid - lo, hi - mid], fmt="none", ecolor=color, capsize=2)
        axes[1, 0].plot(*gapped(g["n_switch"].median().reindex(levels)), "o-", color=color, label=name)
        axes[1, 1].plot(*gapped(g["effort"].median().reindex(levels)), "o-", color=color, label=name)
    axes[0, 0].set_ylabel("fraction of robots")
    axes[0, 0].set_ylim(-0.03, 1.03)
    axes[0, 1].set_ylabel("t_enter [s] (robots in L at t_end)")
    axes[1, 0].set_ylabel("median switch count")
    every = data.spec.t_end / float(r["tau_d"].iloc[0])
    axes[1, 0].axhline(every, color="gray", lw=0.8, ls="--")
    axes[1, 0].text(0, every * 0.93, "a switch every tau_D", fontsize=8, color="gray", va="top")
    axes[1, 1].set_ylabel("median effort " + EFFORT_UNIT)
    axes[1, 1].set_yscale("log")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xticks(at, names)
        ax.set_xlabel("wheel-torque limit tau_max [N m]")
    fig.suptitle(f"{data.spec.name}: {len(r)} robots, fig4 setup, t_end = {data.spec.t_end:g} s")
    _save(fig, out / "torque.png")


def sampled(data, out: Path) -> None:
    """Each robot at (t_c, b), by outcome, with the stability window of the held loop."""
    r = data.robots
    k_v, m = float(r["k_v"].iloc[0]), float(r["m"].iloc[0])
    fig, axes = plt.subplots(1, 2, figsize=(17, 5.5), constrained_layout=True, width_ratios=(1.35, 1))
    sub = r[(r["supervisor"] == "theorem") & (r["t_c"] > 0)]
    outcome = np.select(
        [sub["status"] == "diverged", sub["settled"], sub["entered"]],
        ["diverged", "settled", "in L, heading not settled"], "not in L",
    )  # fmt: skip
    rng = np.random.default_rng(0)
    jitter = np.exp(rng.uniform(-0.06, 0.06, len(sub)))  # spread the grid columns a little
    for kind, color in (("settled", "tab:green"), ("not in L", "tab:gray"), ("diverged", "tab:red"),
                        ("in L, heading not settled", "tab:olive")):  # fmt: skip
        pick = outcome == kind
        axes[0].scatter(sub["t_c"][pick] * 1e3 * jitter[pick], sub["b"][pick], s=5, color=color,
                        label=f"{kind} ({pick.sum()})", alpha=0.6, rasterized=True)  # fmt: skip
    t = np.geomspace(0.8e-3, 0.06, 200)
    axes[0].plot(t * 1e3, 2 * m / t, "k-", lw=1.2, label=r"$b\,t_c/m = 2$: the held damping")
    axes[0].plot(t * 1e3, k_v * t / 2, "k--", lw=1.2, label=r"$b = k_v t_c / 2$: the held spring")
    axes[0].set_xscale("log")
    axes[0].set_yscale("log")
    axes[0].set_ylim(r["b"].min() * 0.9, r["b"].max() * 1.1)
    axes[0].set_xlabel("control period t_c [ms] (dt = 1 ms)")
    axes[0].set_ylabel(axis_label("b"))
    axes[0].set_title("theorem supervisor, each robot (t_c > 0); dwell: the same divergences", fontsize=10)
    axes[0].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), markerscale=3)
    levels = np.sort(r["t_c"].unique())
    for supervisor, (color, name) in SUPERVISOR_STYLE.items():
        g = (
            r[r["supervisor"] == supervisor]
            .assign(diverged=lambda f: f["status"] == "diverged")
            .groupby("t_c")
        )
        means = g[["settled", "diverged"]].mean().reindex(levels)
        axes[1].plot(levels * 1e3, means["settled"], "o-", color=color, label=f"{name}: settled")
        axes[1].plot(levels * 1e3, means["diverged"], "x--", color=color, label=f"{name}: diverged")
    inside = (r["t_c"] > 0) & (r["b"] < 2 * m / r["t_c"]) & (r["b"] > k_v * r["t_c"] / 2)
    window = (inside | (r["t_c"] == 0)).groupby(r["t_c"]).mean()
    axes[1].plot(levels * 1e3, 1 - window.reindex(levels), "k:", lw=2, label="outside the window (predicted)")
    axes[1].set_xscale("symlog", linthresh=1)
    axes[1].set_xticks(levels * 1e3, [f"{v * 1e3:g}" for v in levels], fontsize=8)
    axes[1].set_xlabel("control period t_c [ms] (0: continuous)")
    axes[1].set_ylabel("fraction of robots")
    axes[1].set_ylim(-0.03, 1.03)
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.suptitle(
        f"{data.spec.name}: {len(r)} robots, fig4 setup (k_v = {k_v:g}, m = {m:g}): "
        r"the held loop is stable iff $k_v t_c / 2 < b < 2 m / t_c$"
    )
    _save(fig, out / "window.png")


def baseline(data, out: Path) -> None:
    r = data.robots.assign(arm_name=lambda f: _arm_label(f), abs_heading=lambda f: f["heading_error"].abs())
    arms = ["switching, theorem", "switching, dwell", "polar baseline"]
    colors = dict(zip(arms, ("tab:blue", "tab:orange", "tab:green"), strict=True))
    levels = np.sort(r["noise_x"].unique())
    fig, axes = plt.subplots(2, 2, figsize=(14, 9.5), constrained_layout=True)
    for arm in arms:
        g = r[r["arm_name"] == arm].groupby("noise_x")[["settled", "entered"]].mean().reindex(levels)
        axes[0, 0].plot(levels, g["settled"], "o-", color=colors[arm], label=f"{arm}: settled")
        axes[0, 0].plot(levels, g["entered"], "s--", color=colors[arm], label=f"{arm}: in L", ms=4)
    scale_axis(axes[0, 0], levels, spacing(levels))
    axes[0, 0].set_xlabel("position noise on x and y [m]")
    axes[0, 0].set_ylabel("fraction of robots at t_end")
    axes[0, 0].set_ylim(-0.03, 1.03)
    axes[0, 0].set_title("settled (in L and |heading error| <= 0.01) and in L", fontsize=10)
    axes[0, 0].legend(fontsize=7)
    quiet = r[r["noise_x"] == 0]
    for arm in arms:
        t = np.sort(quiet.loc[quiet["arm_name"] == arm, "t_enter"].fillna(np.inf).to_numpy())
        axes[0, 1].step(t, np.arange(1, len(t) + 1) / len(t), where="post", color=colors[arm], label=arm)
    axes[0, 1].set_xlim(0, data.spec.t_end)
    axes[0, 1].set_xlabel("t_enter [s]: time to enter L for good")
    axes[0, 1].set_ylabel("fraction of robots in L by then")
    axes[0, 1].set_title("time to settle in position, no noise", fontsize=10)
    axes[0, 1].legend(fontsize=8)
    noisy = levels[levels > 0][len(levels[levels > 0]) // 2]
    edges = np.geomspace(1e-16, 10, 70)
    for arm in arms:
        for level, style in ((0.0, "-"), (noisy, "--")):
            e = r.loc[(r["arm_name"] == arm) & (r["noise_x"] == level), "abs_heading"]
            axes[1, 0].hist(np.clip(e, 1e-16, None), bins=edges, histtype="step", ls=style, color=colors[arm],
                            lw=1.4, label=f"{arm}, noise {level:g} m")  # fmt: skip
    axes[1, 0].set_xscale("log")
    axes[1, 0].set_yscale("log")
    axes[1, 0].axvline(np.pi, color="black", lw=0.8)
    axes[1, 0].text(np.pi, axes[1, 0].get_ylim()[1] * 0.8, " pi", fontsize=8, va="top")
    axes[1, 0].set_xlabel("|heading error| at t_end [rad] (1e-16: exact)")
    axes[1, 0].set_ylabel("robots")
    axes[1, 0].set_title("final heading error", fontsize=10)
    axes[1, 0].legend(fontsize=7, loc="upper left")
    edges = np.geomspace(max(r["effort"].min(), 1.0), r["effort"].max(), 70)
    for arm in arms:
        for level, style in ((0.0, "-"), (noisy, "--")):
            e = r.loc[(r["arm_name"] == arm) & (r["noise_x"] == level), "effort"]
            axes[1, 1].hist(e, bins=edges, histtype="step", ls=style, color=colors[arm], lw=1.4,
                            label=f"{arm}, noise {level:g} m")  # fmt: skip
    axes[1, 1].set_xscale("log")
    axes[1, 1].set_xlabel("control effort over the run " + EFFORT_UNIT)
    axes[1, 1].set_ylabel("robots")
    axes[1, 1].set_title("control effort", fontsize=10)
    axes[1, 1].legend(fontsize=7, loc="upper left")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{data.spec.name}: {len(r)} robots, the same draws and starts in every arm, fig4 setup")
    _save(fig, out / "comparison.png")


def _trajectories(data, robots: pd.DataFrame, every: int = 20) -> list[pd.DataFrame]:
    paths = []
    for robot in robots["robot"]:
        inputs, _ = data.inputs(int(robot))
        settings = data.spec.settings(int(robots.loc[robots["robot"] == robot, "arm"].iloc[0]))
        result = passwmr.simulate(inputs, **settings, log_switches=0, record_every=every)
        paths.append(result.trajectory)
    return paths


def obstacles(data, out: Path) -> None:
    r = data.robots.assign(arm_name=lambda f: _arm_label(f))
    world = data.spec.world
    arms = ["switching, theorem", "switching, dwell", "polar baseline"]
    kinds = {"settled": "tab:green", "in L, heading not settled": "tab:olive", "not in L": "tab:gray",
             "collided": "tab:red"}  # fmt: skip
    # a robot reported diverged here left the free space inside a step (the potential is NaN
    # there); every one checked was within one step of an obstacle: a collision
    hit = r["status"].isin(["collided", "diverged"])
    r["outcome"] = np.select(
        [hit, r["settled"], r["entered"]], ["collided", "settled", "in L, heading not settled"], "not in L"
    )
    limits = [1e4, 10.0]
    fig, axes = plt.subplots(len(limits), len(arms), figsize=(15, 10), constrained_layout=True)
    rng = np.random.default_rng(1)
    for row, tau in enumerate(limits):
        for col, arm in enumerate(arms):
            ax = axes[row, col]
            sub = r[(r["arm_name"] == arm) & (r["tau_max"] == tau)]
            ax.add_patch(plt.Circle(world.center, world.radius, fill=False, color="black"))
            for x, y, rad in world.obstacles:
                ax.add_patch(plt.Circle((x, y), rad, color="black", alpha=0.35))
            radius = float(np.sqrt(2 / sub["k_v"].iloc[0]) * sub["delta_o"].iloc[0])
            ax.add_patch(plt.Circle((0, 0), radius, color="tab:green", alpha=0.25))
            ax.scatter(sub["x0"], sub["y0"], s=2, color="lightgray", label="starts", rasterized=True)
            picks = [sub[sub["outcome"] == k].sample(min(3, int((sub["outcome"] == k).sum())), random_state=1)
                     for k in kinds]  # fmt: skip
            for path, kind in zip(_trajectories(data, pd.concat(picks)),
                                  [k for k, p in zip(kinds, picks, strict=True) for _ in range(len(p))],
                                  strict=True):  # fmt: skip
                ax.plot(path["x"], path["y"], color=kinds[kind], lw=0.8, alpha=0.9)
            for kind, color in kinds.items():
                pick = sub["outcome"] == kind
                finite = pick & np.isfinite(sub["x"]) & np.isfinite(sub["y"])
                ax.scatter(sub["x"][finite] + rng.normal(0, 0.004, finite.sum()), sub["y"][finite], s=5,
                           color=color, label=f"{kind}: {pick.mean():.1%}", rasterized=True)  # fmt: skip
            ax.set_aspect("equal")
            ax.set_xlim(-2.6, 2.6)
            ax.set_ylim(-2.6, 2.6)
            limit = "no torque limit" if tau >= 1e4 else f"tau_max = {tau:g} N m"
            ax.set_title(f"{arm}, {limit} ({len(sub)} robots)", fontsize=10)
            ax.legend(fontsize=7, loc="lower left", markerscale=2)
    fig.suptitle(
        f"{data.spec.name}: final positions by outcome (dots), 3 runs of each outcome (lines); green disc: L"
    )
    _save(fig, out / "world.png")

    levels = np.sort(r["tau_max"].unique())
    fig, ax = plt.subplots(figsize=(12, 5), constrained_layout=True)
    width, x = 0.27, np.arange(len(levels))
    for i, arm in enumerate(arms):
        bottom = np.zeros(len(levels))
        shares = r[r["arm_name"] == arm].groupby("tau_max")["outcome"].value_counts(normalize=True).unstack()
        shares = shares.reindex(index=levels, columns=list(kinds), fill_value=0).fillna(0)
        for kind, color in kinds.items():
            ax.bar(x + (i - 1) * width, shares[kind], width * 0.95, bottom=bottom, color=color,
                   label=kind if i == 0 else None, edgecolor="white")  # fmt: skip
            bottom += shares[kind].to_numpy()
        for xi in x:
            short = arm.replace("switching, ", "").replace(" baseline", "")
            ax.text(xi + (i - 1) * width, 1.01, short, ha="center", fontsize=7,
                    rotation=90, va="bottom")  # fmt: skip
    ax.set_xticks(x, [f"{v:g} N m" if v < 1e4 else "no limit" for v in levels])
    ax.set_xlabel("wheel-torque limit")
    ax.set_ylabel("fraction of robots")
    ax.set_ylim(0, 1.25)
    ax.legend(fontsize=8, loc="upper left", ncol=4)
    ax.set_title(
        f"{data.spec.name}: outcomes at t_end = {data.spec.t_end:g} s (collided: status collided, or diverged"
        " in the step that crossed a boundary)", fontsize=10,
    )  # fmt: skip
    _save(fig, out / "outcomes.png")


STUDIES = {f.__name__: f for f in (mismatch, noise, saturation, sampled, baseline, obstacles)}


def main(argv: list[str]) -> int:
    if len(argv) != 3 or argv[0] not in STUDIES:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(argv[2])
    out.mkdir(parents=True, exist_ok=True)
    STUDIES[argv[0]](load(argv[1]), out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
