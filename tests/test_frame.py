"""The block-by-block DataFrame builder gives exactly what pd.DataFrame(dict) gives."""

import numpy as np
import pandas as pd
import pytest

import passwmr
from passwmr._frame import frame


def plain(columns: dict, n: int) -> pd.DataFrame:
    spread = {k: np.broadcast_to(v, (n,)) if isinstance(v, np.ndarray) else v for k, v in columns.items()}
    return pd.DataFrame(spread)


@pytest.mark.parametrize("n", [0, 1, 5])
def test_mixed_columns_equal_the_plain_constructor(n):
    columns = {
        "x": np.arange(n, dtype=float),
        "m": np.array([2.5]),  # one value for every row
        "k": np.arange(n, dtype=np.int64),
        "ok": np.arange(n) % 2 == 0,
        "status": ["ok"] * n,
        "y": np.linspace(0, 1, n),
        "label": np.array(["a"] * n, dtype=object),
    }
    built = frame(columns, n)
    pd.testing.assert_frame_equal(built, plain(columns, n))
    assert list(built.columns) == list(columns)


def test_simulate_results_equal_the_plain_constructor():
    robots = {"x0": np.linspace(-1, 1, 20), "y0": 0.5, "theta0": np.linspace(0, 3, 20), "tau_d": 0.5}
    result = passwmr.simulate(robots, t_end=2.0, supervisor="dwell", record_every=100)
    for table in (result.summary, result.switches, result.trajectory):
        assert len(table) > 0
        pd.testing.assert_frame_equal(table, pd.DataFrame({k: table[k].to_numpy() for k in table.columns}))
    # a frame of its own: changing it does not change the inputs it was built from
    result.summary.loc[0, "m"] = 9.0
    assert passwmr.simulate(robots, t_end=2.0, supervisor="dwell").summary.loc[0, "m"] == 1.0
