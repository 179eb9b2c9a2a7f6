"""The EKF's generated straight-line arithmetic (fmus/estimator/ekf_unrolled.py) against the
loops it replaces, written here as they were: the same floats, bit for bit; and the guards'
shortcut of the covariance ceiling (ekf_guards.py)."""

import math
import pickle
import struct

import numpy as np
import pytest

from seasquirt_fmus.estimator.ekf import ExtendedKalmanFilter
from seasquirt_fmus.estimator.ekf_packed import cholesky_succeeds, packed_index
from seasquirt_fmus.estimator.ekf_unrolled import (CovariancePrediction, CovarianceTests,
                                                   MeasurementUpdate)

D, W, E = 5, 6, 7


def bits(values):
    """The doubles' bit patterns: equal lists of these are the same floats, signed zeros and
    NaNs included."""
    return [struct.pack("<d", v) for v in values]


def random_packed(rng, n, spd=True):
    A = rng.standard_normal((n, n))
    M = A @ A.T + n * np.eye(n) if spd else A + A.T
    return [float(M[i][j]) for i in range(n) for j in range(i, n)]


def update_by_loops(P, Q, x, y, R, noisy, held):
    """The filter's update as the loops over index tables wrote it (P's noise in place)."""
    n = len(x)
    index = packed_index(n)
    for i in noisy:
        P[index[i][i]] += Q[i]
    p = [P[index[D][j]] for j in range(n)]
    S = p[D] + R
    K = [v / S for v in p]
    for i in held:
        K[i] = 0.0
    rows = [i for i in range(n) for _ in range(i, n)]
    cols = [j for i in range(n) for j in range(i, n)]
    updated = [v + ((S * (K[i] * K[j]) - K[i] * p[j]) - K[j] * p[i])
               for v, i, j in zip(P, rows, cols)]
    x[:] = [v + k * y for v, k in zip(x, K)]
    return updated, K, S


def prediction_by_loops(P, Q, forcing, b1, T, g_w, g_ww, b2, g_66, e=None):
    """The prediction's d and w rows and columns as the loops wrote them (P in place)."""
    n = int(round((math.sqrt(8 * len(P) + 1) - 1) / 2))
    index = packed_index(n)
    m_d, m_w = [], []
    for j in range(n):
        d = forcing * P[index[0][j]] + b1 * P[index[4][j]] + P[index[D][j]] + T * P[index[W][j]]
        w = (g_w * P[index[1][j]] + g_ww * P[index[2][j]] + forcing * P[index[3][j]]
             + b2 * P[index[4][j]] + g_66 * P[index[W][j]])
        if e is not None:
            d += e[0] * P[index[E][j]]
            w += e[1] * P[index[E][j]]
        m_d.append(d)
        m_w.append(w)
    for i in range(n):
        if i not in (D, W):
            P[index[D][i]], P[index[W][i]] = m_d[i], m_w[i]
    dd = forcing * m_d[0] + b1 * m_d[4] + m_d[D] + T * m_d[W]
    dw = forcing * m_w[0] + b1 * m_w[4] + m_w[D] + T * m_w[W]
    ww = g_w * m_w[1] + g_ww * m_w[2] + forcing * m_w[3] + b2 * m_w[4] + g_66 * m_w[W]
    if e is not None:
        dd += e[0] * m_d[E]
        dw += e[0] * m_w[E]
        ww += e[1] * m_w[E]
    P[index[D][D]], P[index[D][W]], P[index[W][W]] = dd + Q[D], dw, ww + Q[W]


@pytest.mark.parametrize("n", [7, 8])
@pytest.mark.parametrize("bias", [False, True])
def test_measurement_update_is_the_loops(n, bias):
    rng = np.random.default_rng(n + 10 * bias)
    parameters = [i for i in range(n) if i not in (D, W)]
    noisy_frozen = [4] if bias else []
    held = [i for i in parameters if i not in noisy_frozen]
    update = MeasurementUpdate(n, parameters, noisy_frozen, held)
    for trial in range(40):
        P = random_packed(rng, n, spd=trial % 3 != 2)
        if trial % 5 == 4:
            P[0] = -0.0  # a held zero: the frozen update's full branch
        Q = list(rng.uniform(0.0, 1.0, n))
        x = list(rng.standard_normal(n))
        y, R = float(rng.standard_normal()), float(rng.uniform(0.1, 10.0))
        for function, noisy, zeroed in ((update.adapting, parameters, []),
                                        (update.frozen, noisy_frozen, held)):
            P1, x1, P2, x2 = P[:], x[:], P[:], x[:]
            new, K, S = function(P1, Q, x1, y, R)
            old, K_old, S_old = update_by_loops(P2, Q, x2, y, R, noisy, zeroed)
            assert bits(new) == bits(old) and bits(K) == bits(K_old)
            assert bits(x1) == bits(x2) and bits(P1) == bits(P2) and S == S_old


@pytest.mark.parametrize("n", [7, 8])
def test_prediction_is_the_loops(n):
    rng = np.random.default_rng(n)
    prediction = CovariancePrediction(n)
    for _ in range(40):
        P = random_packed(rng, n)
        Q = list(rng.uniform(0.0, 1.0, n))
        args = [float(v) for v in rng.standard_normal(7)]
        P1, P2 = P[:], P[:]
        prediction.inactive(P1, Q, *args)
        prediction_by_loops(P2, Q, *args)
        assert bits(P1) == bits(P2)
        if n > E:
            e = [float(v) for v in rng.standard_normal(2)]
            P1, P2 = P[:], P[:]
            prediction.active(P1, Q, *args, *e)
            prediction_by_loops(P2, Q, *args, e=e)
            assert bits(P1) == bits(P2)


@pytest.mark.parametrize("n", [7, 8, 9])
def test_positive_definite_is_cholesky_succeeds(n):
    rng = np.random.default_rng(n)
    tests = CovarianceTests(n)
    index = packed_index(n)
    outcomes = set()
    for trial in range(200):
        P = random_packed(rng, n, spd=trial % 2 == 0)
        if trial % 7 == 3:  # nearly singular: the last pivot at round-off
            v = rng.standard_normal(n)
            P = [float(v[i] * v[j]) for i in range(n) for j in range(i, n)]
        if trial % 11 == 5:
            P[index[n - 1][n - 1]] = math.nan
        else:  # (the diagonal test is the guards' of a finite P)
            diagonal = [P[index[i][i]] for i in range(n)]
            assert tests.nonpositive_diagonal(P) is (min(diagonal) <= 0.0)
        expected = cholesky_succeeds(P, index, n)
        assert tests.positive_definite(P) is expected
        outcomes.add(expected)
    assert outcomes == {True, False}


def test_generated_functions_pickle_as_their_arguments():
    for value in (MeasurementUpdate(8, [0, 1, 2, 3, 4, 7], [4], [0, 1, 2, 3, 7]),
                  CovariancePrediction(8), CovarianceTests(8)):
        restored = pickle.loads(pickle.dumps(value))
        assert type(restored) is type(value) and vars(restored).keys() == vars(value).keys()
        for name, function in vars(value).items():
            if callable(function):
                assert getattr(restored, name).source == function.source


@pytest.mark.parametrize("factor", [1.0 + 2.0 ** -52, 3.0])
def test_one_entry_past_the_ceiling_resets_p_behind_the_hypot_shortcut(factor):
    ekf = ExtendedKalmanFilter((0.002, 0.9, -0.2, 0.02, -0.5), p0_diagonal=(1e-6,) * 7)
    ekf.initialize_state(1.0)
    ekf.update(1.0, adapt=False, sample=1)
    assert ekf.events.count("covariance_reset") == 0
    # an entry off the diagonal at the float above the ceiling (or 3 x it), all else tiny
    ekf.P_packed[1] = ekf.covariance_ceiling * factor
    ekf.Q = [0.0] * 7
    ekf.update(1.0, adapt=False, sample=2)  # frozen: the held entry is kept as it is
    assert ekf.events.count("covariance_reset") == 1
    assert ekf.P_packed == ekf._P0
