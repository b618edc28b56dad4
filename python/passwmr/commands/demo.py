"""`passwmr demo`: a few hundred random robots under both supervisors, summarized."""

from __future__ import annotations

import time

import numpy as np

from .._simulate import simulate


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo",
        help="simulate a few hundred random robots and print a summary",
        description="Simulate random robots (start 0.5-3 m from the goal, random heading, b in [0.5, 5], "
        "theta2 in [0.3, 1.5] rad, tau_d in {0.5, 1, 2} s, dt = 1e-3 s) under the theorem and the dwell "
        "supervisors, and print per supervisor the share that entered the level set, the switch counts, "
        "the entry time and Theorem 1's claims, with the time each run took.",
    )
    p.add_argument("--robots", type=int, default=400, help="number of robots (default 400)")
    p.add_argument("--seed", type=int, default=1, help="seed of the random robots (default 1)")
    p.add_argument("--t-end", type=float, default=30.0, help="horizon t_end [s] (default 30)")
    p.set_defaults(run=run)


def run(args) -> int:
    rng = np.random.default_rng(args.seed)
    n = args.robots
    radius, bearing = rng.uniform(0.5, 3.0, n), rng.uniform(-np.pi, np.pi, n)
    robots = {
        "x0": radius * np.cos(bearing),
        "y0": radius * np.sin(bearing),
        "theta0": rng.uniform(-np.pi, np.pi, n),
        "b": rng.uniform(0.5, 5.0, n),
        "theta2": rng.uniform(0.3, 1.5, n),
        "tau_d": rng.choice([0.5, 1.0, 2.0], n),
    }
    print(f"{n} robots, dt = 1e-3, t_end = {args.t_end} s, random b, theta2, tau_d and initial conditions")
    for supervisor in ("theorem", "dwell"):
        start = time.perf_counter()
        s = simulate(robots, t_end=args.t_end, supervisor=supervisor, log_switches=0).summary
        seconds = time.perf_counter() - start
        entered = s["t_enter"].notna()
        switches = s["n_switch"]
        print(
            f"  {supervisor:8s} entered L: {entered.mean():6.1%}"
            f"   switches median {switches.median():5.0f} (max {switches.max()})"
            f"   t_enter median {s.loc[entered, 't_enter'].median():6.2f} s"
            f"   premise_all {s['premise_all'].mean():6.1%}"
            f"   phi decreasing {s['phi_decreasing'].mean():6.1%}"
            f"   <=1 switch inside {(s['n_switch_inside'] <= 1).mean():6.1%}   [{seconds:.2f} s]"
        )
    return 0
