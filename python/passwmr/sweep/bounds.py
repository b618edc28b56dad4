"""Bound columns: Theorem 1's hypotheses and claims, as measured for each robot.

`simulate` already reports c_m (as used), kappa_max (condition 1), phi_decreasing and premise_all
(docs/semantics.md). This adds, per robot:

- cm_bound: the bound (15) alpha [sin(psi_o - dpsi) - sin(dpsi)] for the robot's geometry (NaN if
  delta_m > alpha delta_o), whatever c_m was used; NaN in a sphere world, where (15), derived for
  the quadratic potential, does not apply;
- level_radius: alpha delta_o, the radius of the level set L = {phi_v <= delta_o^2} (Fig. 3); in a
  sphere world, where phi_v is quadratic to second order at the goal only, L's radius to that order;
- decoupled: the decoupling term of (6) was on, or d = 0 so that there is nothing to decouple;
- hypothesis_ok: Theorem 1 applies to the robot: c_m > 0, c_m delta_o >= factor * delta_m (the
  paper's "c_m delta_o >> delta_m", with `factor` from the spec, default 10), and decoupled (the
  energy argument (10)-(14) needs (8)-(9) decoupled; Sec. III's last paragraph). A c_m the spec
  sets explicitly is taken as given: that (13) holds for it is the user's claim, measured by
  ratio_min_over_c_m. Always false for the baseline (controller "polar"): the theorem is about (6);
- the claims: entered (final phi_v <= delta_o^2), at_most_one_inside (n_switch_inside <= 1), and
  settled (entered, sigma = 1 and |theta - theta1| <= theta_tol at t_end: theta -> theta_d; for the
  baseline, which has no sigma and wraps angles, entered and |heading_error| <= theta_tol; for the
  rotating supervisor, entered, theta_ref halted (on theta1 + 2 pi n) and |theta - theta_ref| <=
  theta_tol);
- ratio_min_over_c_m: the smallest dist(p, M_new)/sqrt(phi_v) at a switch outside L, over c_m;
  >= 1 means (13) held at every such switch;
- the final errors, comparable across controllers: rho = |(x, y) - (x_d, y_d)| and heading_error =
  theta - theta1 wrapped to (-pi, pi].
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from .._bounds import cm_bound

BOUND_COLUMNS = (
    "cm_bound", "level_radius", "decoupled", "hypothesis_ok", "entered", "at_most_one_inside", "settled",
    "ratio_min_over_c_m", "rho", "heading_error",
)  # fmt: skip

# The claims of Theorem 1 that summarize counts violations of, with the phrase for a violation.
CLAIMS = {
    "entered": "not in L at t_end",
    "at_most_one_inside": "more than one switch inside L",
    "phi_decreasing": "phi_v not decreasing at switches outside L",
}


_READ = (
    "k_v", "c_m", "theta", "theta1", "theta2", "d", "delta_o", "delta_m", "phi", "sigma", "ratio_min",
    "n_switch_inside", "x", "x_d", "y", "y_d", "theta_ref", "t_stop",
)  # fmt: skip


def bound_columns(
    summary: pd.DataFrame | Mapping[str, np.ndarray],
    decouple: np.ndarray,
    factor: float,
    theta_tol: float,
    *,
    polar: bool = False,
    world: bool = False,
) -> dict:
    """The BOUND_COLUMNS for a summary of `simulate` (a frame, or its columns by name: the sweep's
    rows; with `decouple` per robot); `polar`: the robots ran the baseline; `world`: they ran in a
    sphere world."""
    s = {k: np.asarray(summary[k]) for k in _READ}  # only these: a frame's column look-up costs ~20 us
    alpha = np.sqrt(2.0 / s["k_v"])
    c_m = s["c_m"]
    with np.errstate(invalid="ignore"):  # a diverged robot's state may be inf or NaN
        heading = np.pi - np.remainder(np.pi - (s["theta"] - s["theta1"]), 2 * np.pi)  # in (-pi, pi]
        decoupled = np.asarray(decouple, dtype=bool) | (s["d"] == 0.0)
        hypothesis_ok = (c_m > 0) & (c_m * s["delta_o"] >= factor * s["delta_m"]) & decoupled & (not polar)
        entered = s["phi"] <= s["delta_o"] ** 2
        if polar:
            settled = entered & (np.abs(heading) <= theta_tol)
        else:
            settled = entered & (s["sigma"] == 1) & (np.abs(s["theta"] - s["theta1"]) <= theta_tol)
            # the rotating supervisor's target is where theta_ref halted, theta1 + 2 pi n
            halted = np.isfinite(s["t_stop"])
            settled |= entered & halted & (np.abs(s["theta"] - s["theta_ref"]) <= theta_tol)
        ratio = s["ratio_min"] / c_m
    if world:
        bound = np.full(len(c_m), np.nan)
    else:
        bound = cm_bound(s["k_v"], s["theta1"], s["theta2"], s["delta_o"], s["delta_m"])
        bound = np.asarray(bound, dtype=float)
    return {
        "cm_bound": bound,
        "level_radius": alpha * s["delta_o"],
        "decoupled": decoupled,
        "hypothesis_ok": hypothesis_ok,
        "entered": entered,
        "at_most_one_inside": s["n_switch_inside"] <= 1,
        "settled": settled,
        "ratio_min_over_c_m": ratio,
        "rho": np.hypot(s["x"] - s["x_d"], s["y"] - s["y_d"]),
        "heading_error": heading,
    }
