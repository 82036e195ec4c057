"""The array-level API of `import ilc` against numpy and scipy."""

import numpy as np
import pytest
import scipy.signal

import ilc
from conftest import NMP


def nmp_model():
    return ilc.StateSpace(np.array(NMP["A"], float), np.array(NMP["B"], float),
                          np.array(NMP["C"], float), np.array(NMP["D"], float), NMP["Ts"])


def numpy_lifted(A, B, C, D, N):
    """G (N x N, SISO) from the Markov parameters h_0 = D, h_j = C A^(j-1) B."""
    h = [D[0, 0]]
    power = np.eye(A.shape[0])
    for _ in range(1, N):
        h.append((C @ power @ B)[0, 0])
        power = A @ power
    G = np.zeros((N, N))
    for k in range(N):
        for i in range(k + 1):
            G[k, i] = h[k - i]
    return G


def test_simulate_matches_scipy_dlsim():
    m = nmp_model()
    u = np.sin(np.linspace(0, 3, 50))[:, None]
    y = m.simulate(u)
    _, y_ref, _ = scipy.signal.dlsim((m.A, m.B, m.C, m.D, m.sample_time), u)
    assert y.shape == (50, 1)
    np.testing.assert_allclose(y, y_ref, rtol=0, atol=1e-13)


def test_lifted_dense_is_the_markov_toeplitz():
    m = nmp_model()
    g = ilc.LiftedSystem(m, 30)
    assert g.relative_degree == 1 and g.shift == 1
    G = numpy_lifted(m.A, m.B, m.C, m.D, 30)
    np.testing.assert_allclose(g.dense(), G, rtol=0, atol=1e-13)
    u = np.cos(np.arange(30) * 0.3)
    np.testing.assert_allclose(g.apply(u), G @ u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g.apply_transpose(u), G.T @ u, rtol=0, atol=1e-12)


def test_ltv_lift_equals_lti_lift_for_a_constant_model():
    m = nmp_model()
    N = 12
    G, O = ilc.lift_ltv([m.A] * N, [m.B] * N, [m.C] * N, [m.D] * N, m.sample_time)
    np.testing.assert_allclose(G, numpy_lifted(m.A, m.B, m.C, m.D, N), rtol=0, atol=1e-13)
    assert O.shape == (N, 3)


@pytest.mark.parametrize("backend", ["riccati", "cholmod", "dense-reference"])
def test_norm_optimal_update_equals_numpy_normal_equations(backend):
    """u_{j+1} = u_j + (G^T Q G + S + R)^-1 (G^T Q e_j - R u_j) (Amann et
    al. 1996, eq. 8) over the influenceable samples (s = 1: outputs 1..N-1,
    inputs 0..N-2), built in numpy, equals the C++ law to 1e-12."""
    m = nmp_model()
    N, q, s, r = 40, 2.0, 0.05, 0.01
    rng = np.random.default_rng(3)
    u = rng.normal(size=N)
    e = rng.normal(size=N)
    law = ilc.NormOptimal(backend)
    law.setup(ilc.LiftedSystem(m, N), Q=q, S=s, R=r)
    u_next, summary = law.update(u, e)
    assert summary["solved"], summary

    G = numpy_lifted(m.A, m.B, m.C, m.D, N)[1:, :N - 1]
    H = q * G.T @ G + (s + r) * np.eye(N - 1)
    du = np.linalg.solve(H, q * G.T @ e[1:] - r * u[:N - 1])
    expected = u.copy()
    expected[:N - 1] += du
    assert np.max(np.abs(u_next - expected)) <= 1e-12 * np.max(np.abs(expected))


def test_norm_optimal_bounds_two_constrained_backends_agree():
    """With an active bound on u, Ipopt and the interior-point method (two
    independent solvers) give the same u_{j+1}, within the bound."""
    m = nmp_model()
    N = 40
    e = np.ones(N)
    u = np.zeros(N)
    results = []
    for backend in ("ipopt", "ipm"):
        law = ilc.NormOptimal(backend)
        law.setup(ilc.LiftedSystem(m, N), Q=1.0, S=0.01, u_min=[-0.5], u_max=[0.5])
        u_next, summary = law.update(u, e)
        assert summary["solved"], summary
        results.append(u_next)
    assert np.max(results[0]) <= 0.5 + 1e-7 and np.min(results[0]) >= -0.5 - 1e-7
    assert np.max(np.abs(results[0])) > 0.5 - 1e-6  # the bound is active
    np.testing.assert_allclose(results[0], results[1], rtol=0, atol=1e-6)


def test_butterworth_and_filtfilt_match_scipy():
    sos = ilc.butterworth(4, 20.0, 1000.0)
    ref = scipy.signal.butter(4, 20.0, fs=1000.0, output="sos")
    np.testing.assert_allclose(sos.sections, ref, rtol=1e-12, atol=1e-15)
    x = np.random.default_rng(1).normal(size=(500, 2))
    np.testing.assert_allclose(sos.filter(x), scipy.signal.sosfilt(ref, x, axis=0), atol=1e-12)
    np.testing.assert_allclose(sos.filtfilt(x), scipy.signal.sosfiltfilt(ref, x, axis=0),
                               atol=1e-11)


def test_serial_update_exact_inverse_cancels_the_error():
    """No Q filter, gain 1, exact inverse of a first-order plant: the
    correction change drives the plant output to e (after its one-sample
    delay), so the next error on the model is zero."""
    a, b = 0.9, 0.1
    m = ilc.StateSpace([[a]], [[b]], [[1.0]], [[0.0]], 0.01)
    N = 100
    t = np.arange(N) * 0.01
    e = np.sin(2 * np.pi * t) * t
    u = np.zeros(N)
    u_next = ilc.serial_update(m, u, e, gain=1.0, inversion="exact", q_filter="none")
    y = m.simulate((u_next - u)[:, None])[:, 0]
    np.testing.assert_allclose(y[1:], e[1:], rtol=0, atol=1e-9)


def test_damped_sinusoid_fit_recovers_the_mode():
    t = np.arange(0, 3, 0.002)
    f, zeta = 3.5, 0.05
    wd = 2 * np.pi * f * np.sqrt(1 - zeta**2)
    y = np.exp(-zeta * 2 * np.pi * f * t) * np.cos(wd * t) * 1e-3
    fit = ilc.fit_damped_sinusoid(t, y, f_min_hz=2.5, f_max_hz=6.0, frequencies=351)
    assert abs(fit["frequency_hz"] - f) <= 0.01 + 1e-9
    assert abs(fit["damping"] - zeta) / zeta < 0.15


def test_bad_sizes_are_value_errors_naming_the_matrix():
    with pytest.raises(ValueError, match="B"):
        ilc.StateSpace(np.eye(2), np.ones((3, 1)), np.ones((1, 2)), np.zeros((1, 1)), 0.01)
    with pytest.raises(ValueError, match="backend"):
        ilc.NormOptimal("newton")


@pytest.mark.parametrize("method, tolerance", [("equation_error", 0.01), ("output_error", 0.01)])
def test_drive_estimators_on_arrays_recover_the_rigid_drive(method, tolerance):
    """tests/identification/data/rigid_drive.csv was made with J = 0.05,
    d = 0.2, f_c = 0.5, tau_0 = 0.3 (make_drive_data.py). 1 %, as the C++
    test of the same log (drive_output_error_test.cpp): the model's smoothed
    friction differs from the generator's, which biases d and f_c by about
    0.2 % (some 30 standard deviations) in output error."""
    import os
    log = ilc._core.read_log(os.path.join(os.path.dirname(__file__), "..", "identification",
                                          "data", "rigid_drive.csv"))
    result = ilc.estimate_drive(log["t"][1] - log["t"][0], log["u"], log["q"][:, None],
                                kind="rigid", friction_velocity_scale=0.01,
                                parameters={"J": {"value": 0.08, "lower": 0.0}, "d": 0.1,
                                            "f_c": 0.2},
                                method=method)
    assert result["termination"] == "converged"
    for name, truth in (("J", 0.05), ("d", 0.2), ("f_c", 0.5), ("tau_0", 0.3)):
        assert result["parameters"][name]["estimate"] == pytest.approx(truth, rel=tolerance)
    with pytest.raises(ValueError, match="no parameter 'Jx'"):
        ilc.estimate_drive(0.001, log["u"], log["q"][:, None], parameters={"Jx": 1.0})
