"""Falsification of Theorem 1: a search for hypothesis-holding robots that break one of its claims.

    result = passwmr.falsify("sweeps/falsification/box-a.toml", claim="phi_decreasing", budget=1000)
    result.found, result.first               # a counterexample?, simulations to the first
    result.counterexamples                   # one row per violating robot: simulate() reproduces it
    result.search                            # every robot evaluated, with its margins

The modules: box.py (the spec's sampled columns as a unit cube), margins.py (a signed margin per
claim, docs/semantics.md "Margins"), evaluate.py (a batch through the core), lines.py (line searches
to the foot of the margin's cliffs), search.py (CMA-ES with restarts, and random sampling), shrink.py
(a simpler counterexample), run.py (the loop and the files). docs/falsification.md is the guide.
"""

from __future__ import annotations

import sys
import types

from .margins import CLAIMS, MARGINS, margins
from .run import Falsification, falsify

__all__ = ["CLAIMS", "MARGINS", "Falsification", "falsify", "margins"]


class _CallableModule(types.ModuleType):
    """`passwmr.falsify(spec, ...)` is the search itself, and `passwmr.falsify.margins` etc. stay
    importable: a package and a function cannot share the name otherwise (the import system sets
    the package as the attribute). Python supports assigning a module's __class__ for this."""

    def __call__(self, *args, **kwargs) -> Falsification:
        return falsify(*args, **kwargs)

    @property
    def __doc__(self):  # help(passwmr.falsify) shows the search's arguments
        return falsify.__doc__


sys.modules[__name__].__class__ = _CallableModule
