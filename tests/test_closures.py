"""Closures of the thirteenth equation: each returns the hip moment that satisfies its own condition.

Tolerances: the closures solve one linear equation in closed form, so the imposed condition
holds to float64 round-off on forces of O(1e3) N (atol 1e-9 N).
"""

import casadi as ca
import numpy as np
import pytest

from transfer_planner.errors import InputError
from transfer_planner.human.anthropometry import from_subject
from transfer_planner.human.closures import FrictionRatio, GivenHipMoment, LoadQuery, solve_loads
from transfer_planner.human.mechanics import loads
from transfer_planner.human.posture import posture_to_q


@pytest.fixture(scope="module")
def batch():
    rng = np.random.default_rng(7)
    n = 200
    model = from_subject("female", 1.63, 58.0)
    q = posture_to_q(*np.radians([rng.uniform(0, 40, n), rng.uniform(70, 110, n), rng.uniform(40, 110, n), rng.uniform(0, 30, n)]))
    zeros = np.zeros((n, 6))
    query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=rng.uniform(0.2, 0.45, n), d_t=rng.uniform(0.12, 0.3, n), mu=0.5)
    return model, query


def test_given_hip_moment_is_loads(batch):
    model, query = batch
    M = np.linspace(-50, 50, 200)
    got = solve_loads(model, query, GivenHipMoment(M)).as_array()
    ref = loads(model, query.q, query.qd, query.qdd, query.d_b, query.d_t, M).as_array()
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)  # offset + slope·M vs direct: round-off


@pytest.mark.parametrize("contact", ["back", "thigh"])
@pytest.mark.parametrize("ratio", [0.0, 0.25, -0.3])
def test_friction_ratio_holds_at_its_contact(batch, contact, ratio):
    model, query = batch
    out = solve_loads(model, query, FrictionRatio(ratio, contact))
    N, f = getattr(out, f"N_{contact}"), getattr(out, f"f_{contact}")
    np.testing.assert_allclose(f, ratio * N, rtol=0, atol=1e-9)


def test_closures_work_on_casadi_symbols(batch):
    model, query = batch
    q, d_b, d_t = ca.SX.sym("q", 6), ca.SX.sym("d_b"), ca.SX.sym("d_t")
    sym_query = LoadQuery(q=q, qd=ca.DM.zeros(6), qdd=ca.DM.zeros(6), d_b=d_b, d_t=d_t)
    out = solve_loads(model, sym_query, FrictionRatio(0.25)).as_array()
    f = ca.Function("friction_ratio_loads", [q, d_b, d_t], [out])
    i = 3
    numeric = solve_loads(model, LoadQuery(query.q[i], np.zeros(6), np.zeros(6), query.d_b[i], query.d_t[i]), FrictionRatio(0.25))
    np.testing.assert_allclose(np.asarray(f(query.q[i], query.d_b[i], query.d_t[i])).ravel(), numeric.as_array(), atol=1e-9)


def test_friction_ratio_rejects_unknown_contact():
    with pytest.raises(InputError, match="closure.contact"):
        FrictionRatio(0.2, "shoulder")


def test_contact_force_vectors_carry_the_weight_and_decompose_back(batch):
    # Statics: the two contact forces on the person sum to (0, m g); projecting them on the
    # posterior normals and link directions gives back N and f (round-off, atol 1e-9 N).
    from transfer_planner.conventions import G
    from transfer_planner.human.mechanics import contact_force_vectors

    model, query = batch
    out = solve_loads(model, query, FrictionRatio(0.1))
    F_back, F_thigh = contact_force_vectors(query.q, out)
    np.testing.assert_allclose(F_back + F_thigh, np.broadcast_to([0.0, model.total_mass_kg * G], F_back.shape), atol=1e-9)
    phi3, phi1 = query.q[:, 2], query.q[:, 3]
    n3 = np.stack([np.sin(phi3), -np.cos(phi3)], -1)
    u1 = np.stack([np.cos(phi1), np.sin(phi1)], -1)
    np.testing.assert_allclose(-np.sum(F_back * n3, -1), out.N_back, atol=1e-9)
    np.testing.assert_allclose(np.sum(F_thigh * u1, -1), out.f_thigh, atol=1e-9)
