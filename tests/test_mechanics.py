"""Human mechanics (``transfer_planner.human.mechanics``) against hand cases and an independent twin.

Tolerance reasoning
-------------------
* Hand cases: numbers computed on paper (arithmetic in comments), printed to ~1e-9 N, compared
  with ``atol = 1e-6`` N / N·m. Where the "other" links are made negligible their masses are
  1e-9 kg; the loads are linear in the link masses and inertias, so that perturbs the answer by
  ~1e-8 N, well inside 1e-6.
* Twin agreement (``TOL_TWIN = 1e-9``): both sides solve the same linear equations in float64
  from differently arranged eliminations (12×12 Newton–Euler / 6×6 virtual work vs the package's
  closed form). Round-off is ~cond · eps · |load|; at the conditioned states drawn here (contact
  points and hip not collinear) the measured difference is ~1e-12 of the load scale. The bound is
  ``TOL_TWIN * scale`` with ``scale = max(m g, max |load|)`` (N) for forces and the same times
  1 m for moments (body segment lengths are O(1 m)): about 1e-6 N for a 70 kg adult at rest.
* Invariants (whole-body momentum, virtual work) use the same bound: they are sums of O(10)
  products of loads and O(1 m) lever arms.
* CasADi vs numpy: ``TOL_CASADI_NUMPY`` relative to the same scale (same formulation, only the
  operation order of the expression graph differs).
* Jacobians vs central finite differences with step 1e-6: truncation O(h²)·|f'''| ~ 1e-10 and
  round-off eps·|f|/h ~ 1e-7 relative, so ``TOL_FD_RTOL`` (1e-6) relative to the largest entry
  of each output row.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import twin_mechanics as twin  # noqa: E402

from transfer_planner.conventions import G, TOL_CASADI_NUMPY, TOL_FD_RTOL, TOL_TWIN  # noqa: E402
from transfer_planner.human import mechanics as mech  # noqa: E402
from transfer_planner.human.model import HumanModel  # noqa: E402
from transfer_planner.human.posture import posture_to_q  # noqa: E402

ATOL_HAND = 1e-6
NAMES = mech.LOAD_NAMES
IDX = {n: i for i, n in enumerate(NAMES)}
FORCE = np.array([n[0] != "M" for n in NAMES])  # first 10 are forces, last 3 moments


@pytest.fixture(scope="module")
def model(hand_model) -> HumanModel:
    """70 kg adult, by hand (``conftest.hand_model``)."""
    return hand_model


@pytest.fixture(scope="module")
def upper_body_only(model) -> HumanModel:
    """Same geometry, but only the upper body has (appreciable) mass and inertia."""
    tiny = dict(mass_kg=1e-9, inertia_kgm2=1e-9)
    return replace(model, thigh=replace(model.thigh, **tiny), shank=replace(model.shank, **tiny),
                   head=replace(model.head, **tiny))


Z6 = np.zeros(6)


def arr(L) -> np.ndarray:
    return np.asarray(L.as_array(), dtype=float)


def scale_of(model, loads13) -> np.ndarray:
    """Per-output absolute tolerance: TOL_TWIN × (weight or load scale) [× 1 m for moments]."""
    s = max(model.total_mass_kg * G, float(np.max(np.abs(loads13))))
    length_m = 1.0  # lever-arm scale for the moment entries
    return TOL_TWIN * s * np.where(FORCE, 1.0, length_m)


def assert_close(actual, desired, atol, err_msg="") -> None:
    """Elementwise ``|actual - desired| <= atol`` with a per-column (per-output) ``atol`` array."""
    actual, desired = np.asarray(actual, dtype=float), np.asarray(desired, dtype=float)
    err = np.abs(actual - desired)
    bad = ~(err <= atol)
    if np.any(bad):
        worst = np.unravel_index(np.argmax(np.where(bad, err / np.broadcast_to(atol, err.shape), 0)), err.shape)
        raise AssertionError(f"{err_msg} {bad.sum()} entries off; worst at {worst}: "
                             f"{actual[worst]!r} vs {desired[worst]!r} (tol {np.broadcast_to(atol, err.shape)[worst]:.3g})")


def random_states(rng, n, *, dynamic: bool):
    """Seeded well-conditioned states: posture in (roughly) anatomical ranges, random hip position."""
    post = rng.uniform([-0.17, -0.5, 0.0, -1.0], [1.7, 2.0, 2.3, 0.8], size=(n, 4))
    xz = rng.uniform(-1.0, 1.0, size=(n, 2))
    q = posture_to_q(*post.T, *xz.T)
    qd = rng.normal(0.0, 1.5, size=(n, 6)) if dynamic else np.zeros((n, 6))
    qdd = rng.normal(0.0, 5.0, size=(n, 6)) if dynamic else np.zeros((n, 6))
    d_b = rng.uniform(0.10, 0.55, size=n)
    d_t = rng.uniform(0.05, 0.40, size=n)
    M_h = rng.uniform(-120.0, 120.0, size=n)
    return q, qd, qdd, d_b, d_t, M_h


def well_conditioned(model, q, d_b, d_t, min_sin=0.1):
    """Mask: hip and the two contact points are not (nearly) collinear (the system is regular)."""
    ok = []
    for i in range(q.shape[0]):
        k = twin.Kin(model, q[i], Z6, Z6, d_b[i], d_t[i])
        rb, rt = k.p["pb"] - k.p["hip"], k.p["pt"] - k.p["hip"]
        ok.append(abs(twin.cross(rb, rt)) > min_sin * np.linalg.norm(rb) * np.linalg.norm(rt))
    return np.array(ok)


# ---------------------------------------------------------------------------------------------
# 1. Hand cases
# ---------------------------------------------------------------------------------------------

def test_hand_straight_body_lying_flat_lever_rule(model):
    # alpha = theta_h = theta_k = theta_n = 0: phi3 = phi4 = 0 (upper body, head along +x),
    # phi1 = phi2 = pi (thigh, shank along -x). Hip at the origin, everything on z = 0.
    # COM abscissae: thigh -0.18, shank -(0.42+0.22) = -0.64, upper body +0.30, head 0.60+0.12 = 0.72.
    # Σ m x = 20(-0.18) + 8(-0.64) + 37(0.30) + 5(0.72) = -3.6 - 5.12 + 11.1 + 3.6 = 5.98 kg·m.
    # W = 70 · 9.81 = 686.7 N. Supports: back at x = d_b = 0.35, thigh at x = -d_t = -0.25.
    # Lever rule (f = 0): N_b + N_t = W, 0.35 N_b - 0.25 N_t = 9.81 · 5.98 = 58.6638
    #   → N_b = (58.6638 + 0.25 · 686.7) / 0.6 = 230.3388 / 0.6 = 383.898 N, N_t = 302.802 N.
    # Hip moment for zero friction, upper body + head about the hip (CCW +):
    #   0.35 N_b - 9.81 (37 · 0.30 + 5 · 0.72) + M_h = 0 → M_h = 144.207 - 134.3643 = 9.8427 N·m
    #   (check, thigh + shank: -0.25 N_t + 9.81 (20 · 0.18 + 8 · 0.64) - M_h = -75.7005 + 85.5432 - 9.8427 = 0).
    q = posture_to_q(0.0, 0.0, 0.0, 0.0)
    L = mech.loads(model, q, Z6, Z6, 0.35, 0.25, 9.8427).to_dict()
    expected = {
        "N_back": 383.898, "f_back": 0.0, "N_thigh": 302.802, "f_thigh": 0.0,
        # upper body + head: R_hip + F_b + 42 g = 0 → R_hip = (0, 412.02 - 383.898) = (0, 28.122)
        "R_hip_x": 0.0, "R_hip_z": 28.122,
        # shank: R_knee = (0, 8 · 9.81) = (0, 78.48); its weight at 0.22 m to the -x side of the
        # knee turns it CCW (+0.22 · 78.48), so the knee must hold it CW: M_k = -17.2656 N·m
        "R_knee_x": 0.0, "R_knee_z": 78.48, "M_knee": -17.2656,
        # head: R_neck = (0, 49.05); weight 0.12 m on the +x side turns it CW → M_n = +5.886 N·m
        "R_neck_x": 0.0, "R_neck_z": 49.05, "M_neck": 5.886,
        "M_hip": 9.8427,
    }
    for name, value in expected.items():
        assert float(L[name]) == pytest.approx(value, abs=ATOL_HAND), name


def test_hand_straight_body_other_hip_moment_gives_equal_frictions(model):
    # Same lying-flat straight body. Horizontal balance: f_b u3 + f_t u1 = (f_b - f_t, 0) = 0, so the
    # two frictions are always equal, and N_b + N_t = W whatever M_h. With M_h = 9.8427 + 10 the
    # frictions are not zero any more.
    q = posture_to_q(0.0, 0.0, 0.0, 0.0)
    L = mech.loads(model, q, Z6, Z6, 0.35, 0.25, 19.8427).to_dict()
    assert float(L["f_back"]) == pytest.approx(float(L["f_thigh"]), abs=ATOL_HAND)
    assert float(L["N_back"]) + float(L["N_thigh"]) == pytest.approx(686.7, abs=ATOL_HAND)
    assert abs(float(L["f_back"])) > 1.0


def test_hand_inclined_straight_body_needs_friction(model):
    # Straight body tilted by alpha = 20° (all links on one line, thigh at alpha + pi, so u1 = -u3
    # and n1 = n3). Contact forces balance the weight: F_b + F_t = (0, W).
    # Along the line: f_b - f_t = W sin20° = 686.7 · 0.3420201433 = 234.8652324 N (friction is
    # unavoidable); across: N_b + N_t = W cos20° = 686.7 · 0.9396926208 = 645.2869227 N.
    # Choose M_h so that f_t = 0 → f_b = 234.8652324. Whole-body moment about the hip, in the line
    # frame (back contact at (0.35, -0.10), thigh contact at (-0.25, -0.07)):
    #   0.35 N_b + 0.10 f_b - 0.25 N_t = 9.81 cos20° · 5.98 = 55.12620
    #   → N_b = (55.12620 + 0.25 · 645.28692 - 0.10 · 234.86523) / 0.6 = 321.6019123 N,
    #     N_t = 645.2869227 - 321.6019123 = 323.6850104 N.
    # Upper body + head about the hip: 0.35 N_b + 0.10 f_b + M_h - 9.81 cos20° · 14.7 = 0
    #   → M_h = 135.51050 - 112.56067 - 23.48652 = -0.5369388 N·m.
    alpha = math.radians(20.0)
    q = posture_to_q(alpha, 0.0, 0.0, 0.0)
    L = mech.loads(model, q, Z6, Z6, 0.35, 0.25, -0.5369387923).to_dict()
    assert float(L["f_back"]) == pytest.approx(234.8652324, abs=1e-6)
    assert float(L["f_thigh"]) == pytest.approx(0.0, abs=ATOL_HAND)
    assert float(L["N_back"]) == pytest.approx(321.6019123, abs=1e-6)
    assert float(L["N_thigh"]) == pytest.approx(323.6850104, abs=1e-6)
    # For any hip moment the difference of the frictions stays W sin20°, so friction is never zero at both.
    for M_h in (-50.0, 0.0, 50.0):
        L = mech.loads(model, q, Z6, Z6, 0.35, 0.25, M_h).to_dict()
        assert float(L["f_back"]) - float(L["f_thigh"]) == pytest.approx(234.8652324, abs=1e-6)
        assert float(L["N_back"]) + float(L["N_thigh"]) == pytest.approx(645.2869227, abs=1e-6)


def test_hand_single_link_flat_support_under_com(upper_body_only):
    # Only the upper body (37 kg, COM 0.30 m from the hip) is heavy; lying flat, back support right
    # under its COM (d_b = 0.30), M_h = 0: the back carries all 37 · 9.81 = 362.97 N, nothing else
    # is loaded, no friction, no hip reaction.
    q = posture_to_q(0.0, 0.0, 0.0, 0.0)
    L = mech.loads(upper_body_only, q, Z6, Z6, 0.30, 0.25, 0.0).to_dict()
    expected = dict.fromkeys(NAMES, 0.0) | {"N_back": 362.97}
    for name, value in expected.items():
        assert float(L[name]) == pytest.approx(value, abs=ATOL_HAND), name


def test_hand_single_link_cantilever_hip_moment(upper_body_only):
    # Upper body only, lying flat, back support at d_b = 0.30 (under the COM) and the thigh
    # contact at d_t = 0.25. A hip moment M_h = +20 N·m (CCW on the upper body, CW on the massless
    # thigh) must be reacted by the contacts; the hip reaction is the only link between them.
    # Massless thigh: moment about the hip -0.25 N_t - 0.07 f_t - M_h = 0; upper body about hip:
    # 0.30 N_b + 0.10 f_b - 0.30 · 362.97 + M_h = 0; vertical N_b + N_t = 362.97; horizontal f_b = f_t = f.
    # Solve by hand in terms of f:
    #   N_t = -(20 + 0.07 f)/0.25 = -80 - 0.28 f, N_b = 362.97 + 80 + 0.28 f = 442.97 + 0.28 f,
    #   0.30 (442.97 + 0.28 f) + 0.10 f = 108.891 - 20 = 88.891 → 132.891 + 0.184 f = 88.891
    #   → f = -44 / 0.184 = -239.1304348 N, N_t = -80 + 66.9565217 = -13.0434783 N,
    #   N_b = 442.97 - 66.9565217 = 376.0134783 N.
    q = posture_to_q(0.0, 0.0, 0.0, 0.0)
    L = mech.loads(upper_body_only, q, Z6, Z6, 0.30, 0.25, 20.0).to_dict()
    assert float(L["f_back"]) == pytest.approx(-239.1304348, abs=1e-6)
    assert float(L["f_thigh"]) == pytest.approx(-239.1304348, abs=1e-6)
    assert float(L["N_thigh"]) == pytest.approx(-13.0434783, abs=1e-6)
    assert float(L["N_back"]) == pytest.approx(376.0134783, abs=1e-6)
    # thigh is massless: R_hip (thigh on upper body) = F_t = (-f_t, N_t) in the flat posture (u1 = -x)
    assert float(L["R_hip_x"]) == pytest.approx(239.1304348, abs=1e-6)
    assert float(L["R_hip_z"]) == pytest.approx(-13.0434783, abs=1e-6)


def test_hand_single_link_inclined_needs_friction(upper_body_only):
    # Bed back raised: alpha = 30°, theta_h = 30° (legs flat), theta_k = theta_n = 0. Upper body
    # only heavy. Pick the back contact so that the contact force passes vertically through the
    # COM: p_b,x - hip_x = d_b cos30° + e_b sin30° = c3 cos30° → d_b = 0.30 - 0.10 tan30° = 0.2422649731.
    # Then with M_h = 0 the back alone carries the weight F_b = (0, 362.97), which in the link frame
    # is N_b = 362.97 cos30° = 314.3412408 N and f_b = 362.97 sin30° = 181.485 N (nonzero friction).
    q = posture_to_q(math.radians(30.0), math.radians(30.0), 0.0, 0.0)
    L = mech.loads(upper_body_only, q, Z6, Z6, 0.2422649731, 0.25, 0.0).to_dict()
    expected = dict.fromkeys(NAMES, 0.0) | {"N_back": 314.3412408, "f_back": 181.485}
    for name, value in expected.items():
        assert float(L[name]) == pytest.approx(value, abs=1e-6), name


def test_hand_pure_translation_acceleration(upper_body_only):
    # Upper body only, flat, support under the COM, M_h = 0, the whole body accelerating upward at
    # 2 m/s² and towards +x at 1 m/s² without rotation: the contact resultant is
    # F_b + F_t = 37 (1, 9.81 + 2) = (37, 436.97) N (how it splits depends on the friction levers).
    q = posture_to_q(0.0, 0.0, 0.0, 0.0)
    qdd = np.array([1.0, 2.0, 0.0, 0.0, 0.0, 0.0])
    L = mech.loads(upper_body_only, q, Z6, qdd, 0.30, 0.25, 0.0).to_dict()
    # flat: F_b = (f_b, N_b), F_t = (-f_t, N_t)
    Fx = float(L["f_back"]) - float(L["f_thigh"])
    Fz = float(L["N_back"]) + float(L["N_thigh"])
    assert Fx == pytest.approx(37.0, abs=ATOL_HAND)
    assert Fz == pytest.approx(436.97, abs=ATOL_HAND)


# ---------------------------------------------------------------------------------------------
# 2. Twin agreement
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("dynamic", [False, True], ids=["static", "dynamic"])
def test_twin_agreement_single_samples(model, dynamic):
    rng = np.random.default_rng(11 + dynamic)
    q, qd, qdd, d_b, d_t, M_h = random_states(rng, 60, dynamic=dynamic)
    ok = well_conditioned(model, q, d_b, d_t)
    assert ok.sum() > 40
    for i in np.flatnonzero(ok):
        got = arr(mech.loads(model, q[i], qd[i], qdd[i], float(d_b[i]), float(d_t[i]), float(M_h[i])))
        ne = twin.solve_newton_euler(model, q[i], qd[i], qdd[i], d_b[i], d_t[i], M_h[i])
        lg = twin.solve_lagrange(model, q[i], qd[i], qdd[i], d_b[i], d_t[i], M_h[i])
        tol = scale_of(model, ne)
        assert_close(ne, lg, tol)  # the twin agrees with itself
        assert_close(got, ne, tol, err_msg=f"sample {i}")


@pytest.mark.parametrize("dynamic", [False, True], ids=["static", "dynamic"])
def test_twin_agreement_batches(model, dynamic):
    rng = np.random.default_rng(23 + dynamic)
    n = 48
    q, qd, qdd, d_b, d_t, M_h = random_states(rng, n, dynamic=dynamic)
    ok = well_conditioned(model, q, d_b, d_t)
    q, qd, qdd, d_b, d_t, M_h = (a[ok][:40] for a in (q, qd, qdd, d_b, d_t, M_h))
    ref = np.array([twin.solve_newton_euler(model, *(a[i] for a in (q, qd, qdd, d_b, d_t, M_h)))
                    for i in range(40)])
    # batch shape (40,)
    got = arr(mech.loads(model, q, qd, qdd, d_b, d_t, M_h))
    assert got.shape == (40, 13)
    tol = scale_of(model, ref)
    assert_close(got, ref, tol)
    # batch shape (5, 8) — same samples reshaped
    rs = lambda a: a.reshape((5, 8) + a.shape[1:])  # noqa: E731
    got2 = arr(mech.loads(model, rs(q), rs(qd), rs(qdd), rs(d_b), rs(d_t), rs(M_h)))
    assert got2.shape == (5, 8, 13)
    assert_close(got2.reshape(40, 13), ref, tol)
    # Loads fields and from_array round trip
    L = mech.loads(model, q, qd, qdd, d_b, d_t, M_h)
    for j, name in enumerate(NAMES):
        assert np.shape(getattr(L, name)) == (40,)
        np.testing.assert_allclose(getattr(L, name), ref[:, j], rtol=0, atol=tol[j])
    np.testing.assert_array_equal(mech.Loads.from_array(got).as_array(), got)


def test_twin_agreement_scalar_contacts_broadcast(model):
    rng = np.random.default_rng(5)
    q, qd, qdd, _, _, M_h = random_states(rng, 12, dynamic=True)
    d_b, d_t = 0.4, 0.2
    ok = well_conditioned(model, q, np.full(12, d_b), np.full(12, d_t))
    got = arr(mech.loads(model, q[ok], qd[ok], qdd[ok], d_b, d_t, M_h[ok]))
    ref = np.array([twin.solve_newton_euler(model, q[i], qd[i], qdd[i], d_b, d_t, M_h[i])
                    for i in np.flatnonzero(ok)])
    assert_close(got, ref, scale_of(model, ref))


def test_twin_agreement_other_gravity(model):
    rng = np.random.default_rng(8)
    q, qd, qdd, d_b, d_t, M_h = random_states(rng, 10, dynamic=True)
    for i in np.flatnonzero(well_conditioned(model, q, d_b, d_t)):
        for g in (0.0, 3.71):
            got = arr(mech.loads(model, q[i], qd[i], qdd[i], d_b[i], d_t[i], M_h[i], g=g))
            ref = twin.solve_newton_euler(model, q[i], qd[i], qdd[i], d_b[i], d_t[i], M_h[i], g=g)
            assert_close(got, ref, scale_of(model, ref))


# ---------------------------------------------------------------------------------------------
# 3. Whole-body invariants (package outputs only + twin kinematics)
# ---------------------------------------------------------------------------------------------

def test_whole_body_momentum_balance_about_arbitrary_point(model):
    rng = np.random.default_rng(31)
    q, qd, qdd, d_b, d_t, M_h = random_states(rng, 40, dynamic=True)
    ok = well_conditioned(model, q, d_b, d_t)
    L = arr(mech.loads(model, q, qd, qdd, d_b, d_t, M_h))
    m_tot = model.total_mass_kg
    for i in np.flatnonzero(ok):
        k = twin.Kin(model, q[i], qd[i], qdd[i], d_b[i], d_t[i])
        l = L[i]
        F_b = l[0] * k.minus_n_b + l[1] * k.u_b
        F_t = l[2] * k.minus_n_t + l[3] * k.u_t
        P = rng.uniform(-3.0, 3.0, size=2)
        lin, ang, grav_moment = twin.momentum_rate_about(model, q[i], qd[i], qdd[i], P)
        tol = scale_of(model, l)[0] * 3.0  # lever arms up to ~3 m
        np.testing.assert_allclose(F_b + F_t, lin - m_tot * np.array([0.0, -G]), rtol=0, atol=tol)
        ext_moment = twin.cross(k.p["pb"] - P, F_b) + twin.cross(k.p["pt"] - P, F_t) + grav_moment
        assert ext_moment == pytest.approx(ang, abs=tol)


def test_virtual_work_residual_of_package_loads(model):
    # Lagrange form M(q) qdd + h(q, qd) = Q_grav + J_c^T F_c + S^T tau, evaluated with the package's
    # contact forces and joint moments (this also checks M_k, M_n and the flexion-sense signs).
    rng = np.random.default_rng(37)
    q, qd, qdd, d_b, d_t, M_h = random_states(rng, 40, dynamic=True)
    L = arr(mech.loads(model, q, qd, qdd, d_b, d_t, M_h))
    for i in np.flatnonzero(well_conditioned(model, q, d_b, d_t)):
        r = twin.generalized_residual(model, q[i], qd[i], qdd[i], d_b[i], d_t[i], L[i])
        np.testing.assert_allclose(r, 0.0, atol=scale_of(model, L[i])[0] * 3.0)


# ---------------------------------------------------------------------------------------------
# 4. One-dimensional indeterminacy in M_h
# ---------------------------------------------------------------------------------------------

def test_hip_moment_moves_loads_along_one_direction(model):
    rng = np.random.default_rng(41)
    q, qd, qdd, d_b, d_t, _ = random_states(rng, 20, dynamic=True)
    ok = well_conditioned(model, q, d_b, d_t)
    q, qd, qdd, d_b, d_t = (a[ok] for a in (q, qd, qdd, d_b, d_t))
    n = q.shape[0]
    L0 = arr(mech.loads(model, q, qd, qdd, d_b, d_t, np.zeros(n)))
    slope = arr(mech.loads(model, q, qd, qdd, d_b, d_t, np.ones(n))) - L0
    # slope depends on q only (not on qd, qdd), is 1 for M_hip, 0 for knee and neck loads
    slope_static = arr(mech.loads(model, q, Z6, Z6, d_b, d_t, np.ones(n))) - arr(
        mech.loads(model, q, Z6, Z6, d_b, d_t, np.zeros(n)))
    np.testing.assert_allclose(slope, slope_static, rtol=0, atol=1e-9)
    np.testing.assert_allclose(slope[:, IDX["M_hip"]], 1.0, rtol=0, atol=1e-12)
    for name in ("R_knee_x", "R_knee_z", "R_neck_x", "R_neck_z", "M_knee", "M_neck"):
        np.testing.assert_allclose(slope[:, IDX[name]], 0.0, atol=1e-9)
    for a, b in rng.uniform(-200.0, 200.0, size=(6, 2)):
        La = arr(mech.loads(model, q, qd, qdd, d_b, d_t, np.full(n, a)))
        Lb = arr(mech.loads(model, q, qd, qdd, d_b, d_t, np.full(n, b)))
        tol = TOL_TWIN * max(model.total_mass_kg * G, np.abs(La).max(), np.abs(Lb).max())
        np.testing.assert_allclose(La - Lb, (a - b) * slope, rtol=0, atol=tol)
        # whole-body contact resultant unchanged; knee/neck unchanged
        for i in range(n):
            k = twin.Kin(model, q[i], Z6, Z6, d_b[i], d_t[i])
            Fa = La[i, 0] * k.minus_n_b + La[i, 1] * k.u_b + La[i, 2] * k.minus_n_t + La[i, 3] * k.u_t
            Fb = Lb[i, 0] * k.minus_n_b + Lb[i, 1] * k.u_b + Lb[i, 2] * k.minus_n_t + Lb[i, 3] * k.u_t
            np.testing.assert_allclose(Fa, Fb, rtol=0, atol=tol)
            Ma = twin.cross(k.p["pb"], La[i, 0] * k.minus_n_b + La[i, 1] * k.u_b) + twin.cross(
                k.p["pt"], La[i, 2] * k.minus_n_t + La[i, 3] * k.u_t)
            Mb = twin.cross(k.p["pb"], Lb[i, 0] * k.minus_n_b + Lb[i, 1] * k.u_b) + twin.cross(
                k.p["pt"], Lb[i, 2] * k.minus_n_t + Lb[i, 3] * k.u_t)
            assert Ma == pytest.approx(Mb, abs=3 * tol)
        knee_neck = [IDX[n_] for n_ in ("R_knee_x", "R_knee_z", "R_neck_x", "R_neck_z", "M_knee", "M_neck")]
        np.testing.assert_allclose(La[:, knee_neck], Lb[:, knee_neck], rtol=0, atol=tol)


def test_affine_in_hip_moment_matches_loads(model):
    rng = np.random.default_rng(43)
    q, qd, qdd, d_b, d_t, M_h = random_states(rng, 16, dynamic=True)
    ok = well_conditioned(model, q, d_b, d_t)
    q, qd, qdd, d_b, d_t, M_h = (a[ok] for a in (q, qd, qdd, d_b, d_t, M_h))
    aff = mech.affine_in_hip_moment(model, q, qd, qdd, d_b, d_t)
    direct = arr(mech.loads(model, q, qd, qdd, d_b, d_t, M_h))
    tol = scale_of(model, direct)
    assert_close(arr(aff.at(M_h)), direct, tol)
    assert_close(arr(aff.offset), arr(mech.loads(model, q, qd, qdd, d_b, d_t, 0.0 * M_h)),
                               tol)
    # slope against the twin: difference quotient of the (linear) twin
    for i in range(q.shape[0]):
        s = twin.solve_newton_euler(model, q[i], qd[i], qdd[i], d_b[i], d_t[i], 1.0) - \
            twin.solve_newton_euler(model, q[i], qd[i], qdd[i], d_b[i], d_t[i], 0.0)
        np.testing.assert_allclose(arr(aff.slope)[i], s, rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# 5. Inertial terms
# ---------------------------------------------------------------------------------------------

def test_inertial_terms_reassemble_loads(model):
    rng = np.random.default_rng(47)
    q, qd, qdd, d_b, d_t, M_h = random_states(rng, 16, dynamic=True)
    ok = well_conditioned(model, q, d_b, d_t)
    q, qd, qdd, d_b, d_t, M_h = (a[ok] for a in (q, qd, qdd, d_b, d_t, M_h))
    n = q.shape[0]
    T = mech.inertial_terms(model, q, d_b, d_t)
    assert T.static.shape == (n, 13) and T.per_qdd.shape == (n, 13, 6)
    assert T.per_qd2.shape == (n, 13, 6, 6) and T.hip_moment.shape == (n, 13)
    direct = arr(mech.loads(model, q, qd, qdd, d_b, d_t, M_h))
    tol = scale_of(model, direct)
    assert_close(np.asarray(T.evaluate(qd, qdd, M_h)), direct, tol)
    # explicit reassembly (the documented form) and symmetry of the quadratic tensor
    manual = (T.static + np.einsum("nij,nj->ni", T.per_qdd, qdd)
              + np.einsum("nj,nijk,nk->ni", qd, T.per_qd2, qd) + T.hip_moment * M_h[:, None])
    assert_close(manual, direct, tol)
    np.testing.assert_allclose(T.per_qd2, np.swapaxes(T.per_qd2, -1, -2), rtol=0, atol=1e-12)
    # against the twin: gravity-only loads and per-acceleration columns (g = 0, unit qdd)
    for i in range(n):
        st = twin.solve_newton_euler(model, q[i], Z6, Z6, d_b[i], d_t[i], 0.0)
        assert_close(T.static[i], st, scale_of(model, st))
        for j in range(6):
            col = twin.solve_newton_euler(model, q[i], Z6, np.eye(6)[j], d_b[i], d_t[i], 0.0, g=0.0)
            assert_close(T.per_qdd[i, :, j], col, scale_of(model, col))
        # velocity products: qd = e_j gives P_jj, qd = e_j + e_k gives P_jj + P_kk + 2 P_jk
        P = T.per_qd2[i]
        for j in range(6):
            for kk in range(j, 6):
                w = np.eye(6)[j] + (np.eye(6)[kk] if kk != j else 0.0)
                val = twin.solve_newton_euler(model, q[i], w, Z6, d_b[i], d_t[i], 0.0, g=0.0)
                pred = P[:, j, j] if j == kk else P[:, j, j] + P[:, kk, kk] + 2 * P[:, j, kk]
                assert_close(pred, val, scale_of(model, val))


def test_inertial_terms_scalar_sample(model):
    q = posture_to_q(0.6, 1.2, 0.8, 0.2, 0.1, 0.9)
    T = mech.inertial_terms(model, q, 0.3, 0.2)
    assert T.static.shape == (13,) and T.per_qd2.shape == (13, 6, 6)
    rng = np.random.default_rng(3)
    qd, qdd = rng.normal(size=6), rng.normal(size=6) * 4
    direct = arr(mech.loads(model, q, qd, qdd, 0.3, 0.2, 12.0))
    assert_close(np.asarray(T.evaluate(qd, qdd, 12.0)), direct, scale_of(model, direct))


# ---------------------------------------------------------------------------------------------
# 6. CasADi function and derivatives
# ---------------------------------------------------------------------------------------------

def test_casadi_function_matches_numpy_and_fd_jacobian(model):
    ca = pytest.importorskip("casadi")
    f = mech.build_loads_function(model)
    assert f.size_out(0) == (13, 1)
    qs, qds, qdds = ca.SX.sym("q", 6), ca.SX.sym("qd", 6), ca.SX.sym("qdd", 6)
    dbs, dts, mhs = ca.SX.sym("d_b"), ca.SX.sym("d_t"), ca.SX.sym("M_h")
    out = f(qs, qds, qdds, dbs, dts, mhs)
    jac = ca.Function("loads_jacobian", [qs, qds, qdds, dbs, dts, mhs], [ca.jacobian(out, ca.vertcat(qs, mhs))])
    rng = np.random.default_rng(53)
    q, qd, qdd, d_b, d_t, M_h = random_states(rng, 12, dynamic=True)
    h = 1e-6
    for i in np.flatnonzero(well_conditioned(model, q, d_b, d_t))[:6]:
        args = (q[i], qd[i], qdd[i], float(d_b[i]), float(d_t[i]), float(M_h[i]))
        ref = arr(mech.loads(model, *args))
        got = np.asarray(f(*args)).ravel()
        np.testing.assert_allclose(got, ref, rtol=0,
                                   atol=TOL_CASADI_NUMPY * max(model.total_mass_kg * G, np.abs(ref).max()))
        J = np.asarray(jac(*args))
        assert J.shape == (13, 7)
        fd = np.zeros((13, 7))
        for j in range(7):
            qp, qm = q[i].copy(), q[i].copy()
            mp = mm = float(M_h[i])
            if j < 6:
                qp[j] += h
                qm[j] -= h
            else:
                mp, mm = mp + h, mm - h
            fp = arr(mech.loads(model, qp, qd[i], qdd[i], d_b[i], d_t[i], mp))
            fm = arr(mech.loads(model, qm, qd[i], qdd[i], d_b[i], d_t[i], mm))
            fd[:, j] = (fp - fm) / (2 * h)
        row_scale = np.maximum(np.abs(J).max(axis=1, keepdims=True), 1.0)
        assert_close(J, fd, TOL_FD_RTOL * row_scale)


def test_symbolic_loads_same_as_function(model):
    ca = pytest.importorskip("casadi")
    qs = ca.SX.sym("q", 6)
    L = mech.loads(model, qs, ca.DM.zeros(6), ca.DM.zeros(6), 0.3, 0.2, 5.0)
    col = L.as_array()
    assert col.shape == (13, 1)
    fn = ca.Function("l", [qs], [col])
    q = posture_to_q(0.4, 0.9, 0.5, -0.2)
    ref = twin.solve_newton_euler(model, q, Z6, Z6, 0.3, 0.2, 5.0)
    assert_close(np.asarray(fn(q)).ravel(), ref, scale_of(model, ref))


# ---------------------------------------------------------------------------------------------
# 7. Friction utilization
# ---------------------------------------------------------------------------------------------

def test_friction_utilization_basic():
    assert float(mech.friction_utilization(100.0, 30.0, 0.5)) == pytest.approx(0.6)
    assert float(mech.friction_utilization(100.0, -30.0, 0.5)) == pytest.approx(0.6)
    assert float(mech.friction_utilization(50.0, 0.0, 0.3)) == 0.0
    assert math.isinf(float(mech.friction_utilization(0.0, 1.0, 0.5)))
    assert math.isinf(float(mech.friction_utilization(-5.0, 1.0, 0.5)))
    assert math.isinf(float(mech.friction_utilization(0.0, 0.0, 0.5)))
    u = np.asarray(mech.friction_utilization(np.array([200.0, 0.0, -1.0, 10.0]),
                                             np.array([-20.0, 5.0, 5.0, 10.0]), 0.4))
    assert u.shape == (4,)
    np.testing.assert_allclose(u[[0, 3]], [0.25, 2.5])
    assert np.isinf(u[1]) and np.isinf(u[2])
    # per-element mu broadcasts
    u2 = np.asarray(mech.friction_utilization(np.array([100.0, 100.0]), np.array([10.0, 10.0]),
                                              np.array([0.2, 0.5])))
    np.testing.assert_allclose(u2, [0.5, 0.2])
