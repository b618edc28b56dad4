"""The workloads users run, for benchmarks/throughput.py (issue 16): each built from passwmr's own inputs,
run through passwmr and through a numba kernel of the same algorithm, and compared robot for robot.

- main: the default sweep's robots (sweeps/default.toml, sampled by passwmr.sweep.sampling, so they are
  the sweep's robots 0..n-1, both arms: the theorem and the dwell supervisor), over the spec's 30 s;
- team: fig6-like teams (passwmr.team.presets.fig6's team-level gains) of 4 and of 16 robots, chain
  and complete graphs, through passwmr.team.simulate_team and benchmarks/numba_team.py;
- noise: the robustness-noise sweep's robots (sweeps/robustness-noise.toml: grids of position,
  heading and velocity noise), through the noisy numba kernel with the same SplitMix64 streams.

Each `run_*` returns the summary columns that are compared; `compare_*` says how two runs differ.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import passwmr

ROOT = Path(__file__).resolve().parents[1]
STATE = ("x", "y", "theta", "v", "w")
# Summary columns that must be equal (NaN equal to NaN), not merely close.
EXACT = ("n_switch", "n_switch_inside", "sigma", "t_last_switch", "t_enter", "status")
TEAM_EXACT = ("n_switch", "n_switch_inside", "sigma", "t_last_switch", "t_enter", "status")
TOLERANCE = 1e-9  # on the final state; passwmr's sin/cos is its own polynomial, a few ulp from libm's
EFFORT_TOLERANCE = 1e-9  # relative
# Below this a square is subnormal (2^-1022 ~ 2.2e-308): the split of the main job's robots.
SUBNORMAL_SQUARE = 1e-154


# -- the inputs -------------------------------------------------------------------------------------


def sweep_arms(spec_file: str, n: int) -> tuple[object, list[tuple[dict, dict]]]:
    """Robots 0..n-1 of a sweep spec as passwmr.sweep.runner runs them: per arm, (simulate's inputs,
    simulate's settings, the spec's log_switches included); and the spec."""
    from passwmr.sweep import sampling
    from passwmr.sweep import spec as spec_module

    spec = spec_module.parse_file(ROOT / "sweeps" / spec_file)
    n = min(n, spec.n_robots)
    where, cols = sampling.robots(spec, 0, n)
    arms = []
    for arm in range(len(spec.arm_settings)):
        mask = where.arm == arm
        if mask.any():
            settings = {**spec.settings(arm), "log_switches": spec.log_switches}
            arms.append((sampling.simulate_inputs(cols, mask), settings))
    return spec, arms


def teams(n_teams: int, size: int, graph: str, seed: int = 6) -> dict[str, np.ndarray]:
    """n_teams fig6-like teams of `size` robots (rows grouped by team, in chain order).

    fig6's team-level gains (b = 2, b_w = 3, k_w = 4, k_v = 2, k_theta = 1, theta1 = 0,
    theta2 = pi/2, delta_o = 0.1, "theorem"), random plants about fig6's (m in [0.8, 1.2], inertia in
    [0.9, 1.1], d in [0, 0.2]) and starts over its 4.5 m square, headings in (-pi, pi). Two changes
    keep every configuration switching: delta_m is set so that s = delta_m/(alpha_hi delta_o) is
    fig6's 0.1 (the complete graph's team bound on c_m needs a narrower strip: for 16 robots fig6's
    0.01 gives s > 1, which "theorem" refuses); and the 16-robot chain has k_v = 30, so that its
    slowest spring mode k_v (2 - 2 cos(pi/16)) is about fig6's 4-robot chain's (with k_v = 2 it
    takes minutes to reach a strip).
    """
    rng = np.random.default_rng([seed, size, len(graph)])
    rows = n_teams * size
    k_v = 2.0
    if graph == "chain" and size > 4:
        k_v = round(2.0 * (2 - 2 * math.cos(math.pi / 4)) / (2 - 2 * math.cos(math.pi / size)))
    a_hi = 1.0 if graph == "chain" else size / (2 - 2 * math.cos(math.pi / size))
    alpha_hi = math.sqrt(2 / (k_v * a_hi))
    columns = {
        "team": np.repeat(np.arange(n_teams, dtype=np.float64), size),
        "robot": np.tile(np.arange(size, dtype=np.float64), n_teams),
        "x0": rng.uniform(-2.25, 2.25, rows),
        "y0": rng.uniform(-2.25, 2.25, rows),
        "theta0": rng.uniform(-math.pi, math.pi, rows),
        "v0": np.zeros(rows),
        "w0": np.zeros(rows),
        "m": rng.uniform(0.8, 1.2, rows),
        "inertia": rng.uniform(0.9, 1.1, rows),
        "d": rng.uniform(0.0, 0.2, rows),
    }
    team_level = {"sigma0": 1.0, "b": 2.0, "b_w": 3.0, "k_w": 4.0, "k_v": k_v, "k_theta": 1.0, "theta1": 0.0,
                  "theta2": math.pi / 2, "delta_o": 0.1, "delta_m": 0.1 * alpha_hi * 0.1, "tau_d": 0.0,
                  "c_m": math.nan}  # fmt: skip
    columns.update({k: np.full(rows, v) for k, v in team_level.items()})
    return columns


# -- the runs ---------------------------------------------------------------------------------------


def run_arms(arms, threads=None, switching=None) -> dict[str, np.ndarray]:
    """Every arm through passwmr.simulate (as the sweep calls it), the summaries concatenated by arm;
    `switching` in place of the spec's where given."""
    parts = []
    for inputs, settings in arms:
        chosen = settings if switching is None else {**settings, "switching": switching}
        result = passwmr.simulate(inputs, **chosen, threads=threads)
        parts.append({name: result.summary[name].to_numpy() for name in (*STATE, *EXACT, "effort")})
    return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}


def run_arms_numba(arms) -> dict[str, np.ndarray]:
    import numba_kernel

    parts = [numba_kernel.simulate(inputs, dt=s["dt"], t_end=s["t_end"], supervisor=s["supervisor"])
             for inputs, s in arms]  # fmt: skip
    return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}


def run_team(columns, graph, t_end, dt, threads=None) -> dict[str, np.ndarray]:
    from passwmr.team import simulate_team

    result = simulate_team(columns, graph=graph, dt=dt, t_end=t_end, log_switches=0, threads=threads)
    out = {name: result.summary[name].to_numpy() for name in TEAM_EXACT}
    out.update({name: result.robots[name].to_numpy() for name in STATE})
    return out


def run_team_numba(columns, graph, t_end, dt) -> dict[str, np.ndarray]:
    import numba_team

    summary, robots = numba_team.simulate_team(columns, graph=graph, dt=dt, t_end=t_end)
    return {**summary, **robots}


# -- agreement --------------------------------------------------------------------------------------


def _same(name, x, y):
    x, y = np.asarray(x), np.asarray(y)
    if name == "status":
        return x.astype(str) == y.astype(str)
    if x.dtype.kind == "f" or y.dtype.kind == "f":
        return (x == y) | (np.isnan(x.astype(float)) & np.isnan(y.astype(float)))
    return x == y


def compare(a: dict, b: dict, exact=EXACT, effort=True) -> dict:
    """How two runs differ: mismatches per exact column (count and the first robots), the largest
    final-state deviation, and (single robots) the largest relative effort deviation."""
    mismatches = {}
    for name in exact:
        bad = np.flatnonzero(~_same(name, a[name], b[name]))
        if bad.size:
            mismatches[name] = {"count": int(bad.size), "first": bad[:10].tolist()}
    deviation = max(float(np.max(np.abs(np.asarray(a[c], float) - np.asarray(b[c], float)), initial=0.0))
                    for c in STATE)  # fmt: skip
    out = {"items": len(a[exact[0]]), "mismatches": mismatches, "max_state_deviation": deviation,
           "switches": int(np.sum(a["n_switch"]))}  # fmt: skip
    if effort:
        ea, eb = np.asarray(a["effort"], float), np.asarray(b["effort"], float)
        out["max_effort_rel_deviation"] = float(
            np.max(np.abs(ea - eb) / np.maximum(np.abs(eb), 1e-300), initial=0.0)
        )
    out["ok"] = bool(not mismatches and deviation <= TOLERANCE
                     and out.get("max_effort_rel_deviation", 0.0) <= EFFORT_TOLERANCE)  # fmt: skip
    return out


def describe(detail: dict, what: str = "robot") -> str:
    """The agreement line of one comparison."""
    exact = "n_switch, n_switch_inside, sigma, t_last_switch, t_enter, status"
    effort = detail.get("max_effort_rel_deviation")
    tail = "" if effort is None else f"; effort within {EFFORT_TOLERANCE:g} relative (max {effort:.1e})"
    if detail["ok"]:
        return (f"agreement: OK on every {what} ({detail['items']}; {detail['switches']} switches in all): "
                f"{exact} equal; final states within {TOLERANCE:g} (max |diff| "
                f"{detail['max_state_deviation']:.1e}){tail}")  # fmt: skip
    return (f"agreement: FAILED ({detail['items']} {what}s, {detail['switches']} switches): mismatches "
            f"{detail['mismatches']}; max |state diff| {detail['max_state_deviation']:.1e} (tolerance "
            f"{TOLERANCE:g}){tail}")  # fmt: skip


def decayed(out: dict, arms) -> np.ndarray:
    """Robots with a component of the final state (x - x_d, y - y_d, theta - theta_sigma, v, w) below
    SUBNORMAL_SQUARE in size (zero included: it got there through the subnormals): its squares and
    products are subnormal (the issue's split). Settled robots stop on M_1 with their y error left,
    so a whole-state criterion would find none."""
    inputs = {k: np.concatenate([np.broadcast_to(a[0].get(k, passwmr.DEFAULTS.get(k)), a[0]["x0"].shape)
                                 for a in arms]) for k in ("x_d", "y_d", "theta1", "theta2")}  # fmt: skip
    theta_s = np.where(out["sigma"] == 1, inputs["theta1"], inputs["theta2"])
    parts = [out["x"] - inputs["x_d"], out["y"] - inputs["y_d"], out["theta"] - theta_s, out["v"], out["w"]]
    return np.min(np.abs(np.stack(parts)), axis=0) < SUBNORMAL_SQUARE


def subset_arms(arms, keep: np.ndarray):
    """The arms restricted to the robots `keep` (a mask over the concatenation of the arms)."""
    out, at = [], 0
    for inputs, settings in arms:
        n = len(inputs["x0"])
        mask = keep[at : at + n]
        at += n
        if mask.any():
            out.append(({k: np.ascontiguousarray(v[mask]) for k, v in inputs.items()}, settings))
    return out
