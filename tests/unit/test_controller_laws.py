"""Control-law designs against closed forms, python-control and scipy (Section 3.2, App. 4)."""

import math

import control
import numpy as np
import pytest
import scipy.linalg

from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, HEADING_NOMINAL
from seasquirt_fmus.controller.lqg import (LQGLaw, controllable_form_transform,
                                           lqr_gains_analytic, riccati_analytic)
from seasquirt_fmus.controller.pole_placement import PolePlacementLaw, pole_placement_gains
from seasquirt_fmus.controller.robust import (RobustLaw, robust_closed_loop_matrix,
                                              robust_gains)
from seasquirt_fmus.controller.sliding_mode import SlidingModeLaw, boundary_layer_pole
from tests.support import T, oracle_reduced_step

P = DEPTH_IDENTIFIED


def linear_model(a1, b1, b2, sample_time=T):
    """A, B of the linear part of eq. 3.2.4."""
    return np.array([[1.0, sample_time], [0.0, a1]]), np.array([[b1], [b2]])


def closed_loop_eigenvalues(a1, b1, b2, gains):
    A, B = linear_model(a1, b1, b2)
    return np.sort_complex(np.linalg.eigvals(A - B @ np.array([gains])))


def random_models(count, seed):
    """Random (a1, b1, b2) around both channels' scales, all controllable."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        a1 = rng.uniform(-0.5, 1.2)
        b2 = rng.uniform(1e-3, 3.0) * rng.choice([-1.0, 1.0])
        b1 = rng.uniform(-0.1, 0.1) * abs(b2)
        yield a1, b1, b2


# -- pole placement ------------------------------------------------------------------
def test_pole_placement_gains_identified_model_match_design_md_erratum():
    k1, k2 = pole_placement_gains(P.a1, P.b1, P.b2, (0.7, 0.8), T)
    assert k1 == pytest.approx(14.2857, abs=1e-4)
    assert k2 == pytest.approx(18.5714, abs=1e-4)


def test_equation_3_2_6_as_transcribed_gives_595_and_is_not_used():
    """The printed eq. 3.2.6 gives K1 = 595 (docs/design.md erratum); ours does not."""
    p1, p2 = 0.7, 0.8
    det_a = -P.b1 * P.b2 - P.b2 * (T * P.b2 - P.a1 * P.b1)
    printed_k1 = (-P.b2 * (p1 + 1 + P.a1) - P.b2 * (p2 - P.a1)) / det_a
    assert printed_k1 == pytest.approx(595.2, abs=0.1)
    assert pole_placement_gains(P.a1, P.b1, P.b2, (p1, p2), T)[0] != pytest.approx(printed_k1)


def test_pole_placement_eigenvalues_and_python_control_place_on_random_models():
    rng = np.random.default_rng(3)
    for a1, b1, b2 in random_models(200, seed=4):
        poles = np.sort(rng.uniform(-0.95, 0.95, size=2))
        if abs(poles[1] - poles[0]) < 1e-2:
            continue  # control.place (YT) needs distinct poles
        gains = pole_placement_gains(a1, b1, b2, tuple(poles), T)
        eig = closed_loop_eigenvalues(a1, b1, b2, gains)
        np.testing.assert_allclose(np.sort(eig.real), poles, atol=1e-7)
        A, B = linear_model(a1, b1, b2)
        np.testing.assert_allclose(gains, control.place(A, B, poles).ravel(),
                                   rtol=1e-6, atol=1e-8)


def test_pole_placement_identified_model_eigenvalues_are_07_08():
    gains = pole_placement_gains(P.a1, P.b1, P.b2, (0.7, 0.8), T)
    np.testing.assert_allclose(closed_loop_eigenvalues(P.a1, P.b1, P.b2, gains).real,
                               [0.7, 0.8], atol=1e-12)
    A, B = linear_model(P.a1, P.b1, P.b2)
    np.testing.assert_allclose(gains, control.place(A, B, [0.7, 0.8]).ravel(), rtol=1e-9)


# -- LQG: Appendix 4 -----------------------------------------------------------------
def test_controllable_form_transform_of_appendix_4():
    for a1, b1, b2 in random_models(50, seed=5):
        h1, h2, h3, h4 = controllable_form_transform(a1, b1, b2, T)
        H = np.array([[h1, h2], [h3, h4]])
        A, B = linear_model(a1, b1, b2)
        np.testing.assert_allclose(H @ A @ np.linalg.inv(H),
                                   [[0.0, 1.0], [-a1, 1.0 + a1]], atol=1e-8 * np.abs(H).max())
        np.testing.assert_allclose((H @ B).ravel(), [0.0, 1.0], atol=1e-9)


def test_lqr_analytic_matches_solve_discrete_are_on_random_parameter_sets():
    rng = np.random.default_rng(6)
    worst = 0.0
    count = 0
    for a1, b1, b2 in random_models(1000, seed=7):
        q1, q2, r = rng.uniform(0.01, 10.0), rng.uniform(0.01, 10.0), rng.uniform(0.01, 5.0)
        A, B = linear_model(a1, b1, b2)
        X = scipy.linalg.solve_discrete_are(A, B, np.diag([q1, q2]), r)
        K = np.linalg.solve(r + B.T @ X @ B, B.T @ X @ A).ravel()
        gains = np.array(lqr_gains_analytic(a1, b1, b2, T, q1, q2, r))
        X_analytic = np.array(riccati_analytic(a1, b1, b2, T, q1, q2, r))
        worst = max(worst, np.max(np.abs(gains - K) / np.maximum(1.0, np.abs(K))))
        np.testing.assert_allclose(X_analytic, X, rtol=1e-6, atol=1e-8 * np.abs(X).max())
        count += 1
    assert count == 1000
    assert worst < 1e-7, worst
    print(f"\nLQG analytic vs scipy: {count} random sets, worst relative gain error {worst:.2e}")


def test_lqr_identified_model_against_dlqr_and_thesis_weights():
    gains = lqr_gains_analytic(P.a1, P.b1, P.b2, T, 4.0, 1.0, 0.15)
    A, B = linear_model(P.a1, P.b1, P.b2)
    K, _, eig = control.dlqr(A, B, np.diag([4.0, 1.0]), 0.15)
    np.testing.assert_allclose(gains, np.ravel(K), rtol=1e-9)
    np.testing.assert_allclose(np.sort_complex(closed_loop_eigenvalues(P.a1, P.b1, P.b2, gains)),
                               np.sort_complex(eig), atol=1e-9)
    assert gains == pytest.approx((4.8173, 6.3696), abs=1e-4)
    print(f"\nLQG gains {gains}, closed-loop eigenvalues {np.sort_complex(eig)}")


def test_appendix_4_as_printed_aux1_sign_gives_wrong_gains():
    """aux1 = (h1 h4 + h1 h2)^2 as printed gives K = (55.5, 39.3), not dlqr's (4.82, 6.37)."""
    h1, h2, _, h4 = controllable_form_transform(P.a1, P.b1, P.b2, T)
    printed_aux1 = (h1 * h4 + h1 * h2) ** 2
    corrected_aux1 = (h1 * h4 - h1 * h2) ** 2
    assert corrected_aux1 == pytest.approx(np.linalg.det(
        np.array([[h1, h2], [h1, h4]])) ** 2, rel=1e-12)
    # Q_c is proportional to 1 / aux1, so the misprint equals weighting Q (and so the
    # ratio Q / R) up by corrected / printed = 441.
    scale = corrected_aux1 / printed_aux1
    assert scale == pytest.approx(441.0, rel=1e-3)
    printed_gains = lqr_gains_analytic(P.a1, P.b1, P.b2, T, 4.0 * scale, 1.0 * scale, 0.15)
    assert printed_gains == pytest.approx((55.466, 39.329), abs=1e-3)
    assert lqr_gains_analytic(P.a1, P.b1, P.b2, T) == pytest.approx((4.8173, 6.3696), abs=1e-4)


def test_lqg_heading_nominal_against_dlqr():
    H = HEADING_NOMINAL
    A, B = linear_model(H.a1, H.b1, H.b2)
    K, _, _ = control.dlqr(A, B, np.diag([4.0, 1.0]), 0.15)
    np.testing.assert_allclose(lqr_gains_analytic(H.a1, H.b1, H.b2), np.ravel(K), rtol=1e-8)


# -- sliding mode --------------------------------------------------------------------
def sliding_mode_jacobian(law, params):
    """Jacobian at the origin of the closed-loop error map x(N) -> x(N+1) (regulator, x_d = 0)."""

    def closed_loop(x):
        d, w = x
        u = law.control(d, w, params.b1, params.a1, params.a2, params.b2, params.c,
                        0.0, 0.0, 0.0, 0.0)
        forcing = u + params.c
        return np.array(oracle_reduced_step(d, w, forcing, b1=params.b1, a1=params.a1,
                                            a2=params.a2, b2=params.b2))

    step = 1e-6
    return np.column_stack([(closed_loop(np.eye(2)[i] * step) - closed_loop(-np.eye(2)[i] * step))
                            / (2 * step) for i in range(2)])


def test_sliding_mode_boundary_layer_pole_is_07():
    assert boundary_layer_pole(0.9, 0.1, 0.5) == pytest.approx(0.7)


def test_sliding_mode_closed_loop_eigenvalues_exact_form():
    """include_b1: the s pole is mu - eta/Phi = .7 exactly; the surface pole is
    1 - lambda T - lambda b1 (1 - lambda T - a1) / (b2 + lambda b1) (= .8 when b1 = 0)."""
    law = SlidingModeLaw(include_b1=True, limit=1e9)
    eig = np.sort(np.linalg.eigvals(sliding_mode_jacobian(law, P)).real)
    lam = 1.0
    surface = 1 - lam * T - lam * P.b1 * (1 - lam * T - P.a1) / (P.b2 + lam * P.b1)
    np.testing.assert_allclose(eig, sorted([0.7, surface]), atol=1e-7)
    assert surface == pytest.approx(0.80909, abs=1e-5)


def test_sliding_mode_thesis_form_eigenvalues_near_design_and_exact_without_b1():
    law = SlidingModeLaw(limit=1e9)
    eig = np.sort_complex(np.linalg.eigvals(sliding_mode_jacobian(law, P)))
    print(f"\nSM (b1 neglected, eq. 3.2.24) eigenvalues on the identified model: {eig}")
    assert np.max(np.abs(eig)) < 0.85
    np.testing.assert_allclose(np.sort(np.abs(eig)), [0.7, 0.8], atol=0.05)
    no_b1 = type(P)(b1=0.0, a1=P.a1, a2=P.a2, b2=P.b2, c=P.c)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(sliding_mode_jacobian(law, no_b1)).real),
                               [0.7, 0.8], atol=1e-6)


def test_sliding_variable_contracts_by_07_inside_and_by_eta_outside_the_layer():
    """s(N+1) = (mu - eta/Phi) s(N) for |s| < Phi; s(N+1) = mu s - eta sgn(s) outside (3.2.18)."""
    law = SlidingModeLaw(include_b1=True, limit=1e9)
    for s0, expected in ((0.3, 0.7 * 0.3), (-0.2, 0.7 * -0.2), (2.0, 0.9 * 2.0 - 0.1)):
        d, w = 0.0, s0  # s = lambda d + w with lambda = 1
        u = law.control(d, w, P.b1, P.a1, P.a2, P.b2, P.c, 0.0, 0.0, 0.0, 0.0)
        forcing = u + P.c
        d1, w1 = oracle_reduced_step(d, w, forcing, b1=P.b1, a1=P.a1, a2=P.a2, b2=P.b2)
        assert d1 + w1 == pytest.approx(expected, abs=1e-12)


# -- robust --------------------------------------------------------------------------
def test_robust_gains_for_both_channels():
    assert robust_gains(DEPTH_IDENTIFIED) == pytest.approx((3.5714, 7.1429), abs=1e-4)
    assert robust_gains(HEADING_NOMINAL) == pytest.approx((0.030488, 0.080285), abs=1e-5)


@pytest.mark.parametrize("nominal", [DEPTH_IDENTIFIED, HEADING_NOMINAL], ids=["depth", "heading"])
def test_robust_law_stable_across_the_uncertainty_box(nominal):
    """b2 and b1 each within +-50 % of nominal, a1 in [0.7, 0.98]: every eigenvalue inside."""
    kp, kd = robust_gains(nominal)
    nominal_eig = np.linalg.eigvals(robust_closed_loop_matrix(nominal.a1, nominal.b1,
                                                              nominal.b2, kp, kd))
    worst = 0.0
    for b2_scale in np.linspace(0.5, 1.5, 21):
        for b1_scale in np.linspace(0.5, 1.5, 5):
            for a1 in np.linspace(0.7, 0.98, 15):
                matrix = robust_closed_loop_matrix(a1, nominal.b1 * b1_scale,
                                                   nominal.b2 * b2_scale, kp, kd)
                worst = max(worst, np.max(np.abs(np.linalg.eigvals(matrix))))
    print(f"\nrobust {nominal}: kp {kp:.5g}, kd {kd:.5g}, nominal eigenvalues "
          f"{np.sort(nominal_eig.real)}, worst spectral radius {worst:.4f}")
    assert worst < 0.99
    assert np.max(np.abs(nominal_eig)) < 0.93


def test_robust_closed_loop_matrix_matches_the_law_object():
    law = RobustLaw.for_channel("depth")
    matrix = np.array(robust_closed_loop_matrix(P.a1, P.b1, P.b2, law.kp, law.kd))
    d, w = 0.5, 0.0
    law.observe(d)  # first sample: rate 0, previous = d
    state = np.array([d, w, d])
    for _ in range(30):
        u = law.control(d, 0.0, 0.0)
        assert abs(u) < 5.0  # the linear range, so the matrix applies
        d, w = oracle_reduced_step(d, w, u, b1=P.b1, a1=P.a1, a2=0.0, b2=P.b2)  # linear: 3.2.4
        law.observe(d)
        state = matrix @ state
        assert state[0] == pytest.approx(d, abs=1e-12)


def test_laws_validate_their_parameters():
    with pytest.raises(ValueError, match="pole_1 = nan"):
        PolePlacementLaw((math.nan, 0.8))
    with pytest.raises(ValueError, match="pole_2 = 1.0"):
        PolePlacementLaw((0.7, 1.0))
    with pytest.raises(ValueError, match="thrust_limit = -5"):
        PolePlacementLaw(limit=-5.0)
    with pytest.raises(ValueError, match="r = 0.0"):
        LQGLaw(r=0.0)
    with pytest.raises(ValueError, match="mu = 1.0"):
        SlidingModeLaw(mu=1.0)
    with pytest.raises(ValueError, match="phi = 0.0"):
        SlidingModeLaw(phi=0.0)
    with pytest.raises(ValueError, match="boundary-layer pole"):
        SlidingModeLaw(mu=0.9, eta=1.0, phi=0.5)
    with pytest.raises(ValueError, match="channel = 'roll'"):
        RobustLaw.for_channel("roll")
