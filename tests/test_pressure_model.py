"""Fast contact-pressure model: against stored FE cases, physics trends, CasADi parity, derivatives.

Tolerances:
* stored FE cases (held-out runs never used in the fit, shipped in data/pressure/): 3 % on peak
  and mean pressure, half-width and indentation — the issue's acceptance value — in every region
  (measured: at most 1.9 %, benchmarks/bench_pressure.py);
* CasADi vs numpy: same formulas in float64, 1e-10 relative (conventions.TOL_CASADI_NUMPY);
* derivatives vs central finite differences (step 1e-3 N on forces of ~100 N, truncation error
  ~(h/N)² ≈ 1e-10 times a curvature of order one): 1e-6 relative;
* monotonicity is strict (the model is a smooth fit; a sign change would be a fit artefact).
"""

import csv
import math
from importlib import resources

import casadi as ca
import numpy as np
import pytest

from transfer_planner.errors import InputError
from transfer_planner.pressure.band import ContactParamsBand, pressure_band, region_band
from transfer_planner.pressure.hertz import PressureRegion, line_contact_pressure
from transfer_planner.pressure.model import (
    ContactParams,
    PressureStatus,
    casadi_function,
    contact_pressure,
)

BACK = ContactParams(pad_radius_m=0.06, cover_thickness_m=0.01, cover_modulus_Pa=600e3, tissue_modulus_Pa=38e3, tissue_thickness_m=0.027)
L = 0.33


def _stored_cases():
    path = resources.files("transfer_planner").joinpath("data/pressure/fe_heldout_cases.csv")
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_against_stored_fe_cases():
    rows = _stored_cases()
    assert len(rows) >= 200
    worst = {"peak": 0.0, "mean": 0.0, "half_width": 0.0, "indentation": 0.0}
    n_thin_soft = n_beyond = 0
    for r in rows:
        R, E, h = float(r["pad_radius_m"]), float(r["tissue_modulus_Pa"]), float(r["tissue_thickness_m"])
        tc, Ec = float(r["cover_thickness_m"]), float(r["cover_modulus_Pa"])
        p = ContactParams(pad_radius_m=R, cover_thickness_m=tc, cover_modulus_Pa=Ec, tissue_modulus_Pa=E, tissue_thickness_m=h)
        q = float(r["force_per_length_N_per_m"])
        cp = contact_pressure(q * L, L, p)
        if cp.status == PressureStatus.UNSTABLE:
            # the model's instability onset is fitted one-sided (at or below the FE's last stable
            # load of the training runs), so it may stop short of a held-out run's last steps
            n_beyond += 1
            assert q * L >= cp.limit_force_N
            continue
        assert cp.status in (PressureStatus.OK, PressureStatus.COVER_OVERSTRAINED)
        n_thin_soft += float(r["H"]) < 0.25 and float(r["Lambda"]) > 0.1
        b_fe = float(r["half_width_m"])
        for key, got, want in (("peak", cp.peak_Pa, float(r["peak_Pa"])), ("mean", cp.mean_Pa, q / (2 * b_fe)),
                               ("half_width", cp.half_width_m, b_fe), ("indentation", cp.indentation_m, float(r["indent_over_R"]) * R)):
            worst[key] = max(worst[key], abs(got / want - 1.0))
    assert n_thin_soft >= 50  # the thin / soft-cover corner is covered by held-out runs
    assert n_beyond <= 0.05 * len(rows)
    assert max(worst.values()) <= 0.03, worst


def test_unstable_limit_state_thin_tissue_soft_cover():
    # thin tissue (h/R 0.17) under a soft cover (Lambda 0.6): the FE leaves its smooth branch at
    # Q ~ 0.41 (held-out run), before wrap-around or bottoming-out; the model reports UNSTABLE there
    R, E = 0.06, 30e3
    p = ContactParams(pad_radius_m=R, cover_thickness_m=0.006, cover_modulus_Pa=E * 0.006 / (0.6 * R), tissue_modulus_Pa=E, tissue_thickness_m=0.17 * R)
    Q = np.array([0.2, 0.38, 0.6])
    cp = contact_pressure(Q * E * R * L, L, p)
    assert cp.limit_state == PressureStatus.UNSTABLE
    assert 0.3 <= cp.limit_force_N / (E * R * L) <= 0.413 * 1.03
    assert all(st in (PressureStatus.OK, PressureStatus.COVER_OVERSTRAINED) for st in cp.status[:2])
    assert cp.status[2] == PressureStatus.UNSTABLE
    assert np.isnan(cp.peak_Pa[2]) and np.isfinite(cp.peak_Pa[:2]).all()


def test_more_force_more_pressure_and_softer_tissue_wider():
    cp = contact_pressure(np.linspace(20.0, 900.0, 60), L, BACK)
    ok = cp.status == PressureStatus.OK
    assert ok.sum() > 30
    assert np.all(np.diff(cp.peak_Pa[ok]) > 0)
    assert np.all(np.diff(cp.half_width_m[ok]) > 0)
    assert np.all(np.diff(cp.indentation_m[ok]) > 0)
    widths = [float(contact_pressure(300.0, L, ContactParams(**{**_kw(BACK), "tissue_modulus_Pa": E})).half_width_m) for E in (60e3, 40e3, 25e3, 15e3)]
    assert np.all(np.diff(widths) > 0)
    peaks = [float(contact_pressure(300.0, L, ContactParams(**{**_kw(BACK), "tissue_modulus_Pa": E})).peak_Pa) for E in (60e3, 40e3, 25e3, 15e3)]
    assert np.all(np.diff(peaks) < 0)


def _kw(p):
    return dict(pad_radius_m=p.pad_radius_m, cover_thickness_m=p.cover_thickness_m, cover_modulus_Pa=p.cover_modulus_Pa,
                tissue_modulus_Pa=p.tissue_modulus_Pa, tissue_thickness_m=p.tissue_thickness_m)


def test_thick_layer_small_load_tends_to_hertz():
    # thick tissue, no cover, small load: the fitted correction must vanish (Hertz, nu = 0.49)
    p = ContactParams(pad_radius_m=0.03, cover_thickness_m=0.0, cover_modulus_Pa=1e6, tissue_modulus_Pa=100e3, tissue_thickness_m=0.118)
    N = 0.02 * 100e3 * 0.03 * L  # Q = 0.02
    cp = contact_pressure(N, L, p)
    hz = line_contact_pressure(N, L, PressureRegion(cover_radius_m=0.03, effective_modulus_Pa=100e3 / (1 - 0.49**2)))
    assert float(cp.peak_Pa) == pytest.approx(float(hz.peak_Pa), rel=0.03)


def test_casadi_matches_numpy_and_derivatives():
    f = casadi_function(L, BACK)
    N = np.array([50.0, 200.0, 450.0, 700.0])
    ref = contact_pressure(N, L, BACK)
    for k, n in enumerate(N):
        out = f(n)
        for got, want in zip(out, (ref.peak_Pa, ref.mean_Pa, ref.half_width_m, ref.indentation_m)):
            assert float(got) == pytest.approx(float(want[k]), rel=1e-10)
    n = ca.SX.sym("N")
    peak = f(n)[0]
    g = ca.Function("g", [n], [ca.jacobian(peak, n), ca.hessian(peak, n)[0]])
    h = 1e-3
    for n0 in (80.0, 300.0, 600.0):
        d1, d2 = (float(v) for v in g(n0))
        fd1 = (float(contact_pressure(n0 + h, L, BACK).peak_Pa) - float(contact_pressure(n0 - h, L, BACK).peak_Pa)) / (2 * h)
        fd2 = (float(g(n0 + h)[0]) - float(g(n0 - h)[0])) / (2 * h)
        assert d1 == pytest.approx(fd1, rel=1e-6)
        assert d2 == pytest.approx(fd2, rel=1e-5)


def test_well_defined_at_zero_and_beyond_limits():
    f = casadi_function(L, BACK)
    n = ca.SX.sym("N")
    peak = f(n)[0]
    hess = ca.Function("h", [n], [ca.hessian(peak, n)[0]])
    for n0 in (0.0, -5.0, 1e-6):
        assert np.isfinite(float(f(n0)[0])) and np.isfinite(float(hess(n0)))
    cp = contact_pressure(np.array([0.0, -1.0]), L, BACK)
    assert np.all(cp.peak_Pa == 0.0) and np.all(cp.status == PressureStatus.NO_CONTACT)
    big = 3.0 * cp.limit_force_N
    beyond = contact_pressure(big, L, BACK)
    assert math.isnan(beyond.peak_Pa) and beyond.status in (PressureStatus.WRAP_AROUND, PressureStatus.BOTTOMED_OUT, PressureStatus.OUTSIDE_FIT)
    assert beyond.status == BACK_LIMIT_STATE()


def BACK_LIMIT_STATE():
    return contact_pressure(1.0, L, BACK).limit_state


def test_band_contains_nominal_and_region_parameters():
    band = region_band("back", 22.9, "male", 1.75)
    assert band.nominal.name == "back"
    res = pressure_band(np.array([200.0, 400.0]), L, band)
    assert np.all(res.peak_low_Pa <= res.nominal.peak_Pa) and np.all(res.nominal.peak_Pa <= res.peak_high_Pa)
    assert np.all(res.peak_high_Pa > 1.2 * res.peak_low_Pa)  # the parameter uncertainty is not negligible
    s = res.summary(0)
    assert s["peak_mmHg"]["nominal"] == pytest.approx(s["peak_kPa"]["nominal"] * 1e3 / 133.322387415, rel=1e-9)
    assert s["context"]["capillary_closing_mmHg"] == 32.0
    # corners past a limit state leave the band incomplete but never exclude the nominal
    soft = pressure_band(500.0, L, region_band("back", 22.9, "male", 1.75))
    assert not soft.complete and soft.peak_low_Pa <= soft.nominal.peak_Pa <= soft.peak_high_Pa
    # a band with only the nominal gives the nominal
    only = pressure_band(300.0, L, ContactParamsBand(band.nominal, ()))
    assert only.peak_low_Pa == pytest.approx(only.nominal.peak_Pa) == pytest.approx(only.peak_high_Pa)


def test_plot_pressure_profile(tmp_path):
    from transfer_planner.pressure.plotting import _mean_over_peak, plot_pressure_profile, profile_exponent

    # the profile family reproduces the classic shapes: Hertz (pi/4), Winkler (2/3), thin layer (8/15)
    assert profile_exponent(math.pi / 4) == pytest.approx(0.5, rel=1e-8)
    assert profile_exponent(2 / 3) == pytest.approx(1.0, rel=1e-8)
    assert _mean_over_peak(2.0) == pytest.approx(8 / 15, rel=1e-12)
    band = region_band("thigh", 25.0, "female", 1.62)
    res = pressure_band(250.0, 0.3, band)
    fig = plot_pressure_profile(res, band, title="thigh")
    assert len(fig.axes) >= 2
    fig.savefig(tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_hertz_comparison_of_the_same_contact():
    from transfer_planner.pressure.band import hertz_region

    reg = hertz_region(BACK)
    # 1/E* = (1 - 0.49²)/38 kPa + 1/600 kPa (foam-like cover, nu 0)
    assert reg.effective_modulus_Pa == pytest.approx(1.0 / ((1 - 0.49**2) / 38e3 + 1 / 600e3), rel=1e-12)
    assert reg.cover_radius_m == BACK.pad_radius_m


def test_bad_input():
    with pytest.raises(InputError, match="tissue_thickness_m"):
        ContactParams(pad_radius_m=0.06, cover_thickness_m=0.01, cover_modulus_Pa=1e5, tissue_modulus_Pa=3e4, tissue_thickness_m=-1.0)
    with pytest.raises(InputError, match="contact_length_m"):
        contact_pressure(100.0, 0.0, BACK)
