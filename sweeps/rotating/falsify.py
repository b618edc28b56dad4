"""The falsifier against the rotating supervisor (sweeps/rotating/README.md, "Falsified"): on
box-fast.toml (omega_r >= 4 rad/s, where every robot of the sweep was in L by 30 s), search for a
robot that is not in L at t_end, with the default method and with random sampling, over seeds.

    python sweeps/rotating/falsify.py [--seeds 5] [--budget 10000]   # -> falsify.parquet, the table
    python sweeps/rotating/falsify.py --report                      # the README's lines, stored results

Then every counterexample found is run again to 4 t_end (falsify-fails.parquet), and its t_enter is
set against the quasi-static prediction of docs/presets.md, ln(phi_v(0)/delta_o^2) k_v / (2 b omega_r^2):
is the robot stuck, or only slow?
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from plots import quasi_static  # this folder's, as the script runs from it

import passwmr
from passwmr.falsify import CLAIMS, falsify

HERE = Path(__file__).parent
CLAIM = "entered"


def run(seeds: int, budget: int) -> pd.DataFrame:
    rows, fails = [], []
    for method in ("subset", "random"):
        for seed in range(seeds):
            r = falsify(HERE / "box-fast.toml", claim=CLAIM, budget=budget, seed=seed, method=method,
                        all=True, shrink_first=False)  # fmt: skip
            s = r.search
            counted = s["counted"]
            least = s[CLAIMS[CLAIM]].where(counted)
            worst = s.loc[least.idxmin()]
            fails.append(r.counterexamples.assign(method=method, seed=seed))
            rows.append({"method": method, "seed": seed, "simulations": r.simulations,
                         "counted": int(counted.sum()), "counterexamples": len(r.counterexamples),
                         "first": r.first, "least_margin": float(least.min()),
                         "omega_r_at_least": float(worst["omega_r"]), "seconds": r.seconds})  # fmt: skip
            found = len(r.counterexamples)
            print(method, seed, found, f"{least.min():.4g}", f"{r.seconds:.1f} s", flush=True)
    frame = pd.DataFrame(rows)
    frame.to_parquet(HERE / "falsify.parquet")
    explain(pd.concat(fails, ignore_index=True)).to_parquet(HERE / "falsify-fails.parquet")
    return frame


def explain(c: pd.DataFrame) -> pd.DataFrame:
    """The counterexamples `c` run again to 4 t_end: t_enter against the quasi-static prediction."""
    inputs = {k: c[k].to_numpy() for k in passwmr.COLUMNS if k in c}
    s = passwmr.simulate(inputs, supervisor="rotating", dt=float(c["dt"].iloc[0]),
                         t_end=4 * float(c["t_end"].iloc[0])).summary  # fmt: skip
    out = c.assign(radius=np.hypot(c["x0"] - c["x_d"], c["y0"] - c["y_d"]).to_numpy(),
                   t_enter=s["t_enter"].to_numpy(), n_stop=s["n_stop"].to_numpy())  # fmt: skip
    out["prediction"] = quasi_static(out)
    out["ratio"] = out["t_enter"] / out["prediction"]
    return out


HEADER = (
    "| method | seeds | budget | seeds with a counterexample | counterexamples | median sims to the first"
    " | least margin |"
)


def report() -> str:
    """The README's table and the counterexamples' summary, from the stored results."""
    f = pd.read_parquet(HERE / "falsify.parquet")
    lines = [HEADER, "|---|---:|---:|---:|---:|---:|---:|"]
    for method, g in f.groupby("method", sort=False):
        first = g["first"].dropna()
        median = f"{first.median():,.0f}" if len(first) else "none"
        found, total = int((g["counterexamples"] > 0).sum()), int(g["counterexamples"].sum())
        budget, least = g["simulations"].max(), g["least_margin"].min()
        lines.append(f"| {method} | {len(g)} | {budget:,} | {found} | {total:,} | {median} | {least:.3f} |")
    e = pd.read_parquet(HERE / "falsify-fails.parquet")

    def span(col: str, digits: int) -> str:
        return f"{e[col].min():.{digits}f}-{e[col].max():.{digits}f}"

    lines.append(
        f"{len(e):,} counterexamples: omega_r {span('omega_r', 2)} rad/s, b {span('b', 1)} N s/m,"
        f" start radius {span('radius', 2)} m; run again to 4 t_end, {e['t_enter'].notna().mean():.0%}"
        f" in L by {e['t_enter'].max():.1f} s, each with {int(e['n_stop'].max())} halt;"
        f" t_enter / prediction {span('ratio', 2)} (prediction {span('prediction', 1)} s)."
    )
    return "\n".join(lines)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--budget", type=int, default=10000)
    p.add_argument("--report", action="store_true", help="print the README's lines from the stored results")
    a = p.parse_args()
    if a.report:
        raise SystemExit(print(report()))
    print(run(a.seeds, a.budget).to_string(index=False))
    print(report())
