"""Shared helpers: angle wrapping and the reduced-order model."""

import math

import numpy as np
from hypothesis import given, strategies as st

from seasquirt.metrics import wrap_deg_array
from seasquirt_fmus.common.angles import wrap_deg, wrap_rad
from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step


@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_wrap_deg_interval_and_equivalence(angle):
    wrapped = wrap_deg(angle)
    assert -180.0 < wrapped <= 180.0
    assert math.isclose(math.remainder(wrapped - angle, 360.0), 0.0, abs_tol=1e-6)
    assert wrap_deg_array(np.array([angle]))[0] == wrapped


def test_wrap_edges():
    assert wrap_deg(180.0) == 180.0
    assert wrap_deg(-180.0) == 180.0
    assert wrap_deg(-170.0 - 170.0) == 20.0  # 170 -> -170 is +20 deg (clockwise)
    assert wrap_rad(-math.pi) == math.pi


def test_reduced_model_steady_state_matches_closed_form():
    # At rest with thrust exactly cancelling c, the vehicle stays put.
    p = DEPTH_IDENTIFIED
    d, w = reduced_step(5.0, 0.0, -p.c, p, 0.2)
    assert (d, w) == (5.0, 0.0)
    # Constant thrust: terminal rate solves w = a1 w + a2 w|w| + b2 (u + c).
    u = 5.0
    w = 0.0
    for _ in range(2000):
        _, w = reduced_step(0.0, w, u, p, 0.2)
    f = p.b2 * (u + p.c)
    # (1 - a1) w + |a2| w^2 = f  ->  positive root
    expected = (-(1 - p.a1) + math.sqrt((1 - p.a1) ** 2 + 4 * -p.a2 * f)) / (2 * -p.a2)
    assert math.isclose(w, expected, rel_tol=1e-9)
