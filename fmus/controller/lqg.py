"""Adaptive LQG, Section 3.2.2 and Appendix 4: the steady-state Riccati equation in closed form.

The gain K minimizing J = sum(x' Q x + R u^2) (eq. 3.2.7) is recomputed from
the estimates at every sample with the analytic solution of the discrete
algebraic Riccati equation (3.2.9) that Appendix 4 derives in controllable
form. "LQG" because the state fed back is the Kalman filter's estimate; the
gain itself is the LQR gain.

Appendix 4 as transcribed has one error: the auxiliary variable
``aux1 = (h1 h4 + h1 h2)^2`` must be ``(h1 h4 - h1 h2)^2 = det(H)^2``
(H^-1 = adj(H) / det H and h3 = h1). With that single correction the closed
form agrees with scipy.linalg.solve_discrete_are to about 1e-10 relative on
thousands of random parameter sets (tests/unit/test_controller_lqg.py).
Everything else in the appendix, including the choice of roots, is right.
"""

import math

from .law_common import design_is_usable, saturate, state_feedback, validate_limit

__all__ = ["controllable_form_transform", "controllable_form_weights",
           "riccati_controllable_form", "lqr_gains_analytic", "riccati_analytic",
           "LQGLaw"]


def controllable_form_transform(a1: float, b1: float, b2: float, sample_time: float) -> tuple:
    """H = [[h1, h2], [h3, h4]] with H A H^-1 = A_c, H B = B_c (Appendix 4).

    Notes
    -----
    .. math::

        A_c = \\begin{bmatrix} 0 & 1 \\\\ -a_1 & 1 + a_1 \\end{bmatrix},\\quad
        B_c = \\begin{bmatrix} 0 \\\\ 1 \\end{bmatrix},\\quad
        h_1 = h_3 = \\frac{1}{b_1 + T b_2 - a_1 b_1},\\quad
        h_2 = -\\frac{h_1 b_1}{b_2},\\quad h_4 = \\frac{1 - h_1 b_1}{b_2}

    References
    ----------
    Clauberg (1991), Appendix 4.
    """
    h1 = 1.0 / (b1 + sample_time * b2 - b1 * a1)
    h2 = -h1 * b1 / b2
    h4 = (1.0 - h1 * b1) / b2
    return h1, h2, h1, h4


def controllable_form_weights(h1, h2, h4, q1, q2) -> tuple:
    """Q_c = H^-T diag(q1, q2) H^-1 as (q_c1, q_c2, q_c) (Appendix 4, corrected).

    Notes
    -----
    With :math:`h_3 = h_1`, :math:`\\det H = h_1 h_4 - h_1 h_2` and

    .. math::

        \\mathrm{aux}_1 = (h_1 h_4 - h_1 h_2)^2, \\quad \\mathrm{aux}_2 = h_1^2 q_2

        q_{c1} = \\frac{\\mathrm{aux}_2 + h_4^2 q_1}{\\mathrm{aux}_1}, \\quad
        q_{c2} = \\frac{\\mathrm{aux}_2 + h_2^2 q_1}{\\mathrm{aux}_1}, \\quad
        q_c = -\\frac{\\mathrm{aux}_2 + h_2 h_4 q_1}{\\mathrm{aux}_1}

    The thesis prints :math:`\\mathrm{aux}_1 = (h_1 h_4 + h_1 h_2)^2`, which is
    not :math:`\\det(H)^2` and makes K wrong (55.5, 39.3 instead of 4.82, 6.37
    for the identified depth model).
    """
    aux1 = (h1 * h4 - h1 * h2) ** 2
    aux2 = h1 * h1 * q2
    qc1 = (aux2 + h4 * h4 * q1) / aux1
    qc2 = (aux2 + h2 * h2 * q1) / aux1
    qc = -(aux2 + h2 * h4 * q1) / aux1
    return qc1, qc2, qc


def riccati_controllable_form(a1, qc1, qc2, qc, r) -> tuple:
    """Stabilizing solution X_c = [[x1, x], [x, x2]] of the DARE for (A_c, B_c, Q_c, r).

    Notes
    -----
    Appendix 4's closed form, with :math:`a = 1 + a_1`:

    .. math::

        t_0 = a r,\\; t_1 = q_{c1} + q_{c2},\\; t_2 = t_1/2 + t_0 (a - 2),\\;
        t_3 = q_c^2 - a t_0 (2 q_c + t_1)

        t_4 = q_c^2 - 2 t_0 (t_1 + a q_c) + t_3,\\;
        t_5 = \\sqrt{t_1^2/4 - t_3},\\;
        t_6 = \\frac{t_1 t_2 - t_4}{2 t_5} + t_2

        x_2 = \\frac{t_6 + \\sqrt{4 r (t_1/2 + t_5) + t_6^2}}{2},\\quad
        x = \\frac{-a_1 t_0 x_2 + q_c (r + x_2)}{t_0 + x_2},\\quad
        x_1 = q_{c1} + \\frac{r a_1^2 x_2}{r + x_2}

    Returns (x1, x, x2); NaN when a square root has a negative argument
    (not met for positive semidefinite Q and r > 0 in the tests).

    References
    ----------
    Clauberg (1991), eq. 3.2.9, Appendix 4.
    """
    a = 1.0 + a1
    t0 = a * r
    t1 = qc1 + qc2
    t2 = t1 / 2.0 + t0 * (a - 2.0)
    t3 = qc * qc - a * t0 * (2.0 * qc + t1)
    t4 = qc * qc - 2.0 * t0 * (t1 + a * qc) + t3
    radicand5 = t1 * t1 / 4.0 - t3
    if not radicand5 > 0.0:
        return math.nan, math.nan, math.nan
    t5 = math.sqrt(radicand5)
    t6 = (t1 * t2 - t4) / (2.0 * t5) + t2
    radicand = 4.0 * r * (t1 / 2.0 + t5) + t6 * t6
    if not radicand >= 0.0:
        return math.nan, math.nan, math.nan
    x2 = (t6 + math.sqrt(radicand)) / 2.0
    t7 = r + x2
    x = (-a1 * t0 * x2 + qc * t7) / (t0 + x2)
    x1 = qc1 + r * a1 * a1 * x2 / t7
    return x1, x, x2


def lqr_gains_analytic(a1, b1, b2, sample_time=0.2, q1=4.0, q2=1.0, r=0.15) -> tuple:
    """LQR gains (k1, k2) = K_c H for eq. 3.2.4, Q = diag(q1, q2), R = r.

    Parameters
    ----------
    a1, b1, b2 : float
        Parameters of eq. 3.2.4.
    sample_time : float
        T [s].
    q1, q2, r : float
        Weights of eq. 3.2.7; thesis values 4, 1, .15 (Section 3.2.2).

    Notes
    -----
    .. math::

        K = (r + B^T X B)^{-1} B^T X A = K_c H,\\quad
        k_1 = \\frac{h_1 (x_2 + x)}{r + x_2},\\quad
        k_2 = \\frac{h_4 x + x_2 (h_2 + a (h_4 - h_2))}{r + x_2}

    The system must be controllable (see
    :func:`.law_common.controllability_margin`); otherwise the result is
    inf or NaN (or ZeroDivisionError for an exact zero).

    References
    ----------
    Clauberg (1991), eqs. 3.2.7-3.2.9, Appendix 4.

    Examples
    --------
    The identified depth model with the thesis's weights Q = diag(4, 1), R = .15:

    >>> from seasquirt_fmus.controller.lqg import lqr_gains_analytic
    >>> k1, k2 = lqr_gains_analytic(a1=0.9, b1=0.002, b2=0.02)
    >>> round(k1, 3), round(k2, 3)
    (4.817, 6.37)

    The same gain as the numerical solution of the discrete Riccati equation:

    >>> import numpy as np
    >>> from scipy.linalg import solve_discrete_are
    >>> A = np.array([[1.0, 0.2], [0.0, 0.9]])
    >>> B = np.array([[0.002], [0.02]])
    >>> X = solve_discrete_are(A, B, np.diag([4.0, 1.0]), np.array([[0.15]]))
    >>> K = np.linalg.solve(0.15 + B.T @ X @ B, B.T @ X @ A)
    >>> np.allclose(K, [[k1, k2]], rtol=1e-9)
    True
    """
    h1, h2, _, h4 = controllable_form_transform(a1, b1, b2, sample_time)
    qc1, qc2, qc = controllable_form_weights(h1, h2, h4, q1, q2)
    _, x, x2 = riccati_controllable_form(a1, qc1, qc2, qc, r)
    t7 = r + x2
    a = 1.0 + a1
    k1 = h1 * (x2 + x) / t7
    k2 = (h4 * x + x2 * (h2 + a * (h4 - h2))) / t7
    return k1, k2


def riccati_analytic(a1, b1, b2, sample_time=0.2, q1=4.0, q2=1.0, r=0.15):
    """X of eq. 3.2.9 in the original coordinates, X = H^T X_c H, as nested lists."""
    h1, h2, h3, h4 = controllable_form_transform(a1, b1, b2, sample_time)
    qc1, qc2, qc = controllable_form_weights(h1, h2, h4, q1, q2)
    x1, x, x2 = riccati_controllable_form(a1, qc1, qc2, qc, r)
    # X = H^T Xc H for H = [[h1, h2], [h3, h4]].
    m11 = x1 * h1 + x * h3
    m12 = x1 * h2 + x * h4
    m21 = x * h1 + x2 * h3
    m22 = x * h2 + x2 * h4
    return [[h1 * m11 + h3 * m21, h1 * m12 + h3 * m22],
            [h2 * m11 + h4 * m21, h2 * m12 + h4 * m22]]


class LQGLaw:
    """Adaptive LQG law: the control structure of eq. 3.2.5 with the gains of eq. 3.2.8.

    Parameters
    ----------
    q1, q2 : float
        State weights on depth [1/ft^2] and rate [s^2/ft^2] (heading: per
        deg^2), defaults 4 and 1 (Section 3.2.2); >= 0, not both 0.
    r : float
        Control weight [1/lbf^2], default .15; > 0.
    sample_time, limit, min_b2, wrap, feedforward
        As for :class:`.pole_placement.PolePlacementLaw`.

    Notes
    -----
    .. math::

        u(N) = \\operatorname{sat}_{\\pm L}\\left(K_1 (\\mathrm{ref}(N) - \\hat d(N))
               - K_2 \\hat w(N) - \\hat c\\right),\\quad K = \\text{lqr\\_gains\\_analytic}

    For the identified depth model K = (4.817, 6.370) and the closed-loop
    poles are .881 +- .079j: slower than pole placement's .7/.8. With
    ``feedforward`` the same gains act on the tracking error of the
    reference model (:func:`.law_common.state_feedback`): the response then
    follows the reference model's .7/.8 and the LQG poles set how errors decay.

    References
    ----------
    Clauberg (1991), eqs. 3.2.5, 3.2.7-3.2.9, Appendix 4.
    """

    def __init__(self, q1=4.0, q2=1.0, r=0.15, sample_time=0.2, limit=5.0, min_b2=2e-3,
                 wrap=False, feedforward=False):
        for name, value in (("q1", q1), ("q2", q2)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} = {value!r} must be finite and >= 0")
        if q1 == 0.0 and q2 == 0.0:
            raise ValueError("q1 = 0.0 and q2 = 0.0: at least one state weight must be > 0")
        if not (math.isfinite(r) and r > 0.0):
            raise ValueError(f"r = {r!r} must be finite and > 0")
        if not (math.isfinite(sample_time) and sample_time > 0.0):
            raise ValueError(f"sample_time = {sample_time!r} must be finite and > 0")
        self.q1, self.q2, self.r = float(q1), float(q2), float(r)
        self.sample_time = float(sample_time)
        self.limit = validate_limit("thrust_limit", limit)
        self.min_b2 = float(min_b2)
        self.wrap = bool(wrap)
        self.feedforward = bool(feedforward)
        self.gains = (math.nan, math.nan)

    def control(self, state, rate, b1, a1, b2, c, reference, *, a2=0.0, desired=0.0,
                desired_rate=0.0, desired_rate_next=0.0):
        """Thrust u(N) [lbf] within the limit, or None when the design is degenerate.

        The keyword arguments are used only with ``feedforward``.

        Degenerate: as for pole placement, and also when the closed form
        under- or overflows (estimates many orders of magnitude off).
        """
        if not design_is_usable(a1, b1, b2, self.sample_time, self.min_b2):
            return None
        try:
            k1, k2 = lqr_gains_analytic(a1, b1, b2, self.sample_time, self.q1, self.q2, self.r)
        except (ZeroDivisionError, OverflowError):
            # Absurd but finite estimates (e.g. b2 = 1e81) under- or overflow the
            # closed form: as degenerate as b2 = 0.
            return None
        self.gains = (k1, k2)
        raw = state_feedback(k1, k2, state=state, rate=rate, c=c, reference=reference,
                             wrap=self.wrap, feedforward=self.feedforward, a1=a1, a2=a2, b2=b2,
                             desired=desired, desired_rate=desired_rate,
                             desired_rate_next=desired_rate_next)
        if not math.isfinite(raw):
            return None
        return saturate(raw, self.limit)
