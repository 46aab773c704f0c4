"""Hertz line contact: closed-form identities and an independent numerical check.

Tolerances: the formulas are closed form, so identities hold to float64 round-off (rtol 1e-12).
The numerical check integrates the elliptical Hertz pressure profile p(x) = p0 sqrt(1 - x²/b²)
over the strip; the integral must give back the load N (rtol 1e-6, quadrature error).
"""

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad

from transfer_planner.conventions import MMHG_PER_PA
from transfer_planner.errors import InputError
from transfer_planner.human.pressure import DEFAULT_BACK, PressureRegion, line_contact_pressure


def test_hand_computed_example():
    # N = 400 N, L = 0.33 m, R = 0.06 m, E* = 50 kPa:
    # b = sqrt(4·400·0.06 / (pi·0.33·50e3)) = sqrt(96 / 51836.3) = 0.0430347 m
    # p0 = 2·400 / (pi·0.0430347·0.33) = 17.9311 kPa; mean = 400 / (2·0.0430347·0.33) = 14.0831 kPa
    p = line_contact_pressure(400.0, 0.33, PressureRegion(cover_radius_m=0.06, effective_modulus_Pa=50e3))
    assert float(p.half_width_m) == pytest.approx(0.0430347, rel=1e-6)
    assert float(p.peak_kPa) == pytest.approx(17.9311, rel=1e-5)
    assert float(p.mean_kPa) == pytest.approx(14.0831, rel=1e-5)
    assert float(p.peak_mmHg) == pytest.approx(17931.1 / 133.322, rel=1e-5)


def test_textbook_formulas():
    N, L, R, E = 400.0, 0.33, 0.06, 50e3
    p = line_contact_pressure(N, L, PressureRegion(cover_radius_m=R, effective_modulus_Pa=E))
    b = math.sqrt(4 * N * R / (math.pi * L * E))
    assert p.half_width_m == pytest.approx(b, rel=1e-12)
    assert p.peak_Pa == pytest.approx(2 * N / (math.pi * b * L), rel=1e-12)
    assert p.mean_Pa == pytest.approx(N / (2 * b * L), rel=1e-12)
    assert p.peak_kPa == pytest.approx(p.peak_Pa / 1e3)
    assert p.peak_mmHg == pytest.approx(p.peak_Pa / 133.322387415, rel=1e-12)
    assert MMHG_PER_PA * 133.322387415 == pytest.approx(1.0)


def test_pressure_profile_integrates_to_load():
    N, L = 350.0, 0.3
    p = line_contact_pressure(N, L, DEFAULT_BACK)
    b, p0 = float(p.half_width_m), float(p.peak_Pa)
    force_per_length, _ = quad(lambda x: p0 * math.sqrt(max(0.0, 1 - (x / b) ** 2)), -b, b)
    assert force_per_length * L == pytest.approx(N, rel=1e-6)


def test_scaling_laws_and_lost_contact():
    N = np.array([100.0, 400.0, 0.0, -5.0])
    p = line_contact_pressure(N, 0.3, DEFAULT_BACK)
    # p0 ∝ sqrt(N), b ∝ sqrt(N): quadrupling the load doubles both.
    assert p.peak_Pa[1] / p.peak_Pa[0] == pytest.approx(2.0, rel=1e-12)
    assert p.half_width_m[1] / p.half_width_m[0] == pytest.approx(2.0, rel=1e-12)
    assert np.all(p.peak_Pa[2:] == 0.0) and np.all(p.half_width_m[2:] == 0.0)


def test_casadi_matches_numpy():
    n = ca.SX.sym("N")
    p = line_contact_pressure(n, 0.3, DEFAULT_BACK)
    f = ca.Function("p", [n], [p.peak_Pa, p.half_width_m])
    ref = line_contact_pressure(321.0, 0.3, DEFAULT_BACK)
    peak, width = f(321.0)
    assert float(peak) == pytest.approx(float(ref.peak_Pa), rel=1e-12)
    assert float(width) == pytest.approx(float(ref.half_width_m), rel=1e-12)


def test_region_validation():
    with pytest.raises(InputError, match="cover_radius_m"):
        PressureRegion(cover_radius_m=-0.1, effective_modulus_Pa=1e4)
