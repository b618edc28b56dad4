"""The bound (15) on c_m for the quadratic potential, vectorized."""

from __future__ import annotations

import numpy as np

from . import _core


def cm_bound(k_v, theta1, theta2, delta_o, delta_m):
    """alpha [sin(psi_o - dpsi) - sin(dpsi)] of (15), broadcasting its arguments like numpy.

    NaN where delta_m > alpha delta_o (the strip is wider than the level set); a scalar for
    scalar input.
    """
    values = (k_v, theta1, theta2, delta_o, delta_m)
    args = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in values))
    shape = args[0].shape
    flat = [np.ascontiguousarray(a.ravel()) for a in args]
    out = _core.cm_bound(*flat).reshape(shape)
    return float(out) if out.ndim == 0 else out
