"""The presets reproduce Sec. IV: Fig. 4 (36 switches), Fig. 5 (10), and the rotating submanifold.

Every count and time is asserted with the Rust core and with the reference integrator.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import passwmr
from passwmr import presets, reference, rotating
from passwmr.cli import main

IMPLEMENTATIONS = ("core", "reference")

# Regression snapshots that discriminate (the switch counts and instants alone do not: the presets
# were tuned to those counts and the dwell fixes the instants, so a sign error in (6), a dropped
# Coriolis term or a wrong RK4 weight leaves them as they are). Provenance: computed on 2026-12-15
# (commit 72d01a7) by the Rust core and by the numpy reference, two independent implementations of
# docs/semantics.md, which agreed to 2e-15 relative; the paper's story checked on them (phi_v above
# delta_o^2 = 100 at the 35th switch, below at the 36th; t_enter between them). Asserted to 1e-6
# relative for each implementation alone.
SNAPSHOTS = {
    "fig4": {"phi": {35: 106.27792751334552, 36: 92.98200505072313}, "t_enter": 17.562,
             "phi_end": 81.34946701845692},
    "fig5": {"phi": {9: 128.0407533836154, 10: 74.26712361102422}, "t_enter": 9.134,
             "phi_end": 43.07694156607712},
}  # fmt: skip


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
@pytest.mark.parametrize("name", ["fig4", "fig5"])
def test_the_logged_phi_and_t_enter_are_the_cross_checked_snapshots(name, impl):
    result, snap = run(name, impl), SNAPSHOTS[name]
    sw, s = result.switches.set_index("i"), result.summary.iloc[0]
    for i, phi in snap["phi"].items():
        assert sw.loc[i, "phi"] == pytest.approx(phi, rel=1e-6), i
    assert s["t_enter"] == pytest.approx(snap["t_enter"], rel=1e-6)
    assert s["phi"] == pytest.approx(snap["phi_end"], rel=1e-6)


@functools.cache
def run(name: str, impl: str = "core", **overrides):
    return presets.get(name).run(reference=impl == "reference", **overrides)


def assert_premise_and_decrease_from_the_log(r, result):
    """Conditions 1)-2) at every switch from the logged kappa_v and x, y (with c_m as used), phi_v
    strictly falling at the switches outside L, and the summary's flags saying the same."""
    sw, s = result.switches, result.summary.iloc[0]
    kappa_max = 2 * r["b"] ** 2 * s["c_m"] ** 2 * r["delta_o"] ** 2 / r["m"]
    theta_old = np.where(sw["sigma"] == 2, r["theta1"], r["theta2"])
    dist = np.abs((sw["x"] - r["x_d"]) * np.cos(theta_old) + (sw["y"] - r["y_d"]) * np.sin(theta_old))
    phi = r["k_v"] / 2 * ((sw["x"] - r["x_d"]) ** 2 + (sw["y"] - r["y_d"]) ** 2)
    np.testing.assert_allclose(sw["phi"], phi, rtol=1e-12)
    assert (sw["kappa_v"] <= kappa_max).all() and (dist <= r["delta_m"]).all()
    outside = phi[phi > r["delta_o"] ** 2].to_numpy()
    assert len(outside) >= 9 and (np.diff(outside) < 0).all()
    assert s["premise_all"] and s["phi_decreasing"]


def test_names_and_fresh_presets():
    assert presets.names() == ["fig4", "fig5", "rotating", "fig6"]
    a = presets.get("fig4")
    a.robots["b"] = -1.0
    assert presets.get("fig4").robots["b"] > 0
    with pytest.raises(passwmr.InvalidInputError, match="no preset 'fig7'"):
        presets.get("fig7")
    assert presets.get("fig6").robots["team"].nunique() == 1  # a team preset (Sec. V)
    assert set(presets.get("fig5").robots) <= set(passwmr.COLUMNS)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_fig4_36_switches_the_last_correcting_the_orientation(impl):
    p = presets.get("fig4")
    result = run("fig4", impl)
    s, sw = result.summary.iloc[0], result.switches
    delta_o2 = p.robots["delta_o"] ** 2
    assert s["status"] == "ok" and s["n_switch"] == 36 and list(sw["i"]) == list(range(1, 37))
    t35, t36 = sw.iloc[34], sw.iloc[35]
    assert abs(t35["t"] - 17.5) <= 0.25 and abs(t36["t"] - 18.0) <= 0.25
    assert t35["phi"] > delta_o2  # still outside L at the 35th switch ...
    assert t35["t"] < s["t_enter"] <= t36["t"]  # ... enters before the 36th and never leaves
    assert t36["phi"] <= delta_o2 and t36["sigma"] == 1  # the 36th: inside, back to theta_1
    assert (sw["phi"].iloc[:35] > delta_o2).all() and s["n_switch_inside"] == 1
    assert s["t_last_switch"] == t36["t"] and s["sigma"] == 1
    assert abs(s["theta"] - p.robots["theta1"]) < 1e-6 and s["phi"] <= delta_o2
    # the dwell is long enough: conditions 1)-2) of Theorem 1 hold at every switch (recomputed from
    # the logged kappa_v and x, y), phi_v decreases from switch to switch outside L (from the log)
    assert_premise_and_decrease_from_the_log(p.robots, result)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_fig5_ten_switches_then_none(impl):
    p = presets.get("fig5")
    result = run("fig5", impl)
    s, sw = result.summary.iloc[0], result.switches
    delta_o2 = p.robots["delta_o"] ** 2
    assert s["status"] == "ok" and s["n_switch"] == 10
    assert s["c_m"] == math.sqrt(2 / p.robots["k_v"])
    assert (sw["phi"].iloc[:9] > delta_o2).all()
    assert sw.iloc[8]["t"] < s["t_enter"] <= sw.iloc[9]["t"]  # in L after the 9th, for good
    assert sw.iloc[9]["sigma"] == 1 and s["sigma"] == 1
    assert abs(s["theta"] - p.robots["theta1"]) < 1e-6 and s["phi"] <= delta_o2
    assert_premise_and_decrease_from_the_log(r := p.robots, result)
    # the v-dynamics are much faster than the w-dynamics: sqrt(k_v/m) / sqrt(k_w/I) >= 10
    assert math.sqrt(r["k_v"] / r["m"]) >= 10 * math.sqrt(r["k_w"] / r["inertia"])


@pytest.mark.crosscheck
@pytest.mark.parametrize("name", ["fig4", "fig5"])
def test_core_and_reference_agree_switch_by_switch(name):
    core, ref = run(name, "core"), run(name, "reference")
    np.testing.assert_array_equal(core.switches["k"], ref.switches["k"])
    np.testing.assert_allclose(core.switches["phi"], ref.switches["phi"], rtol=1e-9)
    assert core.summary["t_enter"].iloc[0] == ref.summary["t_enter"].iloc[0]


@pytest.mark.parametrize("name", ["fig4", "fig5"])
def test_counts_hold_for_other_steps_and_for_the_theorem_supervisor(name):
    reference = run(name).switches
    for overrides in ({"dt": 5e-4}, {"dt": 2e-3}, {"supervisor": "theorem"}):
        other = run(name, **overrides)
        np.testing.assert_allclose(other.switches["t"], reference["t"], atol=1e-12)
        assert abs(other.summary["t_enter"].iloc[0] - run(name).summary["t_enter"].iloc[0]) <= 2e-3


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_rotating_enters_sooner_than_fig5_with_no_jump(impl):
    p, fig5 = presets.get("rotating"), run("fig5")
    same = {k: v for k, v in p.robots.items() if k != "omega_r"}
    assert same == presets.get("fig5").robots  # the same robot, gains and start
    result = run("rotating", impl, record_every=10)
    s, tr = result.summary.iloc[0], result.trajectory
    delta_o2 = p.robots["delta_o"] ** 2
    t_fig5 = fig5.summary["t_enter"].iloc[0]
    assert s["status"] == "ok" and s["t_enter"] < 0.7 * t_fig5  # measured 5.57 s against 9.13 s
    # theta_ref never jumps: it moves at most omega_r * dt per step, and turns more than 2 pi
    assert np.abs(np.diff(tr["theta_ref"])).max() <= p.robots["omega_r"] * 10 * p.settings["dt"] + 1e-12
    assert s["theta_ref"] - p.robots["theta1"] > 2 * math.pi
    # it halts once, at theta_1 + 2 pi n, inside L; theta follows and the robot stays in L
    turns = (s["theta_ref"] - p.robots["theta1"]) / (2 * math.pi)
    assert s["n_stop"] == 1 and s["t_stop"] >= s["t_enter"] and abs(turns - round(turns)) < 1e-9
    assert abs(s["theta"] - s["theta_ref"]) < 1e-6
    assert (tr.loc[tr["t"] >= s["t_enter"], "phi"] <= delta_o2).all()


def test_rotating_decays_at_the_quasi_static_rate():
    """With v fast and theta_ref turning at omega_r, (10) gives d(ln phi_v)/dt = -2 b omega_r^2/k_v."""
    p = presets.get("rotating")
    tr = run("rotating", record_every=10).trajectory
    window = (tr["t"] >= 1.0) & (tr["t"] <= 4.5)
    slope = np.polyfit(tr.loc[window, "t"], np.log(tr.loc[window, "phi"]), 1)[0]
    expected = -2 * p.robots["b"] * p.robots["omega_r"] ** 2 / p.robots["k_v"]
    assert slope == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize("impl", IMPLEMENTATIONS)
def test_rotating_is_the_dwell_run_when_theta_ref_stands_still(impl):
    """A robot that starts in L, heading theta_1 with sigma = 1, never switches and never turns: the
    halt is armed on theta_1 itself at t = 0 (one halt, at t = 0)."""
    robots = {**presets.get("rotating").robots, "x0": 0.05, "y0": 0.03, "theta0": -1.0, "w0": 0.5}
    simulate = reference.simulate if impl == "reference" else passwmr.simulate
    dwell = simulate(robots, t_end=2.0, supervisor="dwell", record_every=20)
    rot = simulate(robots, t_end=2.0, supervisor="rotating", record_every=20)
    assert dwell.summary["n_switch"].iloc[0] == 0
    assert (rot.summary["n_stop"].iloc[0], rot.summary["t_stop"].iloc[0]) == (1, 0.0)
    for c in ("x", "y", "theta", "v", "w"):  # the same floating-point operations: bit for bit
        np.testing.assert_array_equal(rot.trajectory[c], dwell.trajectory[c])
    assert (rot.trajectory["theta_ref"] == robots["theta1"]).all()


def test_next_turn_and_the_clipped_ramp():
    t1 = -math.pi / 2
    assert rotating.next_turn(t1 + 6 * math.pi - 0.1, t1, 1.0) == pytest.approx(t1 + 6 * math.pi)
    assert rotating.next_turn(t1 - 0.1, t1, -2.0) == pytest.approx(t1 - 2 * math.pi)
    assert rotating.clipped(0.0, 2.0, 1.0, 0.5) == 0.5
    assert rotating.clipped(0.0, -2.0, 1.0, -np.inf) == -2.0


def test_figure_command_writes_the_cm_bound_png(tmp_path):
    assert main(["figure", "cm_bound", "--out", str(tmp_path)]) == 0
    png = tmp_path / "cm_bound.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
