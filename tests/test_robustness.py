"""The robustness options (docs/semantics.md, "Robustness options") and the `effort` output.

First the Rust core against the reference integrator, option by option and all together: the same
switch sequence and the same final state, switch log and effort to 1e-9 on random robots. Then facts
that pin the options down: each is off at its default (bit for bit), inertia_hat acts only on the
baseline, the noise stream is reproducible, the torque limit bounds the input, the zero-order hold
converges to continuous control at first order, and the polar baseline reaches the goal pose.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from robots import max_deviation, random_robots

import passwmr
from passwmr import _result, reference

DT = 2e-3
TOLERANCE = 1e-9
STATE = ["x", "y", "theta", "v", "w"]
FLOATS = [*STATE, "phi", "kappa_v", "t_last_switch", "t_enter", "c_m", "kappa_max", "ratio_min"]
LOGGED = ["t", "x", "y", "phi", "kappa_v", "dist", "ratio"]
SIMULATORS = {"core": passwmr.simulate, "reference": reference.simulate}


def mismatch(robots, rng, spread=0.3):
    """The controller's estimates m_hat, inertia_hat, d_hat off by up to `spread` (relative)."""
    n = len(robots["x0"])
    return {f"{name}_hat": robots[name] * rng.uniform(1 - spread, 1 + spread, n)
            for name in ("m", "inertia", "d")}  # fmt: skip


def binding_torque_limit(robots, rng):
    """tau_max well below the torques (6) asks for at the start (|u| ~ 1..10 N, r = 0.1 m)."""
    n = len(robots["x0"])
    return {"tau_max": rng.uniform(0.02, 0.3, n), "wheel_r": rng.uniform(0.05, 0.15, n),
            "wheel_c": rng.uniform(0.1, 0.3, n)}  # fmt: skip


def sensor_noise(robots, rng, level=1e-3):
    """Small noise on every component, a distinct noise_seed per robot (some near 2^53)."""
    n = len(robots["x0"])
    seeds = rng.integers(0, 2**53, n).astype(np.float64)
    seeds[:3] = [0.0, 1.0, 2.0**53 - 1]
    assert len(set(seeds)) == n
    return {**{f"noise_{c}": rng.uniform(0, level, n) for c in STATE}, "noise_seed": seeds}


def polar_robots(n: int, seed: int) -> dict[str, np.ndarray]:
    """Random starts, goals and target headings theta1 for the baseline; gains around the defaults."""
    rng = np.random.default_rng(seed)
    robots = random_robots(n, seed)
    robots.update(
        theta1=rng.uniform(-np.pi, np.pi, n),
        k_rho=rng.uniform(0.5, 1.5, n),
        k_alpha=rng.uniform(2.0, 4.0, n),
        k_beta=rng.uniform(1.0, 3.0, n),
        k_inner=rng.uniform(10.0, 30.0, n),
    )
    return robots


def assert_core_matches_reference(robots, *, min_switches=0, **kw) -> float:
    """The same switch sequence and the same numbers to 1e-9 (effort: relative); the largest deviation."""
    kw = {"dt": DT, "log_switches": 1000, **kw}
    core, ref = passwmr.simulate(robots, **kw), reference.simulate(robots, **kw)
    cs, rs = core.summary, ref.summary
    assert (cs["status"] == "ok").all(), "the check wants robots that do not diverge"
    assert cs["n_switch"].sum() >= min_switches, "the check needs switching robots"
    assert len(core.switches) == len(ref.switches)
    for col in ["robot", "i", "k", "sigma", "premise"]:
        np.testing.assert_array_equal(core.switches[col], ref.switches[col], err_msg=col)
    for col in ["sigma", "n_switch", "n_switch_inside", "phi_decreasing", "premise_all", "status"]:
        np.testing.assert_array_equal(cs[col], rs[col], err_msg=col)
    np.testing.assert_array_equal(cs[FLOATS].isna(), rs[FLOATS].isna())
    deviation = max(max_deviation(cs, rs, FLOATS), max_deviation(core.switches, ref.switches, LOGGED))
    assert deviation <= TOLERANCE, deviation
    effort = cs["effort"].to_numpy()
    assert (effort > 0).all()
    effort_deviation = float(np.max(np.abs(effort - rs["effort"].to_numpy()) / np.maximum(1.0, effort)))
    assert effort_deviation <= TOLERANCE, effort_deviation
    if kw.get("record_every") is not None:
        ct, rt = core.trajectory, ref.trajectory
        np.testing.assert_array_equal(ct[["robot", "k", "sigma"]], rt[["robot", "k", "sigma"]])
        assert max_deviation(ct, rt, [*STATE, "phi", "kappa_v"]) <= TOLERANCE
    return max(deviation, effort_deviation)


# ---------------------------------------------------------------------------------------------
# The core against the reference, option by option, then all together.

RUNS = {"dwell": dict(supervisor="dwell", t_end=8.0, min_switches=300),
        "theorem": dict(supervisor="theorem", t_end=12.0, min_switches=20)}  # fmt: skip


@pytest.mark.crosscheck
@pytest.mark.parametrize("supervisor", ["dwell", "theorem"])
def test_model_mismatch(supervisor):
    robots = random_robots(60, seed=21)
    robots.update(mismatch(robots, np.random.default_rng(1)))
    assert_core_matches_reference(robots, decouple=True, **RUNS[supervisor])


@pytest.mark.crosscheck
@pytest.mark.parametrize("supervisor", ["dwell", "theorem"])
def test_torque_limit(supervisor):
    robots = random_robots(60, seed=22)
    robots.update(binding_torque_limit(robots, np.random.default_rng(2)))
    assert_core_matches_reference(robots, decouple=supervisor == "dwell", **RUNS[supervisor])
    # The limit binds: most robots end elsewhere than without it, and spend less effort.
    kw = dict(dt=DT, t_end=RUNS[supervisor]["t_end"], supervisor=supervisor)
    limited = passwmr.simulate(robots, **kw).summary
    free = passwmr.simulate({**robots, "tau_max": math.inf}, **kw).summary
    moved = np.abs(limited[STATE].to_numpy() - free[STATE].to_numpy()).max(axis=1) > 1e-6
    assert moved.mean() > 0.8, moved.mean()
    assert (limited["effort"] < free["effort"]).mean() > 0.8


@pytest.mark.crosscheck
@pytest.mark.parametrize("supervisor", ["dwell", "theorem"])
def test_sensor_noise(supervisor):
    robots = random_robots(60, seed=23)
    robots.update(sensor_noise(robots, np.random.default_rng(3)))
    assert_core_matches_reference(robots, decouple=supervisor == "theorem", **RUNS[supervisor])


@pytest.mark.crosscheck
@pytest.mark.parametrize("supervisor", ["dwell", "theorem"])
@pytest.mark.parametrize("period", [5, 20])
def test_sampled_data_control(period, supervisor):
    robots = random_robots(60, seed=24 + period)
    robots["t_c"] = np.full(60, period * DT)
    assert_core_matches_reference(robots, decouple=period == 5, **RUNS[supervisor])


@pytest.mark.crosscheck
@pytest.mark.parametrize("decouple", [True, False])
def test_polar_baseline(decouple):
    robots = polar_robots(60, seed=25)
    robots.update(mismatch(robots, np.random.default_rng(5)))
    assert_core_matches_reference(robots, controller="polar", decouple=decouple, t_end=8.0)


@pytest.mark.crosscheck
@pytest.mark.parametrize("controller", ["switching", "polar"])
def test_every_option_together(controller):
    rng = np.random.default_rng(6)
    robots = polar_robots(60, seed=26) if controller == "polar" else random_robots(60, seed=26)
    robots.update(mismatch(robots, rng))
    robots.update(sensor_noise(robots, rng, level=5e-4))
    limits = binding_torque_limit(robots, rng)
    limits["tau_max"] = np.where(rng.random(60) < 0.5, limits["tau_max"], math.inf)  # some unlimited
    robots.update(limits)
    robots["t_c"] = rng.choice([0.0, DT, 3 * DT, 10.4 * DT], 60)  # 10.4 dt: n_c = 10
    switching = controller == "switching"
    assert_core_matches_reference(robots, controller=controller, supervisor="dwell", t_end=8.0,
                                  record_every=100, min_switches=200 * switching)  # fmt: skip


# ---------------------------------------------------------------------------------------------
# Facts.

OFF = {"m_hat": math.nan, "inertia_hat": math.nan, "d_hat": math.nan, "tau_max": math.inf,
       "wheel_r": 0.1, "wheel_c": 0.2, "noise_x": 0.0, "noise_y": 0.0, "noise_theta": 0.0,
       "noise_v": 0.0, "noise_w": 0.0, "noise_seed": 0.0, "t_c": 0.0, "k_rho": 1.0, "k_alpha": 3.0,
       "k_beta": 2.0, "k_inner": 20.0}  # fmt: skip
OUTPUTS = list(_result.SUMMARY_OUTPUTS)


def assert_same_run(a, b, columns=None):
    """Bit-identical summaries (all columns, or `columns`) and switch logs."""
    sa, sb = (a.summary, b.summary) if columns is None else (a.summary[columns], b.summary[columns])
    pd.testing.assert_frame_equal(sa, sb, check_exact=True)
    pd.testing.assert_frame_equal(a.switches, b.switches, check_exact=True)


def assert_different_run(a, b):
    """Final states apart by more than 1e-6 somewhere."""
    assert np.abs(a.summary[STATE].to_numpy() - b.summary[STATE].to_numpy()).max() > 1e-6


SMALL = dict(dt=DT, t_end=6.0, log_switches=1000)


def test_the_option_columns_match_the_defaults():
    assert {k: passwmr.DEFAULTS[k] for k in OFF} == pytest.approx(OFF, nan_ok=True)


@pytest.mark.parametrize("simulator", SIMULATORS)
@pytest.mark.parametrize("supervisor", ["dwell", "theorem"])
def test_every_option_off_is_the_plain_run(simulator, supervisor):
    simulate = SIMULATORS[simulator]
    robots = random_robots(8, seed=31)
    kw = dict(SMALL, supervisor=supervisor)
    plain = simulate(robots, **kw)
    assert plain.summary["n_switch"].sum() > 0
    assert_same_run(simulate({**robots, **OFF}, **kw), plain)  # the defaults, given explicitly
    if simulator == "core":  # and one at a time: the core decides per option whether a pack skips it
        for name, value in OFF.items():
            assert_same_run(simulate({**robots, name: value}, **kw), plain)
    # Values that change nothing either: estimates equal to the truth, the wheels' geometry with
    # no torque limit, a noise seed without noise, the baseline's gains under the switching law.
    rng = np.random.default_rng(0)
    same = {"m_hat": robots["m"], "inertia_hat": robots["inertia"], "d_hat": robots["d"],
            "wheel_r": rng.uniform(0.05, 0.5, 8), "wheel_c": rng.uniform(0.05, 0.5, 8),
            "noise_seed": rng.integers(0, 2**53, 8).astype(float), "k_rho": 0.3, "k_alpha": 7.0,
            "k_beta": 0.4, "k_inner": 2.0}  # fmt: skip
    assert_same_run(simulate({**robots, **same}, **kw), plain, OUTPUTS)


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_noise_seed_without_noise_is_the_plain_run(simulator):
    simulate = SIMULATORS[simulator]
    robots = random_robots(8, seed=32)
    plain = simulate(robots, supervisor="dwell", **SMALL)
    seeded = simulate({**robots, "noise_seed": np.arange(1.0, 9.0) * 12345}, supervisor="dwell", **SMALL)
    assert_same_run(seeded, plain, OUTPUTS)


@pytest.mark.parametrize("simulator", SIMULATORS)
@pytest.mark.parametrize("controller", ["switching", "polar"])
def test_one_robot_with_every_option_leaves_the_others_alone(simulator, controller):
    simulate = SIMULATORS[simulator]
    robots = random_robots(8, seed=39)
    kw = dict(SMALL, t_end=3.0, supervisor="theorem", controller=controller)
    plain = simulate(robots, **kw)
    first = np.arange(8) == 0  # the options on robot 0 only
    options = {"m_hat": np.where(first, 1.2 * robots["m"], np.nan), "d_hat": np.where(first, 0.0, np.nan),
               "inertia_hat": np.where(first, 0.8 * robots["inertia"], np.nan),
               "tau_max": np.where(first, 0.1, np.inf), "t_c": np.where(first, 4 * DT, 0.0),
               "noise_seed": 99.0, **{f"noise_{c}": np.where(first, 1e-3, 0.0) for c in STATE}}  # fmt: skip
    mixed = simulate({**robots, **options}, **kw)
    pd.testing.assert_frame_equal(mixed.summary[OUTPUTS].iloc[1:], plain.summary[OUTPUTS].iloc[1:],
                                  check_exact=True)  # fmt: skip
    pd.testing.assert_frame_equal(mixed.switches[mixed.switches["robot"] > 0].reset_index(drop=True),
                                  plain.switches[plain.switches["robot"] > 0].reset_index(drop=True),
                                  check_exact=True)  # fmt: skip
    assert abs(mixed.summary.loc[0, "x"] - plain.summary.loc[0, "x"]) > 1e-6


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_inertia_hat_acts_only_on_the_baseline(simulator):
    simulate = SIMULATORS[simulator]
    robots = polar_robots(6, seed=33)
    off = {**robots, "inertia_hat": robots["inertia"] * np.linspace(0.5, 1.6, 6)}
    kw = dict(SMALL, t_end=4.0, supervisor="dwell")
    for decouple in (True, False):
        switching = simulate(robots, decouple=decouple, **kw)
        assert switching.summary["n_switch"].sum() > 0
        assert_same_run(simulate(off, decouple=decouple, **kw), switching, OUTPUTS)
    polar = simulate(robots, controller="polar", **kw)
    assert_different_run(simulate(off, controller="polar", **kw), polar)
    # m_hat acts on both.
    m_off = {**robots, "m_hat": robots["m"] * 1.3}
    assert_different_run(simulate(m_off, decouple=True, **kw), simulate(robots, decouple=True, **kw))
    assert_different_run(simulate(m_off, controller="polar", **kw), polar)


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_polar_baseline_ignores_decouple_and_the_supervisor(simulator):
    simulate = SIMULATORS[simulator]
    robots = polar_robots(6, seed=34)
    robots["d"] = np.full(6, 0.4)
    kw = dict(SMALL, t_end=3.0, controller="polar")
    base = simulate(robots, decouple=True, supervisor="theorem", **kw)
    assert_same_run(simulate(robots, decouple=False, supervisor="dwell", **kw), base, OUTPUTS)
    s = base.summary
    assert (s["n_switch"] == 0).all() and len(base.switches) == 0
    assert (s["sigma"] == robots["sigma0"]).all() and s["t_last_switch"].isna().all()
    assert s["premise_all"].all() and s["phi_decreasing"].all() and s["ratio_min"].isna().all()
    # No bound (15) is needed: a robot whose bound is not > 0 runs under supervisor="theorem".
    flat = simulate({**robots, "theta2": robots["theta1"]}, supervisor="theorem", **kw)
    assert flat.summary["c_m"].isna().all() and flat.summary["kappa_max"].isna().all()
    with pytest.raises(passwmr.InvalidInputError):
        simulate({**robots, "theta2": robots["theta1"]}, supervisor="theorem", **SMALL)


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_premise_is_what_truly_held(simulator):
    """The supervisor sees m_hat and the noisy state; the log's premise is conditions 1) and 2) on the
    true state with the true m on both sides of 1), and the summary's kappa_max is the one used (m_hat)."""
    simulate = SIMULATORS[simulator]
    robots = random_robots(16, seed=40)
    kw = dict(dt=DT, t_end=8.0, supervisor="theorem", log_switches=1000)
    optimistic = {"m_hat": 0.5 * robots["m"]}  # the supervisor thinks the robot lighter, so slower
    noisy = {"noise_x": 4e-3, "noise_y": 4e-3, "noise_seed": np.arange(16.0)}
    for extra, broken in ((optimistic, "kappa_v"), (noisy, "dist")):
        res = simulate({**robots, **extra}, **kw)
        sw, s = res.switches, res.summary
        m_hat = extra.get("m_hat", robots["m"])
        used = 2 * robots["b"] ** 2 * s["c_m"] ** 2 * robots["delta_o"] ** 2 / m_hat  # with m_hat
        np.testing.assert_allclose(s["kappa_max"], used, rtol=1e-14)
        true_kappa_max = (used * m_hat / robots["m"]).to_numpy()[sw["robot"]]  # with the true m
        slow, near = sw["kappa_v"] <= true_kappa_max, sw["dist"] <= robots["delta_m"][sw["robot"]]
        np.testing.assert_array_equal(sw["premise"], slow & near)
        violated = ~slow if broken == "kappa_v" else ~near
        assert violated.sum() >= 3, violated.sum()  # the supervisor was wrong about the truth
        assert (~sw["premise"]).sum() >= 3 and not s["premise_all"].all()


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_the_noise_stream_is_reproducible_and_seeded(simulator):
    simulate = SIMULATORS[simulator]
    robots = random_robots(8, seed=35)
    robots.update(noise_x=2e-3, noise_y=2e-3, noise_theta=1e-2, noise_v=1e-2, noise_w=1e-2)
    kw = dict(SMALL, supervisor="dwell")
    seeds = np.arange(8.0) * 1000 + 17
    first = simulate({**robots, "noise_seed": seeds}, **kw)
    assert_same_run(simulate({**robots, "noise_seed": seeds}, **kw), first)
    other = simulate({**robots, "noise_seed": seeds + 1}, **kw)
    diff = np.abs(first.summary[STATE].to_numpy() - other.summary[STATE].to_numpy()).max(axis=1)
    assert (diff > 1e-9).all(), diff  # every robot's run changes with its seed
    noiseless = simulate(robots, **{**kw})
    assert_different_run(first, noiseless)
    # A robot's noise depends on its seed only, not on its row or its pack mates.
    backwards = {k: (v[::-1] if np.ndim(v) else v) for k, v in {**robots, "noise_seed": seeds}.items()}
    reordered = simulate(backwards, **kw).summary[OUTPUTS].iloc[::-1].reset_index(drop=True)
    exact = simulator == "core"  # numpy's vectorized sin/cos may differ in the last bit by position
    pd.testing.assert_frame_equal(reordered, first.summary[OUTPUTS], check_exact=exact, rtol=1e-12)


def test_the_noise_stream_bit_for_bit():
    """SplitMix64 (its published first outputs from state 0), U and the key, as specified."""
    # The SplitMix64 generator seeded with 0 returns h(0), h(gamma), h(2 gamma), ...
    gamma = 0x9E3779B97F4A7C15
    states = np.array([(k * gamma) % 2**64 for k in range(3)], dtype=np.uint64)
    assert reference.splitmix64(states).tolist() == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4,
                                                     0x06C45D188009454F]  # fmt: skip
    assert reference.splitmix64(np.uint64(2**64 - 1)).dtype == np.uint64  # wraps, no warning
    u = reference.uniform(np.arange(100_000, dtype=np.uint64))
    assert 0.0 <= u.min() and u.max() < 1.0 and abs(u.mean() - 0.5) < 0.01
    assert reference.uniform(np.uint64(0))[0] == (0xE220A8397B1DCDAF >> 11) * 2.0**-53
    p = {**{f"noise_{c}": np.array([1.0]) for c in STATE}, "noise_y": np.array([0.0])}
    key = reference.splitmix64(np.uint64(42))
    draws = np.stack(reference.measurement_error(key, np.arange(20_000), p), axis=1)  # (j, c)
    assert (draws[:, 1] == 0).all()  # no noise, no draw
    normal = draws[:, [0, 2, 3, 4]]
    assert np.abs(normal.mean(axis=0)).max() < 0.03 and np.abs(normal.std(axis=0) - 1).max() < 0.03
    j, c = 7, 3
    i = int(key[0]) + 10 * j + 2 * c
    u1, u2 = (int(reference.splitmix64(np.uint64(i + k))[0]) >> 11 for k in (0, 1))
    u1, u2 = u1 * 2.0**-53, u2 * 2.0**-53
    expected = math.sqrt(-2 * math.log(1 - u1)) * math.cos(2 * math.pi * u2)
    assert draws[j, c] == pytest.approx(expected, rel=1e-15, abs=0)


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_a_tiny_torque_limit_holds_the_robot(simulator):
    simulate = SIMULATORS[simulator]
    robots = random_robots(8, seed=36)
    robots.update(v0=0.0, w0=0.0)
    kw = dict(SMALL, t_end=2.0, supervisor="dwell")
    tiny = {**robots, "tau_max": 1e-6}  # |u_v| <= 2 tau_max / r = 2e-5: x moves < 1e-5 t^2
    s = simulate(tiny, **kw).summary
    moved = np.hypot(s["x"] - robots["x0"], s["y"] - robots["y0"])
    assert moved.max() < 1e-4, moved.max()
    assert (np.abs(s["v"]) < 1e-4).all()
    # With the wheel torques in [-T, T]: |u|^2 <= 4 T^2 max(1, c^2)/r^2 at every step, and, while a
    # wheel is saturated, |u|^2 >= 4 T^2 c^2/(r^2 (1 + c^2)) (with r = 0.1, c = 0.2).
    r, c, t_end = 0.1, 0.2, kw["t_end"]
    upper, lower = 4 * max(1, c**2) / r**2 * t_end, 4 * c**2 / (r**2 * (1 + c**2)) * t_end
    assert (s["effort"] <= upper * 1e-12 * (1 + 1e-12)).all()
    assert (s["effort"] >= lower * 1e-12 * (1 - 1e-12)).all()  # saturated throughout
    limited = simulate({**robots, "tau_max": 0.05}, **kw).summary
    assert (limited["effort"] <= upper * 0.05**2 * (1 + 1e-12)).all()
    free = simulate(robots, **kw).summary
    assert (free["effort"] > upper * 0.05**2).all()
    assert np.hypot(free["x"] - robots["x0"], free["y"] - robots["y0"]).min() > 1e-2


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_the_effort_is_the_integral_of_the_input(simulator):
    """Without options: effort = sum over steps of |u(s_{k-1})|^2 dt with u of (6), from the trajectory."""
    simulate = SIMULATORS[simulator]
    robots = random_robots(4, seed=37)
    res = simulate(robots, dt=DT, t_end=3.0, supervisor="dwell", decouple=True, record_every=1)
    tr = res.trajectory
    for r, one in tr.groupby("robot"):
        p = {k: np.asarray(v)[r] for k, v in robots.items()}
        s = tuple(one[c].to_numpy()[:-1] for c in STATE)
        theta_s = np.where(one["sigma"].to_numpy()[:-1] == 1, p["theta1"], p["theta2"])
        u_v, u_w = reference.control_law(s, theta_s, p, True)
        assert res.summary.loc[r, "effort"] == pytest.approx(np.sum((u_v**2 + u_w**2) * DT), rel=1e-12)


# A robot well inside a wide level set with sigma = 1: c3 is false, so no switch ever happens.
SMOOTH = dict(x0=0.6, y0=-0.4, theta0=1.0, v0=0.4, w0=0.7, d=0.3, m=1.3, inertia=0.8,
              b=0.7, k_v=1.5, b_w=0.9, k_w=2.0, delta_o=3.0, sigma0=1.0)  # fmt: skip


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_zero_order_hold_converges_at_first_order(simulator):
    simulate = SIMULATORS[simulator]
    periods = [0, 8, 4, 2]  # t_c in steps
    robots = {k: np.full(len(periods), v) for k, v in SMOOTH.items()}
    robots["t_c"] = np.array(periods) * DT
    s = simulate(robots, dt=DT, t_end=4.0, supervisor="dwell").summary
    assert (s["n_switch"] == 0).all()
    final = s[STATE].to_numpy()
    error = np.linalg.norm(final[1:] - final[0], axis=1)  # against continuous control
    assert error[0] > 1e-3  # the hold matters
    ratios = error[:-1] / error[1:]
    assert ((1.8 < ratios) & (ratios < 2.2)).all(), ratios


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_sampled_supervisor_switches_at_the_samples_only(simulator):
    simulate = SIMULATORS[simulator]
    robots = dict(x0=[3.0, -2.5], y0=[-2.0, 2.0], theta0=[0.5, 2.0], tau_d=[0.3, 0.2], delta_o=0.05,
                  t_c=[7 * DT, 0.0])  # fmt: skip
    res = simulate(robots, dt=DT, t_end=4.0, supervisor="dwell")
    sw = res.switches
    sampled, continuous = sw[sw["robot"] == 0]["k"].to_numpy(), sw[sw["robot"] == 1]["k"].to_numpy()
    # n_d = 150 steps, checked every 7 steps: at the first sample at or after k_last + 150.
    expected = [154]
    while len(expected) < len(sampled):
        expected.append(7 * math.ceil((expected[-1] + 150) / 7))
    assert sampled.tolist() == expected and len(sampled) > 5
    assert continuous.tolist() == [100 * i for i in range(1, len(continuous) + 1)]


@pytest.mark.parametrize("simulator", SIMULATORS)
def test_polar_baseline_reaches_the_goal_pose(simulator):
    simulate = SIMULATORS[simulator]
    rng = np.random.default_rng(38)
    n = 6
    robots = dict(x0=rng.uniform(-2, 2, n), y0=rng.uniform(-2, 2, n), theta0=rng.uniform(-3, 3, n),
                  v0=rng.uniform(-0.5, 0.5, n), theta1=rng.uniform(-3, 3, n), x_d=0.3, y_d=-0.2,
                  d=0.2, m=1.5, inertia=0.7)  # fmt: skip
    s = simulate(robots, dt=DT, t_end=15.0, controller="polar").summary
    rho = np.hypot(s["x"] - 0.3, s["y"] + 0.2)
    heading = np.abs(reference.wrap(s["theta"].to_numpy() - robots["theta1"]))
    assert rho.max() < 1e-3 and heading.max() < 1e-3, (rho.max(), heading.max())
    assert (s["n_switch"] == 0).all() and (s["status"] == "ok").all()
    assert (s["t_enter"] > 0).all()  # measured as for the switching law: all end inside L


@pytest.mark.parametrize("simulator", ["core", "reference"])
def test_the_effort_of_a_diverged_robot_counts_its_last_step(simulator):
    # w0 = 1e100: m d w^2 overflows within the first step, taken from a finite state with both wheel
    # torques at -tau_max, so u = (-2 tau_max / r, 0) and the effort is (2 tau_max / r)^2 dt.
    robots = dict(x0=[1.0], y0=[0.5], theta0=[0.3], w0=[1e100], d=[0.5], tau_max=[1.0])
    s = SIMULATORS[simulator](robots, dt=DT, t_end=10 * DT, supervisor="dwell").summary
    assert s.loc[0, "status"] == "diverged"
    assert s.loc[0, "effort"] == pytest.approx((2 * 1.0 / 0.1) ** 2 * DT, rel=1e-12)
