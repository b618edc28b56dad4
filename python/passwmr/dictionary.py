"""The data dictionary: every column of a Result, a TeamResult and a sweep dataset, with its unit and
meaning. The column lists come from the code that writes the tables (the tests compare them with
the columns of real runs, and docs/columns.md with `markdown()`), so the dictionary cannot drift.
The input columns' tables of docs/semantics.md and docs/team.md are the core's registry, rendered.

    python -m passwmr.dictionary > docs/columns.md
    python -m passwmr.dictionary inputs        # the table of docs/semantics.md, "Input columns"
    python -m passwmr.dictionary team-inputs   # the table of docs/team.md, "Input: the long table"
"""

from __future__ import annotations

import sys

from ._docs import shown
from ._result import SUMMARY_OUTPUTS, SWITCH_COLUMNS, TRAJECTORY_COLUMNS
from ._robots import COLUMNS
from .team import _result as team_result
from .team._columns import COLUMNS as TEAM_COLUMNS
from .team._columns import REQUIRED as TEAM_REQUIRED
from .team._columns import ROBOT_COLUMNS, TEAM_LEVEL

__all__ = ["DESCRIPTIONS", "input_table", "markdown", "tables", "team_input_table"]

# Design coordinates of a sweep robot (sweep/sampling.py): robot = (sample * replicates + replicate)
# * n_arms + arm, sample = draw * n_grid + grid_point.
_IDS = {
    "robot": ("", "the robot's id in the sweep, 0..n_robots-1 (in a Result: its row in the input table)"),
    "team": ("", "the team's id (in the sweep, 0..n_teams-1; in a TeamResult, the input's team column)"),
    "sample": ("", "the parameter set: draw * n_grid + grid_point; every replicate and arm of a "
               "sample shares its [params] values"),
    "draw": ("", "the draw of the sampled [params] (random, sobol or lhs), 0..samples-1"),
    "grid_point": ("", "the point of the product of the grid axes, the last axis varying fastest"),
    "replicate": ("", "the replicate: [initial] is drawn per (draw, replicate), so every grid point "
                  "and arm of one draw and replicate starts from the same state (paired comparisons)"),
    "arm": ("", "the arm, an index into the spec's (supervisor, decouple, controller) settings "
            "(teams: (graph, supervisor, decouple)); robots of one sample and replicate differ only in it"),
    "supervisor": ("", '"theorem", "dwell", "strict", "rotating", or "none" for the polar baseline'),
    "decouple": ("", "whether the control cancels the Coriolis terms (the decoupling term of (6))"),
    "controller": ("", '"switching" (the law (6)) or "polar" (the baseline)'),
    "graph": ("", '"chain" or "complete": the coupling of the team potentials'),
}  # fmt: skip

_INPUTS = {
    "radius": ("m", "the start's distance from the goal (x_d, y_d), when [initial] gives it in polar form"),
    "bearing": ("rad", "the start's bearing about the goal, when [initial] gives it in polar form"),
    "n": ("", "team size"), "spread": ("m", "the team's initial spread (the sweep's [team] spread)"),
    "t_end": ("s", "the team's horizon: sweep.t_end * (n/2)^t_end_power"),
    "p_e_norm0": ("m", "||p_e|| at t = 0"), "phi_v0": ("J", "phi_bar_v at t = 0"),
}  # fmt: skip

_OUTPUTS = {
    "c_m": ("m/sqrt(J)", "the constant of (13) as used: the input, or the bound (15) when the input is NaN "
            "(NaN under dwell when the bound is not > 0)"),
    "x": ("m", "final x (at t_end, or where the run stopped)"), "y": ("m", "final y"),
    "theta": ("rad", "final heading (not wrapped)"), "v": ("m/s", "final forward speed"),
    "w": ("rad/s", "final turn rate"), "sigma": ("", "switching signal (final; in a log: the new one)"),
    "phi": ("J", "phi_v = k_v/2 |p - p_d|^2 (final, at a switch, or at a recorded step)"),
    "kappa_v": ("J", "kinetic energy m v^2/2 (teams: summed over the robots)"),
    "n_switch": ("", "switches in [0, t_end]; at most floor(t_end/tau_d) with a dwell"),
    "n_switch_inside": ("", "switches with phi <= delta_o^2 (inside L)"),
    "t_last_switch": ("s", "time of the last switch (NaN: none)"),
    "t_enter": ("s", "first time of the final unbroken stay in L (NaN: outside L at t_end, censored)"),
    "kappa_max": ("J", "condition 1)'s bound 2 b^2 c_m^2 delta_o^2/m"),
    "phi_decreasing": ("", "phi at the switches outside L is strictly decreasing (Theorem 1); true for < 2"),
    "premise_all": ("", "every switch met conditions 1)-2) (Theorem 1 applies in full); true with no switch"),
    "ratio_min": ("m/sqrt(J)", "smallest dist(p, M_new)/sqrt(phi) over the switches outside L "
                  "(NaN: none); (13) asks >= c_m"),
    "effort": ("N^2 s", "integral of u_v^2 + u_w^2 (mixed units: N and N m)"),
    "energy_drift": ("", "largest relative drift of the energy balance (passivity (3) under (6)) over the "
                     "run: RK4's error, falling as dt^4 (NaN: not checked: noise, tau_max, t_c, polar)"),
    "t_inaccurate": ("s", "first time the energy drift exceeded 1e-3 (NaN: never)"),
    "margin_phi_decreasing": ("", "least drop/(|drop| + kappa_v(t_i)) of phi between consecutive switches "
                              "outside L: <= 0 where phi_decreasing fails; 1 with fewer than two"),
    "margin_at_most_one_inside": ("", "second smallest phi/delta_o^2 - 1 over the switches to sigma = 1: "
                                  "<= 0 where two switches were inside L; inf with fewer than two"),
    "margin_premise": ("", "least min(1 - kappa_v/kappa_max, 1 - dist/delta_m) over the switches: < 0 where "
                       "premise_all fails; inf with no switch, NaN where kappa_max is NaN"),
    "margin_entered": ("", "1 - phi/delta_o^2 at t_end: < 0 outside L"),
    "margin_ratio": ("", "ratio_min/c_m - 1: < 0 where (13) failed at a switch outside L; inf with none"),
    "theta_ref": ("rad", "the spring reference of (6) (final, or at a recorded step): theta_sigma, or the "
                  "rotating supervisor's theta_ref(t) (not wrapped)"),
    "n_stop": ("", "how often theta_ref halted on theta1 + 2 pi n (rotating supervisor; 0 otherwise)"),
    "t_stop": ("s", "the instant theta_ref last halted, if it stands halted at t_end (NaN otherwise)"),
    "status": ("", '"ok", "diverged" (a state stopped being finite), "collided" (left the free space) or '
               '"inaccurate" (broke the energy balance; the run went on)'),
    "cm_bound": ("m/sqrt(J)", "the bound (15) for the geometry, whatever c_m was used (NaN in a sphere world "
                 "or where delta_m > alpha delta_o)"),
    "level_radius": ("m", "alpha delta_o, the radius of L (alpha = sqrt(2/k_v))"),
    "decoupled": ("", "the decoupling term was on, or d = 0"),
    "hypothesis_ok": ("", "Theorem 1's hypotheses: c_m > 0, c_m delta_o >= factor delta_m, decoupled "
                      "(false for the baseline)"),
    "entered": ("", "final phi <= delta_o^2 (in L at t_end); false is censoring, not a counter-example"),
    "at_most_one_inside": ("", "n_switch_inside <= 1 (Theorem 1)"),
    "settled": ("", "entered, sigma = 1 and |theta - theta1| <= theta_tol at t_end"),
    "ratio_min_over_c_m": ("", "ratio_min / c_m: >= 1 means (13) held at every switch outside L"),
    "rho": ("m", "final distance to the goal"),
    "heading_error": ("rad", "theta - theta1 wrapped to (-pi, pi]"),
    "p_e_norm": ("m", "||p_e||, the team's position disagreement (docs: Teams)"),
    "theta_e_norm": ("rad", "||theta_e||, the team's heading disagreement"),
    "phi_v": ("J", "the team potential phi_bar_v"), "phi_w": ("J", "the team heading potential phi_bar_w"),
    "dist": ("m", "distance to M_sigma (in a log: to the old one, condition 2); teams: in p_e space"),
    "theta_err_max": ("rad", "largest |theta - theta1| over the team's robots at t_end"),
    "i": ("", "the switch's ordinal, 1-based (t_i of the paper)"),
    "k": ("", "the step, 1-based (t = k dt)"), "t": ("s", "time k dt"),
    "ratio": ("m/sqrt(J)", "dist(p, M_new)/sqrt(phi) at the switch"),
    "premise": ("", "conditions 1) and 2) held at the switch"),
    "row": ("", "the robot's row in the input table"),
}  # fmt: skip

# The input columns' units and docs are the core's registry's (passwmr.COLUMNS, passwmr.team.COLUMNS);
# the ids and c_m (as used) are described as the tables report them.
_REGISTRY = {name: (c.unit, c.doc) for table in (COLUMNS, TEAM_COLUMNS) for name, c in table.items()}
DESCRIPTIONS: dict[str, tuple[str, str]] = {**_REGISTRY, **_IDS, **_INPUTS, **_OUTPUTS}

_TEAM_IDS = ("team", "sample", "draw", "grid_point", "replicate", "arm", "graph", "supervisor", "decouple")
_TEAM_INPUTS = ("n", "spread", "t_end", "p_e_norm0", "phi_v0", "cm_bound")
_TEAM_CLAIMS = ("theta_err_max", "decoupled", "hypothesis_ok", "entered", "at_most_one_inside", "settled")


def tables() -> dict[str, tuple[str, ...]]:
    """The columns of each table, in order. A sweep's robots table has radius and bearing only
    when its [initial] gives the start in polar form."""
    from .sweep.bounds import BOUND_COLUMNS
    from .sweep.runner import ID_COLUMNS

    inputs = tuple(c for c in COLUMNS if c != "c_m")
    team_inputs = tuple(c for c in TEAM_LEVEL if c != "c_m")
    return {
        "Result.summary": (*inputs, *SUMMARY_OUTPUTS),
        "Result.switches": SWITCH_COLUMNS,
        "Result.trajectory": TRAJECTORY_COLUMNS,
        "TeamResult.summary": ("team", "n", *team_inputs, *team_result.SUMMARY_OUTPUTS),
        "TeamResult.robots": ("team", "robot", "row", *ROBOT_COLUMNS, *team_result.ROBOT_OUTPUTS),
        "TeamResult.switches": team_result.SWITCH_COLUMNS,
        "TeamResult.trajectory": team_result.TRAJECTORY_COLUMNS,
        "TeamResult.team_trajectory": team_result.TEAM_TRAJECTORY_COLUMNS,
        "Dataset.robots": (*ID_COLUMNS, "radius", "bearing", *inputs, *SUMMARY_OUTPUTS, *BOUND_COLUMNS),
        "Dataset.switches": SWITCH_COLUMNS,
        "TeamDataset.teams": (
            *_TEAM_IDS, *_TEAM_INPUTS, *team_inputs, *team_result.SUMMARY_OUTPUTS, *_TEAM_CLAIMS,
        ),
        "TeamDataset.switches": team_result.SWITCH_COLUMNS,
    }  # fmt: skip


_INTRO = """# Data dictionary

Every column of the tables passwmr returns and writes, with its unit and meaning. Generated from
the code by `python -m passwmr.dictionary` (a test checks that this page and the columns of real
runs agree). The exact definitions, step by step: [Semantics](semantics.md).

How the ids of a sweep relate: `robot = (sample * replicates + replicate) * n_arms + arm` and
`sample = draw * n_grid + grid_point`. A *draw* is one point of the sampled [params]; a *sample*
is a draw at one grid point (one parameter set); a *replicate* is one draw of [initial] for it; the
*arms* run the same robot under each (supervisor, decouple, controller) setting. So every arm of
one sample and replicate starts from the same state, and every grid point of one draw and replicate
shares the sampled values and the start (common random numbers).

In the switch logs, `robot` (or `team`) is the id of the robot in the sweep or its row in a Result.
"""


def markdown() -> str:
    """docs/columns.md."""
    parts = [_INTRO]
    for name, columns in tables().items():
        parts.append(f"\n## {name}\n\n| column | unit | meaning |\n|---|---|---|")
        parts += [f"| `{c}` | {DESCRIPTIONS[c][0]} | {_cell(DESCRIPTIONS[c][1])} |" for c in columns]
    return "\n".join(parts) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")  # a bar inside a table cell ends the cell


def input_table() -> str:
    """The input columns of a robot, as docs/semantics.md lists them (a test checks that page)."""
    rows = ["| column | default | unit | rule | meaning |", "|---|---|---|---|---|"]
    rows += [f"| `{c.name}` | {shown(c.default)} | {c.unit} | {_cell(c.rule)} | {_cell(c.doc)} |"
             for c in COLUMNS.values()]  # fmt: skip
    return "\n".join(rows) + "\n"


def team_input_table() -> str:
    """The long table of a team batch, as docs/team.md lists it (a test checks that page)."""
    rows = ["| column | level | default | unit | rule | meaning |", "|---|---|---|---|---|---|"]
    for c in TEAM_COLUMNS.values():
        default = shown(c.default) if c.default is not None or c.name in TEAM_REQUIRED else "input order"
        rows.append(f"| `{c.name}` | {c.level} | {default} | {c.unit} | {_cell(c.rule)} | {_cell(c.doc)} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    pick = {"inputs": input_table, "team-inputs": team_input_table}
    print((pick[sys.argv[1]] if len(sys.argv) > 1 else markdown)(), end="")
