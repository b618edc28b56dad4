"""The bound (15) on c_m for the quadratic potential, vectorized."""

from __future__ import annotations

import numpy as np

from ._core import cm_bound as _core_cm_bound
from ._robots import _numbers
from .errors import InvalidInputError

# what simulate requires of the same columns (the core's rules, docs/semantics.md); delta_m = 0,
# refused by simulate, is kept: (15) is defined there (the strip of zero width), as figures plot
_POSITIVE = ("k_v", "delta_o")


def cm_bound(k_v, theta1, theta2, delta_o, delta_m):
    """alpha [sin(psi_o - dpsi) - sin(dpsi)] of (15), broadcasting its arguments like numpy.

    NaN where delta_m > alpha delta_o (the strip is wider than the level set); a scalar for
    scalar input. The arguments are checked as `simulate` checks those columns: finite, k_v and
    delta_o > 0, delta_m >= 0; a refusal names the argument, the (flat) index and the value.
    """
    names = ("k_v", "theta1", "theta2", "delta_o", "delta_m")
    values = [
        _numbers(name, a) for name, a in zip(names, (k_v, theta1, theta2, delta_o, delta_m), strict=True)
    ]
    try:
        args = np.broadcast_arrays(*values)
    except ValueError as exc:
        raise InvalidInputError(f"cm_bound: the arguments do not broadcast ({exc})") from None
    shape = args[0].shape
    flat = [np.ascontiguousarray(a.ravel()) for a in args]
    for name, a in zip(names, flat, strict=True):
        low = (a <= 0) if name in _POSITIVE else (a < 0) if name == "delta_m" else False
        bad = ~np.isfinite(a) | low
        if bad.any():
            i = int(np.argmax(bad))
            reason = (
                "must be finite"
                if not np.isfinite(a[i])
                else "must be > 0"
                if name in _POSITIVE
                else "must be >= 0"
            )
            raise InvalidInputError(f"{name}[{i}] = {float(a[i])!r}: {reason}")
    out = _core_cm_bound(*flat).reshape(shape)
    return float(out) if out.ndim == 0 else out
