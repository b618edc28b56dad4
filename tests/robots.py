"""Shared by the cross-check tests: random robots that switch under either supervisor, and the
largest deviation between two tables."""

from __future__ import annotations

import numpy as np
import pandas as pd


def random_robots(n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    radius, bearing = rng.uniform(0.3, 3.0, n), rng.uniform(-np.pi, np.pi, n)
    return {
        "x0": radius * np.cos(bearing),
        "y0": radius * np.sin(bearing),
        "theta0": rng.uniform(-np.pi, np.pi, n),
        "v0": rng.uniform(-0.5, 0.5, n),
        "w0": rng.uniform(-1, 1, n),
        "sigma0": rng.choice([1.0, 2.0], n),
        "m": rng.uniform(0.5, 2.0, n),
        "inertia": rng.uniform(0.5, 2.0, n),
        "d": rng.uniform(0.05, 0.5, n),
        "b": rng.uniform(0.5, 4.0, n),
        "k_v": rng.uniform(0.5, 3.0, n),
        "b_w": rng.uniform(0.5, 3.0, n),
        "k_w": rng.uniform(0.5, 5.0, n),
        "theta1": rng.uniform(-0.3, 0.3, n),
        "theta2": rng.uniform(0.9, 2.2, n),
        "delta_o": rng.uniform(0.1, 0.3, n),
        "delta_m": rng.uniform(0.005, 0.01, n),
        "tau_d": rng.uniform(0.0, 1.0, n),
        "x_d": rng.uniform(-0.5, 0.5, n),
        "y_d": rng.uniform(-0.5, 0.5, n),
    }


def max_deviation(a: pd.DataFrame, b: pd.DataFrame, columns: list[str]) -> float:
    """The largest |a - b| over the columns, NaN against NaN counting as 0."""
    fa, fb = a[columns].to_numpy(float), b[columns].to_numpy(float)
    both_nan = np.isnan(fa) & np.isnan(fb)
    return float(np.nanmax(np.where(both_nan, 0.0, np.abs(fa - fb)))) if fa.size else 0.0
