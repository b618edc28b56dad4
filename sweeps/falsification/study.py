"""The falsification study (sweeps/falsification/README.md): random sampling's failure rate on each
box, then the falsification rate and simulations to the first counterexample over 10 seeds at
budgets 1,000 and 10,000, CMA-ES against random sampling of the same box.

    python sweeps/falsification/study.py rate  BOX [--robots 100000]   # -> rate-BOX.json
    python sweeps/falsification/study.py table BOX [--seeds 10]        # -> table-BOX.parquet
    python sweeps/falsification/study.py report                        # the README's table, as text
    python sweeps/falsification/study.py figure                        # -> convergence.png, landscape.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from passwmr.falsify import CLAIMS, falsify

HERE = Path(__file__).parent
BUDGETS = (1000, 10000)
METHODS = ("cma-es", "random")


def rate(box: str, robots: int, claim: str) -> dict:
    r = falsify(HERE / f"{box}.toml", claim=claim, budget=robots, seed=0, method="random", all=True,
                shrink_first=False)  # fmt: skip
    s = r.search
    counted = s["hypothesis_ok"] & (s["status"] == "ok")
    out = {
        "box": box, "robots": len(s), "counted": int(counted.sum()),
        "status": {k: int(v) for k, v in s["status"].value_counts().items()},
        "seconds": round(r.seconds, 1),
        "fails": {c: int((counted & s[f"fails_{c}"].fillna(False).astype(bool)).sum()) for c in CLAIMS},
    }  # fmt: skip
    s.loc[counted & s[f"fails_{claim}"].fillna(False).astype(bool)].to_parquet(
        HERE / f"rate-{box}-fails.parquet"
    )
    (HERE / f"rate-{box}.json").write_text(json.dumps(out, indent=1) + "\n")
    return out


def table(box: str, seeds: int, claim: str) -> pd.DataFrame:
    rows = []
    for method in METHODS:
        for budget in BUDGETS if method == "cma-es" else BUDGETS[-1:]:
            for seed in range(seeds):
                r = falsify(HERE / f"{box}.toml", claim=claim, budget=budget, seed=seed, method=method,
                            shrink_first=False)  # fmt: skip
                best = r.search.groupby("simulation")["objective"].min().cummin()
                rows.append({"box": box, "method": method, "budget": budget, "seed": seed, "first": r.first,
                             "simulations": r.simulations, "seconds": r.seconds,
                             "best": best.to_numpy()})  # fmt: skip
                print(box, method, budget, seed, r.first, f"{r.seconds:.1f} s", flush=True)
    frame = pd.DataFrame(rows)
    frame.to_parquet(HERE / f"table-{box}.parquet")
    return frame


def report() -> str:
    head = "| box | random failure rate | method | budget | found (of 10 seeds) | median sims to the first |"
    lines = [head, "|---|---:|---|---:|---:|---:|"]
    for path in sorted(HERE.glob("table-*.parquet")):
        t = pd.read_parquet(path)
        box = t["box"].iloc[0]
        info = json.loads((HERE / f"rate-{box}.json").read_text())
        fails = info["fails"]["phi_decreasing"]
        rate_text = f"{fails} / {info['counted']:,} = {fails / info['counted']:.1e}"
        for method in METHODS:
            for budget in BUDGETS:
                sub = (
                    t[t["method"] == method]
                    if method == "random"
                    else t[(t["method"] == method) & (t["budget"] == budget)]
                )
                # random: the first `budget` points of a 10,000 run are the run of that budget
                first = sub["first"].where(sub["first"] <= budget)
                found = int(first.notna().sum())
                # the median over every seed, a seed without a find counting as more than the budget
                med = np.median(first.fillna(np.inf).to_numpy(float))
                shown = f"{med:,.0f}" if np.isfinite(med) else f"> {budget:,}"
                lines.append(
                    f"| {box} | {rate_text} | {method} | {budget:,} | {found} / {len(sub)} | {shown} |"
                )
    return "\n".join(lines)


def figure() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tables = [pd.read_parquet(p) for p in sorted(HERE.glob("table-*.parquet"))]
    fig, axes = plt.subplots(1, len(tables), figsize=(5.5 * len(tables), 4.2), squeeze=False)
    for ax, t in zip(axes[0], tables, strict=True):
        for method, color in (("cma-es", "tab:blue"), ("random", "tab:gray")):
            runs = t[(t["method"] == method) & (t["budget"] == BUDGETS[-1])]
            for _, run in runs.iterrows():
                best = np.asarray(run["best"], dtype=float)
                ax.plot(np.arange(1, len(best) + 1), best, color=color, lw=0.8, alpha=0.6)
            ax.plot([], [], color=color, label=f"{method} (10 seeds)")
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xscale("log"), ax.set_ylim(-0.1, 0.6)
        ax.set_xlabel("robot simulations"), ax.set_ylabel("best objective so far (tanh of the margin)")
        ax.set_title(f"{t['box'].iloc[0]}: phi_decreasing, budget {BUDGETS[-1]:,}")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "convergence.png", dpi=110)

    # The margin along lines through box B's shrunk counterexample: a sawtooth
    from mechanism import EXAMPLE

    import passwmr
    from passwmr.falsify.margins import margins

    fig, axes = plt.subplots(1, 3, figsize=(14, 3.6))
    for ax, (name, lo, hi) in zip(
        axes, (("b", 20, 35), ("theta0", -0.3, 0.7), ("k_w", 500, 2000)), strict=True
    ):
        values = np.linspace(lo, hi, 301)
        r = passwmr.simulate({**EXAMPLE, name: values}, dt=1e-3, t_end=3.0, log_switches=4096)
        m = margins(r.summary.reset_index(drop=True), r.switches)["margin_phi_decreasing"].to_numpy()
        ax.plot(values, m, lw=0.9)
        ax.axhline(0, color="k", lw=0.8)
        ax.axvline(EXAMPLE[name], color="tab:red", lw=0.8, ls=":")
        ax.set_xlabel(name), ax.set_ylabel("margin_phi_decreasing")
    fig.suptitle("box B's shrunk counterexample (dotted), one column varied: the margin falls to a cliff")
    fig.tight_layout()
    fig.savefig(HERE / "landscape.png", dpi=110)


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=["rate", "table", "report", "figure"])
    p.add_argument("box", nargs="?")
    p.add_argument("--robots", type=int, default=100_000)
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--claim", default="phi_decreasing")
    a = p.parse_args()
    if a.what == "rate":
        print(rate(a.box, a.robots, a.claim))
    elif a.what == "table":
        table(a.box, a.seeds, a.claim)
    elif a.what == "report":
        print(report())
    else:
        figure()
