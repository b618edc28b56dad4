"""Types of the native module built from rust/python (see docs/semantics.md for the columns)."""

import numpy as np
import numpy.typing as npt

__all__ = [
    "COLUMNS",
    "CONTROLLERS",
    "SUPERVISORS",
    "TEAM_COLUMNS",
    "__version__",
    "_after_fork",
    "cm_bound",
    "simulate",
    "simulate_team",
    "validate",
    "validate_team",
]

# (name, default or None, unit, rule, doc): passwmr.COLUMNS is built from it
COLUMNS: list[tuple[str, float | None, str, str, str]]
CONTROLLERS: list[str]
SUPERVISORS: list[str]
# (name, default or None, unit, rule, doc, level): passwmr.team.COLUMNS is built from it
TEAM_COLUMNS: list[tuple[str, float | None, str, str, str, str]]
__version__: str

_Columns = dict[str, npt.NDArray[np.float64]]
_Table = dict[str, object]

def simulate(
    columns: _Columns,
    dt: float,
    t_end: float,
    supervisor: str,
    decouple: bool,
    log_switches: int,
    record_every: int | None,
    threads: int | None,
    controller: str = "switching",
    world: dict[str, object] | None = None,
    switching: str = "event",
) -> tuple[_Table, _Table, _Table | None]: ...
def validate(
    columns: _Columns,
    dt: float,
    t_end: float,
    supervisor: str,
    log_switches: int,
    record_every: int | None,
    threads: int | None,
    controller: str = "switching",
    world: dict[str, object] | None = None,
    switching: str = "event",
) -> None: ...
def cm_bound(
    k_v: npt.NDArray[np.float64],
    theta1: npt.NDArray[np.float64],
    theta2: npt.NDArray[np.float64],
    delta_o: npt.NDArray[np.float64],
    delta_m: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]: ...
def _after_fork() -> None: ...
def simulate_team(
    columns: _Columns,
    graph: str,
    dt: float,
    t_end: float,
    supervisor: str,
    decouple: bool,
    log_switches: int,
    record_every: int | None,
    threads: int | None,
) -> tuple[_Table, _Table, _Table, _Table | None, _Table | None]: ...
def validate_team(
    columns: _Columns,
    graph: str,
    dt: float,
    t_end: float,
    supervisor: str,
    log_switches: int,
    record_every: int | None,
    threads: int | None,
) -> None: ...
