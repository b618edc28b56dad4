"""The full help() text of the public functions defined in modules whose owners keep them short.

`passwmr/__init__.py` sets these as the functions' `__doc__`, so `help(passwmr.simulate)` and the
documentation site (which inspects the live objects) give every argument with its unit and default.
The contract behind them is docs/semantics.md (on the documentation site: "Semantics").
"""

from __future__ import annotations

import math
import textwrap

from ._robots import COLUMNS
from .team._columns import COLUMNS as TEAM_COLUMNS
from .team._columns import ROBOT_COLUMNS, TEAM_LEVEL


def shown(default: float | None) -> str:
    """A default as the docs write it: NaN, inf, pi/2, 0.1; "required" for a required column."""
    if default is None:
        return "required"
    if math.isnan(default):
        return "NaN"
    if default == math.pi / 2:
        return "pi/2"
    text = repr(default)
    return text[:-2] if text.endswith(".0") else text


def _listed(columns, names) -> str:
    """`name [unit] = default, ...` of the columns of the core's registry, wrapped and indented."""
    items = []
    for name in names:
        c = columns[name]
        unit = f" [{c.unit}]" if c.unit else ""
        items.append(f"{name}{unit}" + ("" if c.default is None else f" = {shown(c.default)}"))
    return textwrap.fill(", ".join(items) + ".", width=100, initial_indent="    ", subsequent_indent="    ")


SIMULATE = """Integrate many robots under the control law (6) and a switching supervisor, in parallel.

Each robot is integrated alone (fixed-step RK4, the interpreter released), so the results do not
depend on `threads` or on the other robots of the batch.

Parameters
----------
robots : DataFrame or mapping
    One row per robot: a pandas DataFrame, or a mapping of column name to a scalar or a 1-D array
    (scalars broadcast to the common length). Required: ``x0``, ``y0`` [m], ``theta0`` [rad].
    Every other column of ``passwmr.COLUMNS`` is optional, with its default in
    ``passwmr.DEFAULTS`` (c_m = NaN: the bound (15), ``passwmr.cm_bound``; the robustness options
    are off at theirs):
{defaults}
    The data dictionary on the documentation site lists every column.
dt : float, default 1e-3
    RK4 step [s]. The run has ``floor(t_end/dt + 0.5)`` steps; t_k = k dt.
t_end : float, default 30.0
    Horizon [s]. ``t_enter``, ``n_switch`` and the claims are measured up to t_end: a robot not
    yet in the level set at t_end is censored, not a counter-example to Theorem 1 (whose limit is
    t -> inf).
supervisor : {"theorem", "dwell", "strict", "rotating"}, default "theorem"
    "theorem": switch when conditions 1)-3) of Theorem 1 hold and tau_d has passed since the last
    switch; refuses a robot whose bound (15) is not > 0 unless ``c_m`` is given. "dwell": switch
    on condition 3) and the dwell alone, as in the paper's simulations. Under "dwell" a tau_d
    below one step switches at every step. "strict": "theorem" plus condition 4), kappa_v + phi_v
    below phi_v at the last switch, which makes phi_v decrease from switch to switch by
    construction (docs/falsification.md). "rotating": no switch; the spring reference theta_ref
    turns at the robot's ``omega_r`` until (x, y) is in L, then on to the next theta1 + 2 pi n and
    halts there (the rotating submanifold of Sec. IV; docs: "The rotating supervisor").
decouple : bool, default True
    Whether (6) cancels the Coriolis terms (its m d w^2 and m d w v terms). False runs the
    coupled loop outside Theorem 1 (which assumes decoupled (8)-(9)); it changes nothing where d = 0.
log_switches : int, default 64
    How many switches to keep per robot in ``Result.switches`` (the first ones). Counts
    (``n_switch``) and claims always use every switch; 0 keeps no log.
record_every : int or None, default None
    Keep the state every N steps (and at t_0) in ``Result.trajectory``; None keeps no trajectory
    (the memory of a large batch is the summary only). N = 1 keeps every step.
threads : int or None, default None
    Worker threads of the core; None uses every core. The numbers do not depend on it; 0 is refused.
controller : {"switching", "polar"}, default "switching"
    "polar" runs the baseline instead (a polar posture law of Aicardi et al. with an inner
    velocity loop, gains k_rho, k_alpha, k_beta, k_inner), with no supervisor.
world : passwmr.SphereWorld or None, default None
    Circular obstacles: the potential becomes Rimon and Koditschek's navigation function and a
    robot that leaves the free space ends with status "collided". The theorem supervisor then
    needs ``c_m`` given.
switching : {"grid", "event"}, default "grid"
    "grid": the supervisor looks at the state at each step's end and switches there, and t_enter
    is the first step's end inside the level set (a sampled-data supervisor running every dt).
    "event": the switch happens at the instant inside the step where the supervisor's conditions
    come to hold, located on the step's cubic Hermite dense output, and t_enter at the crossing
    of phi_v = delta_o^2. docs/semantics.md, "Switching instants", says why grid is the default.

Returns
-------
passwmr.Result
    ``summary`` (one row per robot, in input order: the inputs, the final state, n_switch,
    n_switch_inside, t_enter [s] (NaN: not in the level set at t_end), c_m and kappa_max as used,
    phi_decreasing, premise_all, ratio_min, effort, status), ``switches`` (the switch log) and
    ``trajectory`` (with record_every).

Raises
------
passwmr.InvalidInputError
    A value the model refuses, named with its column, robot and value: ``b[17] = -1: must be > 0``.

Examples
--------
>>> import passwmr
>>> r = passwmr.simulate({"x0": [1.0, -1.0], "y0": 0.5, "theta0": 0.0, "b": 2.0}, t_end=5.0)
>>> r.summary["status"].tolist()
['ok', 'ok']
""".replace("{defaults}", _listed(COLUMNS, [n for n, c in COLUMNS.items() if c.default is not None]))

SIMULATE_TEAM = """Integrate many teams under the coordination control (16) and a centralized supervisor.

Teams run in parallel, each alone, so the results do not depend on `threads` or on the batch.

Parameters
----------
robots : DataFrame or mapping
    A long table, one row per robot: ``team`` (integer id), ``robot`` (0..n-1, the place in the
    chain; default: the input order within the team), the per-robot columns
{robot_level}
    and the team-level columns of ``passwmr.team.TEAM_DEFAULTS``, which must hold one value per
    team:
{team_level}
    A team needs n >= 2 robots.
graph : {"chain", "complete"}, default "chain"
    The coupling of both potentials phi_bar_v and phi_bar_w: springs between consecutive robots
    ("chain") or between every pair ("complete").
dt : float, default 1e-3
    RK4 step [s].
t_end : float, default 30.0
    Horizon [s]; a team not in the level set at t_end is censored, not a counter-example.
supervisor : {"theorem", "dwell"}, default "theorem"
    As for ``passwmr.simulate``, with the conditions carried to p_e space (docs: "Teams"); "strict"
    is for single robots only.
decouple : bool, default True
    Whether (16) cancels the Coriolis terms.
log_switches : int, default 64
    Switches kept per team in ``TeamResult.switches``.
record_every : int or None, default None
    Keep every N-th state (and t_0) in ``trajectory`` (per robot) and ``team_trajectory``
    (per team); None keeps neither.
threads : int or None, default None
    Worker threads of the core; None uses every core; the numbers do not depend on it.

Returns
-------
passwmr.TeamResult
    ``summary`` (one row per team), ``robots`` (final states), ``switches``, and with
    record_every the two trajectories.
""".replace("{robot_level}", _listed(TEAM_COLUMNS, ROBOT_COLUMNS)).replace(
    "{team_level}", _listed(TEAM_COLUMNS, TEAM_LEVEL)
)

CM_BOUND = """The bound (15) on c_m for the quadratic potential: alpha [sin(psi_o - dpsi) - sin(dpsi)].

Arguments broadcast like numpy's; a scalar comes back for scalar input.

Parameters
----------
k_v : float or array
    Stiffness of phi_v = k_v/2 |p - p_d|^2 [N/m]; alpha = sqrt(2/k_v) [m/sqrt(J)].
theta1, theta2 : float or array
    The angles of the two submanifolds M_1, M_2 [rad]; psi_o is the acute angle between them.
delta_o : float or array
    The performance bound [sqrt(J)]: the level set L = {phi_v <= delta_o^2} is the disc of radius
    alpha delta_o [m].
delta_m : float or array
    Half-width of the strip about M_sigma in which a switch may happen [m]; dpsi = asin(delta_m /
    (alpha delta_o)).

Returns
-------
float or ndarray
    The bound [m/sqrt(J)]; NaN where delta_m > alpha delta_o (the strip is wider than the level set). A robot
    under the "theorem" supervisor with no ``c_m`` given needs this > 0.

Examples
--------
>>> import math, passwmr
>>> round(passwmr.cm_bound(1.0, 0.0, math.pi / 2, 0.1, 0.01), 4)
1.3107
"""
