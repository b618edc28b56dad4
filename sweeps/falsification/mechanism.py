"""Which step of Theorem 1's proof fails for the counterexamples found (sweeps/falsification/README.md).

For each counterexample, the first pair of consecutive switches outside L at which phi_v did not
decrease, t_i and t_j, is rerun with every state recorded, and the proof's steps are measured:

- (13) at t_i: dist(p(t_i), M_new) >= c_m sqrt(phi_v(t_i)) (the summary's ratio against c_m);
- the distance moved, D = |p(t_j) - p(t_i)|, against the proof's D >= c_m sqrt(phi_v(t_i));
- Lemma 1's premise kappa_v(t_i) < 2 b^2 D^2 / m, and its conclusion (12): the dissipation
  int_{t_i}^{t_j} b v^2 dt > kappa_v(t_i), with the bound the lemma's proof gives for it,
  b D sqrt(2 kappa_v(t_i) / m);
- the dissipation itself from (11), phi_v(t_i) + kappa_v(t_i) - phi_v(t_j) - kappa_v(t_j) (exact for
  the decoupled law; the run's energy balance bounds its error), checked by the trapezoid rule over
  the recorded states.

    python sweeps/falsification/mechanism.py      # -> mechanism.csv, mechanism.png
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

import passwmr

HERE = Path(__file__).parent
# The shrunk counterexample of box B (passwmr falsify sweeps/falsification/box-b.toml --budget 400)
EXAMPLE = {"m": 1.0, "inertia": 1.0, "d": 0.05, "k_v": 2.0e4, "delta_o": 10.0, "delta_m": 0.005,
           "theta1": 0.0, "b": 27.0, "b_w": 100.0, "k_w": 1000.0, "theta2": 0.86, "tau_d": 0.06,
           "x0": 0.54, "y0": 0.23, "theta0": 0.22}  # fmt: skip


def offending_pair(switches: pd.DataFrame, level: float) -> tuple[int, int] | None:
    o = switches[switches["phi"] > level]
    for a, b in zip(o.index[:-1], o.index[1:], strict=True):
        if o.at[b, "phi"] >= o.at[a, "phi"]:
            return a, b
    return None


def measure(robot: dict, dt: float = 1e-3, t_end: float = 5.0, switching: str = "event") -> dict | None:
    r = passwmr.simulate(robot, dt=dt, t_end=t_end, log_switches=4096, switching=switching)
    s, w = r.summary.iloc[0], r.switches
    pair = offending_pair(w, robot["delta_o"] ** 2)
    if pair is None:
        return None
    i, j = w.loc[pair[0]], w.loc[pair[1]]
    end = float(j["k"]) * dt + dt / 2  # the step holding t_j
    full = passwmr.simulate(robot, dt=dt, t_end=end, log_switches=4096, record_every=1, switching=switching)
    tr = full.trajectory
    seg = tr[(tr["k"] >= i["k"]) & (tr["k"] <= j["k"])]
    b, m = robot["b"], robot["m"]
    v = seg["v"].to_numpy()
    trapezoid = float(np.sum(0.5 * (b * v[1:] ** 2 + b * v[:-1] ** 2)) * dt)
    # the dissipation by passivity (10): V_v = kappa_v + phi_v loses exactly int b v^2 dt (decoupled
    # law), which the run's energy balance checks; the trapezoid over the recorded states agrees to O(dt^2)
    dissipated = float(i["phi"] + i["kappa_v"] - j["phi"] - j["kappa_v"])
    step = np.hypot(np.diff(seg["x"].to_numpy()), np.diff(seg["y"].to_numpy()))
    D = float(np.hypot(j["x"] - i["x"], j["y"] - i["y"]))
    c_m, kappa_i = float(s["c_m"]), float(i["kappa_v"])
    return {
        "t_i": float(i["t"]), "t_j": float(j["t"]), "switch_i": int(i["i"]), "switch_j": int(j["i"]),
        "phi_i": float(i["phi"]), "phi_j": float(j["phi"]), "kappa_i": kappa_i,
        "kappa_j": float(j["kappa_v"]),
        "kappa_max": float(s["kappa_max"]), "c_m": c_m, "ratio_i": float(i["ratio"]),
        "holds_13": bool(i["ratio"] >= c_m), "premise_i": bool(i["premise"]), "premise_j": bool(j["premise"]),
        "D": D, "path": float(step.sum()), "c_m_sqrt_phi_i": c_m * np.sqrt(float(i["phi"])),
        "lemma_premise": bool(kappa_i < 2 * b**2 * D**2 / m), "dissipated": dissipated,
        "lemma_bound": b * D * np.sqrt(2 * kappa_i / m), "lemma_holds": bool(dissipated > kappa_i),
        "dissipated_trapezoid": trapezoid, "energy_drift": float(s["energy_drift"]), "switching": switching,
    }  # fmt: skip


def figure(robot: dict, rows: pd.DataFrame, path: Path, switching: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = passwmr.simulate(robot, dt=1e-3, t_end=1.2, log_switches=64, record_every=1, switching=switching)
    tr, w = r.trajectory, r.switches
    pair = offending_pair(w, robot["delta_o"] ** 2)
    i, j = w.loc[pair[0]], w.loc[pair[1]]
    fig, ax = plt.subplots(2, 2, figsize=(11, 8.5))
    a = ax[0, 0]
    late = tr[tr["t"] >= 0.2]  # after the first, underdamped transient
    a.plot(late["x"], late["y"], lw=0.8, color="k", label="path, t >= 0.2 s")
    radius = np.sqrt(2 / robot["k_v"]) * robot["delta_o"]
    a.add_patch(plt.Circle((0, 0), radius, fill=False, ls="--", color="tab:green", label="L"))
    for th, name, c in ((robot["theta1"], "M_1", "tab:blue"), (robot["theta2"], "M_2", "tab:orange")):
        d = np.array([-np.sin(th), np.cos(th)])  # M_sigma is the line through 0 normal to theta_sigma
        a.plot([-0.2 * d[0], 0.2 * d[0]], [-0.2 * d[1], 0.2 * d[1]], color=c, lw=1, label=name)
    a.scatter(w["x"], w["y"], s=12, color="tab:red", zorder=3, label="switches")
    a.annotate("t_i", (i["x"], i["y"]), xytext=(5, 5), textcoords="offset points")
    a.annotate("t_j", (j["x"], j["y"]), xytext=(5, -12), textcoords="offset points")
    a.set_xlim(-0.15, 0.25), a.set_ylim(-0.05, 0.25), a.set_aspect("equal")
    a.set_title("path (x, y) [m]: the first switch comes at speed"), a.legend(fontsize=7, loc="upper right")

    a = ax[0, 1]
    a.plot(tr["t"], tr["phi"], label="phi_v")
    a.plot(tr["t"], tr["phi"] + tr["kappa_v"], label="phi_v + kappa_v (non-increasing)", lw=0.8)
    a.plot(tr["t"], tr["kappa_v"], label="kappa_v")
    a.axhline(robot["delta_o"] ** 2, color="tab:green", ls="--", lw=0.8, label="delta_o^2")
    for t in w["t"]:
        a.axvline(t, color="tab:red", lw=0.5)
    a.set_ylim(0, 125), a.set_xlim(0.15, 1.2), a.set_xlabel("t [s]")
    a.set_title(f"phi_v(t_i) = {i['phi']:.3f} < phi_v(t_j) = {j['phi']:.3f}"), a.legend(fontsize=7)

    a = ax[1, 0]
    seg = tr[(tr["k"] >= i["k"]) & (tr["k"] <= j["k"])]
    b, m, kappa_i = robot["b"], robot["m"], i["kappa_v"]
    energy = (seg["phi"] + seg["kappa_v"]).to_numpy()
    cum = energy[0] - energy  # what the damping took since t_i, by (10)
    dist = np.hypot(seg["x"] - i["x"], seg["y"] - i["y"]).to_numpy()
    a.plot(seg["t"], cum, label="int_{t_i}^t b v^2 dt (dissipated)")
    a.plot(
        seg["t"], b * dist * np.sqrt(2 * kappa_i / m), label="Lemma 1's bound b D(t) sqrt(2 kappa_v(t_i)/m)"
    )
    a.axhline(kappa_i, color="k", ls=":", label="kappa_v(t_i)")
    a.plot(seg["t"], seg["phi"] - i["phi"], label="phi_v(t) - phi_v(t_i)", lw=0.8)
    a.set_xlabel("t [s]"), a.set_title("between t_i and t_j: the damping spends less than kappa_v(t_i)")
    a.legend(fontsize=7)

    a = ax[1, 1]
    a.scatter(rows["lemma_bound"] / rows["kappa_i"], rows["dissipated"] / rows["kappa_i"], s=14)
    a.axhline(1, color="k", ls=":", lw=0.8)
    a.axvline(1, color="k", ls=":", lw=0.8)
    a.set_xlabel("Lemma 1's bound / kappa_v(t_i)  (> 1: the lemma promises (12))")
    a.set_ylabel("dissipated / kappa_v(t_i)  (< 1: (12) fails)")
    a.set_title(f"every counterexample found ({len(rows)}): (12) fails under its premise")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    rows = []
    for path in sorted(HERE.glob("rate-*-fails.parquet")):
        box = path.name.split("-fails")[0].removeprefix("rate-")
        switching = "grid" if box.endswith("-grid") else "event"
        for _, row in pd.read_parquet(path).iterrows():
            # a column added after the row was stored (omega_r) takes its default, as in simulate
            robot = {k: float(row[k]) for k in passwmr.COLUMNS if k in row}
            got = measure(robot, t_end=5.0, switching=switching)
            if got is not None:
                rows.append({"box": box, "simulation": int(row["simulation"]), **got})
    # the shrunk counterexample was found on the grid (with located switches its phi_v decreases)
    rows.append({"box": "example", "simulation": -1, **measure(EXAMPLE, switching="grid")})
    table = pd.DataFrame(rows)
    table.to_csv(HERE / "mechanism.csv", index=False, float_format="%.6g")
    figure(EXAMPLE, table, HERE / "mechanism.png", switching="grid")
    print(table[["box", "switch_i", "holds_13", "premise_i", "lemma_premise", "lemma_holds", "D",
                 "c_m_sqrt_phi_i", "kappa_i", "kappa_max", "dissipated", "dissipated_trapezoid",
                 "lemma_bound"]]
          .to_string())  # fmt: skip


if __name__ == "__main__":
    main()
