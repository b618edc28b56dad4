"""The figures of a team sweep (`passwmr plot` of a TeamDataset): settled.png and t_enter.png."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .distributions import Grid
from .team_spec import arm_name


def plot_all(data, folder) -> list[Path]:
    """settled.png (fractions settled and entered against team size, per arm) and t_enter.png
    (time to enter L and switch count against team size, median and quartiles, with t_end(n)):
    one column of panels per spread when the spread is a grid axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    spec, frame = data.spec, data.teams
    spreads = list(spec.spread.values) if isinstance(spec.spread, Grid) else [None]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    sizes = np.asarray(spec.sizes)

    def panels(rows: int):
        fig, axes = plt.subplots(
            rows, len(spreads), figsize=(4.6 * len(spreads) + 0.6, 3.6 * rows + 0.4), squeeze=False,
            sharex=True, constrained_layout=True,
        )  # fmt: skip
        return fig, axes

    def groups(spread):
        for arm in range(len(spec.arms)):
            mask = frame["arm"].to_numpy() == arm
            if spread is not None:
                mask &= frame["spread"].to_numpy() == spread
            yield arm, frame.loc[mask].groupby("n")

    def title(ax, spread):
        ax.set_title(f"spread {spread:g} m" if spread is not None else "", fontsize=9)
        ax.set_xscale("log")
        ax.set_xticks(sizes, [str(n) for n in sizes])
        ax.minorticks_off()
        ax.grid(alpha=0.3)

    fig, axes = panels(1)
    for col, spread in enumerate(spreads):
        ax = axes[0, col]
        for arm, by_n in groups(spread):
            at, count = np.asarray(list(by_n.groups)), by_n.size().to_numpy()
            for metric, style in (("settled", "o-"), ("entered", "s--")):
                p = by_n[metric].mean().to_numpy()
                err = np.sqrt(p * (1 - p) / count)  # binomial standard error
                ax.errorbar(at, p, err, fmt=style, color=colors[arm % len(colors)], ms=4, capsize=2,
                            label=f"{arm_name(spec, arm)}: {metric}")  # fmt: skip
        title(ax, spread)
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("team size n")
        ax.set_ylabel("fraction of teams at t_end")
        ax.legend(fontsize=7, loc="lower left")
    horizon = f"{spec.t_end:g} s" + (f" (n/2)^{spec.t_end_power:g}" if spec.t_end_power else "")
    fig.suptitle(f"{spec.name}: {len(frame)} teams, t_end = {horizon}; settled = in L, sigma = 1,"
                 " headings at theta1", fontsize=10)  # fmt: skip
    fig.savefig(folder / "settled.png", dpi=110)
    plt.close(fig)

    fig, axes = panels(2)
    for col, spread in enumerate(spreads):
        for row, metric in enumerate(("t_enter", "n_switch")):
            ax = axes[row, col]
            for arm, by_n in groups(spread):
                color, name = colors[arm % len(colors)], arm_name(spec, arm)
                q = by_n[metric].quantile([0.25, 0.5, 0.75]).unstack()
                ax.plot(q.index, q[0.5], "o-", color=color, ms=4, label=f"{name}: median")
                ax.fill_between(q.index, q[0.25], q[0.75], color=color, alpha=0.2, label=f"{name}: quartiles")
            if metric == "t_enter":
                ax.plot(sizes, spec.t_end_of(sizes), "k--", lw=1, label="t_end(n)")
                ax.set_yscale("log")
                ax.set_ylabel("time to enter L [s]\n(teams that entered)")
            else:
                ax.set_ylabel("switch count")
                ax.set_xlabel("team size n")
            title(ax, spread if row == 0 else None)
            ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{spec.name}: time to enter the level set and switches, against team size", fontsize=10)
    fig.savefig(folder / "t_enter.png", dpi=110)
    plt.close(fig)
    return [folder / "settled.png", folder / "t_enter.png"]
