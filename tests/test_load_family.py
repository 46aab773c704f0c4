"""The closure coordinate: the family ``loads = L0 + s·v`` by squeeze force, and the closures on it.

Tolerances:
* Newton–Euler residuals of family members: 1e-9 × weight scale (float64 round-off on loads of
  ~1e3 N, the same bar as the twin agreement in test_mechanics);
* continuity along a 0.01° path: steps bounded by the path's own curvature (1e-3 of the weight per
  step for forces), far below the ~1e3 N jumps a hip-moment parametrization makes there;
* finite differences: central, step 1e-6, relative 1e-5 (Jacobian) and 1e-4 (Hessian, FD of the
  exact gradient).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from transfer_planner.conventions import G
from transfer_planner.human.anthropometry import from_subject
from transfer_planner.human.closures import (
    FrictionRatio,
    GivenHipMoment,
    GivenSqueeze,
    HipMomentInterval,
    LoadQuery,
    PassiveHip,
    load_bounds,
    CappedHipMoment,
    solve_loads,
)
from transfer_planner.human.hip import hip_strength_Nm, riener_edrich_hip_moment_Nm
from transfer_planner.human.mechanics import contact_points, load_family, loads, support_conditioning
from transfer_planner.human.posture import posture_to_q
from transfer_planner.human.recruitment import ReferenceRecruitment
from twin_mechanics import newton_euler_residual

Z6 = np.zeros(6)


@pytest.fixture(scope="module")
def person():
    return from_subject("male", 1.75, 70.0)


def collinear_hip_flexion(model, alpha, theta_k, d_b, d_t) -> float:
    """Hip flexion (rad) at which hip and both contacts are exactly collinear (signed-sine root)."""

    def signed(th):
        pb, pt = contact_points(model, posture_to_q(alpha, th, theta_k, 0.0), d_b, d_t)
        return pb[0] * pt[1] - pb[1] * pt[0]

    return brentq(signed, np.radians(5.0), np.radians(80.0), xtol=1e-15)


def test_every_member_satisfies_all_twelve_equations(person):
    rng = np.random.default_rng(3)
    W = person.total_mass_kg * G
    th_c = collinear_hip_flexion(person, np.radians(15.0), np.radians(40.0), 0.30, 0.25)
    cases = [(posture_to_q(np.radians(15.0), th_c, np.radians(40.0), 0.0), Z6, Z6, 0.30, 0.25)]  # exactly collinear
    for _ in range(12):
        q = posture_to_q(*np.radians([rng.uniform(0, 60), rng.uniform(0, 110), rng.uniform(0, 110), rng.uniform(-20, 40)]))
        q[:2] = rng.uniform(-1, 1, 2)
        cases.append((q, rng.normal(size=6), rng.normal(size=6), rng.uniform(0.1, 0.5), rng.uniform(0.1, 0.4)))
    for q, qd, qdd, d_b, d_t in cases:
        fam = load_family(person, q, qd, qdd, d_b, d_t)
        for s in (-2 * W, -300.0, 0.0, 17.0, 5 * W):
            res = newton_euler_residual(person, q, qd, qdd, d_b, d_t, fam.at(s).as_array())
            assert np.abs(res).max() < 1e-9 * W * 10, (s, res)
    # at collinearity the hip moment does not move along the family (the statics fix it)
    fam = load_family(person, *cases[0])
    assert abs(fam.direction.M_hip) < 1e-12
    assert support_conditioning(person, cases[0][0], 0.30, 0.25) < 1e-12


def test_direction_is_the_squeeze_along_the_contact_line(person):
    # DESIGN: F_b += s ê, F_t -= s ê with ê from the thigh to the back contact; dM_h/ds = (r_b × r_t)/|r_b - r_t|
    rng = np.random.default_rng(5)
    q = posture_to_q(*np.radians([rng.uniform(0, 60, 50), rng.uniform(0, 110, 50), rng.uniform(0, 110, 50), 0 * rng.uniform(size=50)]))
    d_b, d_t = rng.uniform(0.1, 0.5, 50), rng.uniform(0.1, 0.4, 50)
    fam = load_family(person, q, np.zeros_like(q), np.zeros_like(q), d_b, d_t)
    pb, pt = contact_points(person, q, d_b, d_t)
    rb, rt = pb - q[:, :2], pt - q[:, :2]
    e = (pb - pt) / np.linalg.norm(pb - pt, axis=1, keepdims=True)
    v = fam.direction
    p3, p1 = q[:, 2], q[:, 3]
    Fb = np.stack([-v.N_back * np.sin(p3) + v.f_back * np.cos(p3), v.N_back * np.cos(p3) + v.f_back * np.sin(p3)], 1)
    Ft = np.stack([v.N_thigh * np.sin(p1) + v.f_thigh * np.cos(p1), -v.N_thigh * np.cos(p1) + v.f_thigh * np.sin(p1)], 1)
    np.testing.assert_allclose(Fb, e, atol=1e-12)
    np.testing.assert_allclose(Ft, -e, atol=1e-12)
    cross = rb[:, 0] * rt[:, 1] - rb[:, 1] * rt[:, 0]
    np.testing.assert_allclose(v.M_hip, cross / np.linalg.norm(pb - pt, axis=1), atol=1e-12)
    for name in ("M_knee", "M_neck", "R_knee_x", "R_knee_z", "R_neck_x", "R_neck_z"):
        assert np.all(getattr(v, name) == 0.0)
    # and it agrees with the hip-moment parametrization away from collinearity
    well = support_conditioning(person, q, d_b, d_t) > 0.1
    at = fam.at(123.0)
    direct = loads(person, q, Z6, Z6, d_b, d_t, at.M_hip)
    np.testing.assert_allclose(direct.as_array()[well], at.as_array()[well], atol=1e-8)


def test_orientation_and_offset_are_continuous_across_collinearity(person):
    alpha, theta_k, d_b, d_t = np.radians(15.0), np.radians(40.0), 0.30, 0.25
    th_c = collinear_hip_flexion(person, alpha, theta_k, d_b, d_t)
    th = th_c + np.radians(np.linspace(-10.0, 10.0, 2001))  # 0.01° steps through the exact crossing
    q = posture_to_q(np.full_like(th, alpha), th, np.full_like(th, theta_k), 0.0)
    fam = load_family(person, q, np.zeros_like(q), np.zeros_like(q), d_b, d_t)
    W = person.total_mass_kg * G
    k = fam.direction.M_hip
    assert k[0] * k[-1] < 0  # dM_h/ds changes sign: the path crosses collinearity
    for part in (fam.offset, fam.direction):
        steps = np.abs(np.diff(part.as_array(), axis=0))
        force_steps = steps[:, :10].max()
        scale = W if part is fam.offset else 1.0
        assert force_steps < 1e-3 * scale
    # the hip-moment parametrization blows up there: for a fixed hip moment the thigh force jumps
    direct = loads(person, q, np.zeros_like(q), np.zeros_like(q), d_b, d_t, fam.offset.M_hip[0])
    assert np.abs(np.diff(direct.N_thigh)).max() > 100 * np.abs(np.diff(fam.offset.N_thigh)).max()


def test_passive_mode_hand_case_lying_flat(hand_model):
    # Straight body lying flat (all angles 0), supports at d_b = 0.35, d_t = 0.25 below the link line
    # (e_b = 0.10, e_t = 0.07). Hip moment = passive moment of both legs at hip 0°, knee 0°:
    # M_p = 2 · (exp(1.4655) - exp(1.3403) + 8.072) = 17.163 N·m (Riener & Edrich 1999).
    # Per body (see test_mechanics' lever-rule case for the weights and moments):
    #   upper body + head about the hip:  d_b N_b + e_b f - G_u + M_h = 0,  G_u = 9.81 · 14.7 = 144.207 N·m
    #   thigh + shank about the hip:     -d_t N_t - e_t f + G_l - M_h = 0,  G_l = 9.81 · 8.72 = 85.5432 N·m
    #   vertical:                          N_b + N_t = W = 686.7 N;  horizontal: f_b = f_t = f.
    M_p = 2 * (np.exp(1.4655) - np.exp(1.3403) + 8.072)
    d_b, d_t, e_b, e_t, G_u, G_l, W = 0.35, 0.25, 0.10, 0.07, 144.207, 85.5432, 686.7
    f = ((G_u - M_p) / d_b + (G_l - M_p) / d_t - W) / (e_b / d_b + e_t / d_t)
    N_b = (G_u - M_p - e_b * f) / d_b
    N_t = (G_l - M_p - e_t * f) / d_t
    q = posture_to_q(0.0, 0.0, 0.0, 0.0)
    query = LoadQuery(q, Z6, Z6, d_b, d_t, 0.5)
    got = solve_loads(hand_model, query, PassiveHip())
    assert float(got.M_hip) == pytest.approx(M_p, abs=1e-9)
    assert float(got.N_back) == pytest.approx(N_b, abs=1e-6)
    assert float(got.N_thigh) == pytest.approx(N_t, abs=1e-6)
    assert float(got.f_back) == pytest.approx(f, abs=1e-6) and float(got.f_thigh) == pytest.approx(f, abs=1e-6)
    assert f == pytest.approx(-88.731, abs=1e-3)  # the hand numbers themselves (friction pulls the back footwards)
    assert M_p == pytest.approx(2 * riener_edrich_hip_moment_Nm(0.0, 0.0), abs=1e-12)


def test_given_closures_agree_and_friction_ratio_holds(person):
    rng = np.random.default_rng(11)
    n = 100
    q = posture_to_q(*np.radians([rng.uniform(0, 40, n), rng.uniform(60, 110, n), rng.uniform(40, 110, n), rng.uniform(0, 30, n)]))
    z = np.zeros_like(q)
    query = LoadQuery(q, z, z, rng.uniform(0.2, 0.45, n), rng.uniform(0.12, 0.3, n), 0.5)
    fam = query.family(person)
    s = rng.normal(0, 200, n)
    by_s = solve_loads(person, query, GivenSqueeze(s))
    by_M = solve_loads(person, query, GivenHipMoment(by_s.M_hip))
    np.testing.assert_allclose(by_M.as_array(), by_s.as_array(), atol=1e-7)
    fr = solve_loads(person, query, FrictionRatio(0.2, "thigh"))
    np.testing.assert_allclose(fr.f_thigh, 0.2 * fr.N_thigh, atol=1e-9)
    np.testing.assert_allclose(FrictionRatio(0.2, "thigh").residual(person, query, fam, fam.squeeze_for_hip_moment(fr.M_hip)), 0, atol=1e-7)


def test_interval_bounds_contain_every_load_inside(person):
    rng = np.random.default_rng(2)
    n = 200
    q = posture_to_q(*np.radians([rng.uniform(10, 50, n), rng.uniform(60, 110, n), rng.uniform(40, 110, n), rng.uniform(0, 20, n)]))
    z = np.zeros_like(q)
    query = LoadQuery(q, z, z, rng.uniform(0.2, 0.45, n), rng.uniform(0.12, 0.3, n), 0.5)
    interval = HipMomentInterval(PassiveHip(), ReferenceRecruitment())
    fam = query.family(person)
    b = interval.bounds(person, query, fam)
    s_a, s_b = b.squeeze_ends_N
    for t in rng.uniform(0, 1, 25):
        inside = fam.at(s_a + t * (s_b - s_a)).as_array()
        assert np.all(inside >= b.lower.as_array() - 1e-9) and np.all(inside <= b.upper.as_array() + 1e-9)
    # the ends are the passive and the cooperative loads
    np.testing.assert_allclose(fam.at(s_a).M_hip, PassiveHip().passive_moment_Nm(q), atol=1e-6)
    # a user range is cut to what the hip can hold (passive ± strength)
    S_flex, S_ext = hip_strength_Nm(person.sex, person.age_group, person.mass_kg, person.height_m)
    M_p = PassiveHip().passive_moment_Nm(q)
    user = HipMomentInterval(CappedHipMoment(-1e4), CappedHipMoment(1e4)).bounds(person, query, fam)
    np.testing.assert_allclose(user.lower.M_hip, M_p - S_ext, atol=1e-6)
    np.testing.assert_allclose(user.upper.M_hip, M_p + S_flex, atol=1e-6)
    inner = HipMomentInterval(CappedHipMoment(-20.0), CappedHipMoment(5.0)).bounds(person, query, fam)
    np.testing.assert_allclose(inner.lower.M_hip, np.clip(-20.0, M_p - S_ext, M_p + S_flex), atol=1e-6)
    assert np.all(load_bounds(fam, *inner.squeeze_ends_N).lower.N_back <= fam.at(inner.squeeze_ends_N[0]).N_back + 1e-9)


def test_casadi_closure_derivatives_at_a_collinear_point(person):
    # The cooperative closure as the NLP sees it: decision variables x = (q[2:6], d_b, d_t, s),
    # closure residual s/(m g) - net(features) and every load of the family member at s.
    from transfer_planner.surrogate import SurrogateClosure, load_default_weights

    closure = SurrogateClosure(load_default_weights())
    alpha, theta_k, d_b0, d_t0 = np.radians(15.0), np.radians(40.0), 0.30, 0.25
    th_c = collinear_hip_flexion(person, alpha, theta_k, d_b0, d_t0)
    q0 = posture_to_q(alpha, th_c, theta_k, 0.0)
    x = ca.MX.sym("x", 7)
    q = ca.vertcat(0.0, 0.0, x[0:4])
    query = LoadQuery(q, ca.DM.zeros(6), ca.DM.zeros(6), x[4], x[5], 0.5)
    fam = load_family(person, q, ca.DM.zeros(6), ca.DM.zeros(6), x[4], x[5])
    out = ca.vertcat(closure.residual(person, query, fam, x[6]), fam.at(x[6]).as_array())
    f = ca.Function("closure_and_loads", [x], [out])
    J = ca.Function("J", [x], [ca.jacobian(out, x)])
    w = ca.DM(np.linspace(0.5, 1.5, 14))
    H = ca.Function("H", [x], [ca.hessian(ca.dot(w, out), x)[0]])
    x0 = np.concatenate([q0[2:], [d_b0, d_t0, -80.0]])
    h = 1e-6
    J_fd = np.column_stack([(np.asarray(f(x0 + h * e)) - np.asarray(f(x0 - h * e))).ravel() / (2 * h) for e in np.eye(7)])
    J0 = np.asarray(J(x0))
    assert np.all(np.isfinite(J0))
    np.testing.assert_allclose(J0, J_fd, rtol=1e-5, atol=1e-5 * np.abs(J0).max())
    g = ca.Function("g", [x], [ca.gradient(ca.dot(w, out), x)])
    H_fd = np.column_stack([(np.asarray(g(x0 + h * e)) - np.asarray(g(x0 - h * e))).ravel() / (2 * h) for e in np.eye(7)])
    H0 = np.asarray(H(x0))
    np.testing.assert_allclose(H0, H_fd, rtol=1e-4, atol=1e-4 * np.abs(H0).max())
    # numbers agree with the numpy path at that point
    num = solve_loads(person, LoadQuery(q0, Z6, Z6, d_b0, d_t0, 0.5), closure)
    s_num = closure.squeeze_N(person, LoadQuery(q0, Z6, Z6, d_b0, d_t0, 0.5), load_family(person, q0, Z6, Z6, d_b0, d_t0))
    x_at = x0.copy()
    x_at[6] = float(s_num)
    vals = np.asarray(f(x_at)).ravel()
    assert abs(vals[0]) < 1e-9
    np.testing.assert_allclose(vals[1:], num.as_array(), atol=1e-7)
