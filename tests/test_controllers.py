"""The controllers and supervisors are named once, by the core: the spec parser takes its lists from
there, every listed pair runs in the core and in the reference with the same switch counts, and a
name the core does not list is refused, naming the setting."""

from __future__ import annotations

import numpy as np
import pytest
from robots import random_robots

import passwmr
from passwmr import _core, reference
from passwmr.errors import InvalidInputError
from passwmr.sweep import spec


def test_the_spec_parser_lists_the_cores_names():
    assert spec.CONTROLLERS == tuple(_core.CONTROLLERS) == ("switching", "polar")
    assert spec.SUPERVISORS == tuple(_core.SUPERVISORS) == ("theorem", "dwell", "strict", "rotating")


@pytest.mark.parametrize("supervisor", _core.SUPERVISORS)
@pytest.mark.parametrize("controller", _core.CONTROLLERS)
def test_every_named_pair_runs_alike_in_the_core_and_the_reference(controller, supervisor):
    robots = {**random_robots(12, seed=3), "omega_r": 2.0}  # the rotating supervisor's rate
    kw = dict(dt=2e-3, t_end=4.0, supervisor=supervisor, controller=controller)
    core, ref = passwmr.simulate(robots, **kw).summary, reference.simulate(robots, **kw).summary
    np.testing.assert_array_equal(core["n_switch"], ref["n_switch"])
    np.testing.assert_array_equal(core["n_stop"], ref["n_stop"])
    # on the grid (the default) t_enter is a step's end in both: a name must not make the core locate
    # it (the baseline under "rotating" did, by up to a step, until session 8)
    assert core["t_enter"].notna().sum() > 0
    np.testing.assert_array_equal(core["t_enter"], ref["t_enter"])
    if supervisor == "rotating" and controller == "switching":
        assert core["n_switch"].sum() == 0, "the rotating supervisor turns theta_ref instead"
        assert (core["theta_ref"] != robots["theta1"]).any()
    elif controller == "switching":
        assert core["n_switch"].sum() > 0, "the switching law must switch here"
    else:
        assert core["n_switch"].sum() == 0, "the baseline runs no supervisor"


@pytest.mark.parametrize("setting", ["controller", "supervisor"])
def test_a_name_the_core_does_not_list_is_refused_by_name(setting):
    with pytest.raises(InvalidInputError, match=f'{setting} = "pid": expected "'):
        passwmr.simulate(random_robots(1, seed=1), t_end=0.1, **{setting: "pid"})
