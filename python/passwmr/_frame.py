"""A DataFrame from 1-D columns of one length, built block by block.

`pd.DataFrame(dict)` inspects, copies and consolidates every column one by one: ~0.45 ms for the
56 columns of a one-robot summary, more than the simulation. Handing pandas one 2-D block per
dtype (and the strings as one string array) builds the same frame in ~0.07 ms; the core's fresh
output arrays go in without a copy, which for a million robots saves 150 MB of new pages.
pandas before 3.0 lacks the public block constructor and takes the plain path.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

try:
    from pandas.api.internals import create_dataframe_from_blocks
except ImportError:  # pandas < 3
    create_dataframe_from_blocks = None


def frame(columns: dict, n: int, keep: frozenset[str] = frozenset()) -> pd.DataFrame:
    """The DataFrame of `columns` (name -> numpy array of length n or of one value spread over the
    n rows; numbers, booleans or strings, or a list of str), in their order, with the dtypes
    pd.DataFrame(columns) would give them. The arrays of the columns named in `keep` are handed
    over: the frame holds them as they are, without a copy (nothing else may use them after)."""
    if create_dataframe_from_blocks is None:
        return _plain(columns, n)
    groups: dict[np.dtype, list[int]] = {}
    blocks = []
    for j, (name, value) in enumerate(columns.items()):
        numeric = isinstance(value, np.ndarray) and value.dtype.kind in "biuf"
        if numeric and name in keep and value.shape == (n,) and value.flags.c_contiguous:
            blocks.append((value.reshape(1, n), np.array([j])))
        elif numeric:
            groups.setdefault(value.dtype, []).append(j)
        elif n == 0:  # no strings to go by: pandas' own typing
            return _plain(columns, n)
        else:  # strings: one string array each, as pandas infers them
            blocks.append((pd.array(np.broadcast_to(value, (n,)), dtype="str"), np.array([j])))
    values = list(columns.values())
    for dtype, where in groups.items():
        block = np.empty((len(where), n), dtype=dtype)
        for row, j in enumerate(where):
            block[row] = values[j]
        blocks.append((block, np.asarray(where)))
    return create_dataframe_from_blocks(blocks, index=pd.RangeIndex(n), columns=pd.Index(list(columns)))


def _plain(columns: dict, n: int) -> pd.DataFrame:
    return pd.DataFrame({k: np.broadcast_to(v, (n,)) if isinstance(v, np.ndarray) else v
                         for k, v in columns.items()})  # fmt: skip
