"""`simulate`: many closed-loop robots through the Rust core."""

from __future__ import annotations

from . import _core
from ._result import Result, build
from ._robots import to_columns
from ._world import SphereWorld


def simulate(
    robots,
    *,
    dt: float = 1e-3,
    t_end: float = 30.0,
    supervisor: str = "theorem",
    decouple: bool = True,
    log_switches: int = 64,
    record_every: int | None = None,
    threads: int | None = None,
    controller: str = "switching",
    world: SphereWorld | None = None,
) -> Result:
    """Integrate every robot of `robots` under the control law (6) and the chosen supervisor.

    `robots` is a DataFrame, or a mapping of column to a scalar or a 1-D array (scalars
    broadcast); see `passwmr.COLUMNS` and `passwmr.DEFAULTS`. `supervisor` is "theorem"
    (conditions 1)-3) of Theorem 1 plus the dwell tau_d) or "dwell" (condition 3) and the dwell,
    as in the paper's simulations). `threads=None` uses every core; the results do not depend
    on it. `controller="polar"` runs the baseline (a polar posture law with an inner velocity
    loop) instead of the switching law. `world=SphereWorld(...)` adds circular obstacles: the
    navigation potential is then Rimon and Koditschek's, and a robot that leaves the free space
    ends with status "collided". docs/semantics.md defines every output column and the
    robustness options (estimates, torque limit, sensor noise, sampled-data control).
    """
    columns = to_columns(robots, compact=True)
    summary, switches, trajectory = _core.simulate(
        columns, float(dt), float(t_end), str(supervisor), bool(decouple),
        int(log_switches), record_every, threads, str(controller),
        None if world is None else world.as_dict(),
    )  # fmt: skip
    return build(columns, summary, switches, trajectory, handed_over=True)
