"""Facts each implementation must reproduce on its run path (passwmr.simulate, the Rust core, and
reference.simulate, each alone): RK4 order, (9), (10), dwell timing, t_enter, the bound (15)."""

import math

import numpy as np
import pytest

import passwmr
from passwmr import _result, reference

SIMULATORS = {"core": passwmr.simulate, "reference": reference.simulate}
BOUNDS = {"core": passwmr.cm_bound, "reference": reference.cm_bound}


@pytest.fixture(params=list(SIMULATORS))
def impl(request):
    return request.param


@pytest.fixture
def run(impl):
    return SIMULATORS[impl]


@pytest.fixture
def cm_bound(impl):
    return BOUNDS[impl]


# A robot well inside a wide level set with sigma = 1: c3 is false, so no switch ever happens.
SMOOTH = dict(x0=0.6, y0=-0.4, theta0=1.0, v0=0.4, w0=0.7, d=0.3, m=1.3, inertia=0.8,
              b=0.7, k_v=1.5, b_w=0.9, k_w=2.0, delta_o=3.0, sigma0=1.0)  # fmt: skip


def final_state(res):
    return res.summary.loc[0, ["x", "y", "theta", "v", "w"]].to_numpy(dtype=float)


@pytest.mark.parametrize("decouple", [True, False])
def test_rk4_global_error_is_fourth_order(decouple, run):
    finals = []
    for dt in (0.04, 0.02, 0.01):
        res = run({k: [v] for k, v in SMOOTH.items()}, dt=dt, t_end=4.0, supervisor="dwell",
                  decouple=decouple)  # fmt: skip
        assert res.summary.loc[0, "n_switch"] == 0
        finals.append(final_state(res))
    ratio = np.linalg.norm(finals[0] - finals[1]) / np.linalg.norm(finals[1] - finals[2])
    assert 14.0 < ratio < 18.0, ratio


def test_w_dynamics_with_decoupling_is_the_damped_oscillator_9(run):
    inertia, b_w, k_w, theta1, theta0, w0 = 2.0, 0.6, 3.0, 0.4, -1.0, 0.5
    robots = dict(x0=[0.5], y0=[0.5], theta0=[theta0], v0=[0.3], w0=[w0], d=[0.5], inertia=[inertia],
                  b_w=[b_w], k_w=[k_w], theta1=[theta1], delta_o=[10.0])  # fmt: skip
    a = b_w / (2 * inertia)
    wd = math.sqrt(k_w / inertia - a * a)
    e0 = theta0 - theta1
    c = (w0 + a * e0) / wd
    errs = {}
    for decouple in (True, False):
        res = run(robots, dt=1e-3, t_end=5.0, supervisor="dwell", decouple=decouple, record_every=10)
        tr = res.trajectory
        t = tr["t"].to_numpy()
        env = np.exp(-a * t)
        e = env * (e0 * np.cos(wd * t) + c * np.sin(wd * t))  # I e'' + b_w e' + k_w e = 0 (9)
        de = env * ((c * wd - a * e0) * np.cos(wd * t) - (e0 * wd + a * c) * np.sin(wd * t))
        assert (tr["sigma"] == 1).all() and len(tr) == 501
        errs[decouple] = max(np.abs(tr["theta"] - theta1 - e).max(), np.abs(tr["w"] - de).max())
    assert errs[True] < 1e-9, errs
    assert errs[False] > 1e-4, errs  # without decoupling (9) does not hold: the test can tell


def test_v_energy_decreases_by_the_damping_integral_10(run):
    m, b = 1.5, 0.8
    robots = dict(x0=[2.0], y0=[-1.5], theta0=[0.3], v0=[0.5], w0=[-0.4], d=[0.4], m=[m], b=[b],
                  tau_d=[1.0], delta_o=[0.05])  # fmt: skip
    defect = {}
    for decouple in (True, False):
        res = run(robots, dt=1e-3, t_end=8.0, supervisor="dwell", decouple=decouple, record_every=1)
        assert res.summary.loc[0, "n_switch"] >= 5
        tr = res.trajectory
        v_v = (tr["kappa_v"] + tr["phi"]).to_numpy()  # V_v = kappa_v + phi_v
        p = b * tr["v"].to_numpy() ** 2
        dt = 1e-3
        simpson = dt / 3 * (p[:-2:2] + 4 * p[1:-1:2] + p[2::2])  # over [t_k, t_k+2], k even
        defect[decouple] = np.abs(v_v[2::2] - v_v[:-2:2] + simpson).max()
        if decouple:
            assert abs(v_v[-1] - v_v[0] + simpson.sum()) < 1e-9
    assert defect[True] < 1e-11, defect
    assert defect[False] > 1e-6, defect


def test_dwell_switches_at_the_multiples_of_n_d_while_outside(run):
    robots = dict(x0=[3.0, -2.5, 1.0], y0=[-2.0, 2.0, 3.0], theta0=[0.5, 2.0, -1.0],
                  tau_d=[0.3004, 0.1996, 0.5], delta_o=0.05, sigma0=[2.0, 1.0, 1.0])  # fmt: skip
    n_d, count = [300, 200, 500], [20, 30, 12]  # n_d = floor(tau_d/dt + 0.5)
    res = run(robots, dt=1e-3, t_end=6.0, supervisor="dwell", log_switches=64)
    sw, s = res.switches, res.summary
    assert (sw["phi"] > 0.05**2).all() and s["n_switch"].tolist() == count
    assert sw["robot"].tolist() == [r for r in range(3) for _ in range(count[r])]  # robot, then i
    for r in range(3):
        one = sw[sw["robot"] == r]
        assert one["i"].tolist() == list(range(1, count[r] + 1))
        assert (one["k"] == n_d[r] * one["i"]).all()
        assert one["sigma"].tolist() == ([1, 2] if r == 0 else [2, 1]) * (count[r] // 2)
        assert s.loc[r, "t_last_switch"] == n_d[r] * count[r] * 1e-3
    assert (sw["t"].to_numpy() == sw["k"].to_numpy() * 1e-3).all()  # t_k = k*dt, a product
    assert s["sigma"].tolist() == [2, 1, 1] and (s["n_switch_inside"] == 0).all()
    assert s["t_enter"].isna().all()
    few = run(robots, dt=1e-3, t_end=6.0, supervisor="dwell", log_switches=3)
    assert few.switches["i"].tolist() == [1, 2, 3] * 3 and few.summary["n_switch"].tolist() == count
    none = run(robots, dt=1e-3, t_end=6.0, supervisor="dwell", log_switches=0).switches
    assert list(none.columns) == list(_result.SWITCH_COLUMNS) and len(none) == 0
    assert none["k"].dtype == np.int64 and none["premise"].dtype == bool


def test_inside_with_sigma_2_switches_once_to_sigma_1(run):
    robots = dict(x0=[0.05], y0=[0.03], theta0=[1.2], sigma0=[2.0], tau_d=[0.25])  # 3) b)
    res = run(robots, dt=1e-3, t_end=3.0, supervisor="dwell")
    s = res.summary.loc[0]
    assert res.switches["k"].tolist() == [250] and res.switches["sigma"].tolist() == [1]
    assert s["n_switch"] == 1 and s["n_switch_inside"] == 1 and s["sigma"] == 1
    assert s["phi_decreasing"] and np.isnan(s["ratio_min"]) and s["t_enter"] == 0.0


def test_t_enter_starts_the_final_run_inside_the_level_set(run):
    rng = np.random.default_rng(3)
    robots = dict(x0=rng.uniform(-1, 1, 12), y0=rng.uniform(-1, 1, 12), theta0=rng.uniform(-3, 3, 12),
                  v0=rng.uniform(-1, 1, 12), tau_d=0.4, delta_o=0.3)  # fmt: skip
    res = run(robots, dt=2e-3, t_end=6.0, supervisor="dwell", record_every=1)
    re_entered = 0
    for r, tr in res.trajectory.groupby("robot"):
        inside = (tr["phi"] <= 0.3**2).to_numpy()
        t_enter = res.summary.loc[r, "t_enter"]
        if not inside[-1]:
            assert np.isnan(t_enter)
            continue
        first = len(inside) - np.argmin(inside[::-1]) if not inside.all() else 0
        assert t_enter == tr["t"].to_numpy()[first]
        re_entered += inside[:first].any()
    assert re_entered > 0  # some robot was inside, left, and came back
    assert res.summary["t_enter"].isna().any()


def test_theorem_switches_satisfy_its_conditions(run):
    rng = np.random.default_rng(7)
    robots = dict(x0=rng.uniform(-2, 2, 8), y0=rng.uniform(-2, 2, 8), theta0=rng.uniform(-3, 3, 8))
    res = run(robots, dt=2e-3, t_end=20.0)
    sw, s = res.switches, res.summary
    assert len(sw) > 0 and sw["premise"].all() and s["premise_all"].all()
    assert (sw["dist"] <= 0.01).all()
    assert (sw["kappa_v"] <= s["kappa_max"].to_numpy()[sw["robot"]]).all()
    assert (sw.groupby("robot")["k"].diff().dropna() > 0).all()  # robot order, then switch order
    assert set(s.columns) >= set(_result.SUMMARY_OUTPUTS) and (s["status"] == "ok").all()


def test_robot_that_never_leaves_the_level_set(run):
    res = run(dict(x0=[0.05], y0=[0.02], theta0=[0.0]), dt=1e-3, t_end=0.9996, record_every=1)
    s = res.summary.loc[0]
    assert s["t_enter"] == 0.0 and s["n_switch"] == 0 and np.isnan(s["t_last_switch"])
    assert np.isnan(s["ratio_min"]) and s["phi_decreasing"] and s["premise_all"]
    assert res.trajectory["k"].tolist() == list(range(1001))  # n_steps = floor(t_end/dt + 0.5)


def test_cm_bound_right_angle(run, cm_bound):
    # The worst point of (13) for M_1 = y axis, M_2 = x axis: the corner (delta_m, y) of the strip
    # |x| <= delta_m on L's boundary x^2 + y^2 = 2 delta_o^2/k_v; its distance to the strip
    # |y| <= delta_m over sqrt(phi_v) = delta_o is the bound (a derivation apart from (15)'s).
    def corner(k_v):
        return (math.sqrt(2 * 0.1**2 / k_v - 0.01**2) - 0.01) / 0.1

    expected = corner(1.0)
    assert cm_bound(1.0, 0.0, math.pi / 2, 0.1, 0.01) == pytest.approx(expected, rel=1e-14)
    assert cm_bound(4.0, 0.0, math.pi / 2, 0.1, 0.01) == pytest.approx(corner(4.0), rel=1e-14)
    s = run(dict(x0=[1.0, 1.0], y0=[0.0, 0.0], theta0=[0.0, 0.0], c_m=[math.nan, 0.5]), t_end=0.01).summary
    assert s["c_m"].tolist() == pytest.approx([expected, 0.5], rel=1e-14)
    assert s["kappa_max"].tolist() == pytest.approx([2 * expected**2 * 0.01, 2 * 0.25 * 0.01], rel=1e-14)


def test_cm_bound_folds_psi_o_and_broadcasts(cm_bound):
    quarter = cm_bound(1.0, 0.0, math.pi / 4, 0.1, 0.01)
    folded = cm_bound(1.0, [0.0, 0.0, 0.0, 1.0], [3 * math.pi / 4, -math.pi / 4,
                                5 * math.pi / 4, 1.0 + math.pi / 4], 0.1, 0.01)  # fmt: skip
    assert folded.shape == (4,) and folded == pytest.approx([quarter] * 4, rel=1e-12)
    assert quarter < cm_bound(1.0, 0.0, math.pi / 2, 0.1, 0.01)
    assert np.isnan(cm_bound(1.0, 0.0, math.pi / 2, 0.1, 0.2))  # delta_m > alpha*delta_o
    assert cm_bound(1.0, 0.0, 0.0, 0.1, 0.01) < 0  # M_1 = M_2: no bound


def test_dwell_without_a_bound_runs_with_nan_c_m(run):
    robots = dict(x0=[1.0], y0=[0.5], theta0=[0.0], delta_m=[0.5], tau_d=[0.5])  # s > 1: bound NaN
    res = run(robots, dt=1e-3, t_end=3.0, supervisor="dwell")
    s = res.summary.loc[0]
    assert np.isnan(s["c_m"]) and np.isnan(s["kappa_max"])
    assert s["n_switch"] > 0 and not res.switches["premise"].any() and not s["premise_all"]


def test_proposition_1_fixed_sigma_converges_to_its_submanifold(run):
    rng = np.random.default_rng(8)
    n = 8
    theta2 = rng.uniform(0.2, 3.0, n)
    sigma0 = np.r_[np.ones(n // 2), 2 * np.ones(n // 2)]
    robots = dict(x0=rng.uniform(-3, 3, n), y0=rng.uniform(-3, 3, n), theta0=rng.uniform(-3, 3, n),
                  v0=rng.uniform(-1, 1, n), d=rng.uniform(0, 0.5, n), theta2=theta2, sigma0=sigma0,
                  tau_d=1e3)  # fmt: skip  # a dwell longer than the run: sigma never changes
    s = run(robots, dt=1e-2, t_end=80.0, supervisor="dwell").summary
    theta_sigma = np.where(sigma0 == 1, 0.0, theta2)  # theta1 = 0 by default
    dist = np.abs(s["x"] * np.cos(theta_sigma) + s["y"] * np.sin(theta_sigma))
    assert (s["n_switch"] == 0).all()
    assert np.abs(s["theta"] - theta_sigma).max() < 1e-6
    assert np.abs(s[["v", "w"]].to_numpy()).max() < 1e-6 and dist.max() < 1e-4
    assert np.hypot(s["x"], s["y"]).min() > 1e-3  # on M_sigma, not necessarily at the goal


def test_cm_bound_at_a_strip_as_wide_as_the_level_set(cm_bound):
    # delta_m = alpha delta_o exactly (k_v = 2: alpha = 1): dpsi = pi/2, a bound (negative), not NaN
    assert cm_bound(2.0, 0.0, math.pi / 2, 0.1, 0.1) == pytest.approx(-1.0, abs=1e-15)
    assert np.isnan(cm_bound(2.0, 0.0, math.pi / 2, 0.1, 0.1 * (1 + 1e-12)))


def test_reference_rk4_step_is_the_taylor_polynomial_for_a_linear_field():
    # y' = y: one classical RK4 step is 1 + h + h^2/2 + h^3/6 + h^4/24, with or without k1 given
    h = 0.1
    expected = 1 + h + h**2 / 2 + h**3 / 6 + h**4 / 24
    (alone,) = reference.rk4_step((1.0,), lambda s: (s[0],), h)
    (given,) = reference.rk4_step((1.0,), lambda s: (s[0],), h, k1=(1.0,))
    assert alone == pytest.approx(expected, rel=1e-15) and given == pytest.approx(expected, rel=1e-15)
