"""``forces.evaluate_forces(case, query)`` reads every per-query parameter from the query.

The batch's per-sample baseline calls ``evaluate_forces`` with a query per row; a query whose
friction coefficient differs from the case's must be evaluated at the query's ``mu`` by the
closure and by the friction checks alike (issue 17: the checks used ``case.mu``).

Independent answers: (1) the same placement in a scenario whose own ``friction.mu`` is the query's
value (everything then agrees by construction of the scenario, not of the query path), and (2) the
friction utilization recomputed by hand, ``|f| / (mu N)``, from the reported loads.
"""

from __future__ import annotations

import dataclasses

import pytest

from transfer_planner.case import prepare_case
from transfer_planner.forces import evaluate_forces, forces_query
from transfer_planner.human.mechanics import LOAD_NAMES
from transfer_planner.scenario import Scenario

CASE_MU, QUERY_MU = 0.5, 0.3


def _case(mu: float):
    return prepare_case(Scenario.from_mapping({"robot": None, "friction": {"mu": mu}}))


def test_query_mu_is_used_for_friction_utilization_and_closure():
    case = _case(CASE_MU)
    query = dataclasses.replace(forces_query(case), mu=QUERY_MU)
    got = evaluate_forces(case, query)
    same_scenario = evaluate_forces(_case(QUERY_MU))
    # one evaluation path on identical inputs: equal to rounding (1e-12 relative)
    for name in LOAD_NAMES:
        assert getattr(got.loads, name) == pytest.approx(getattr(same_scenario.loads, name), rel=1e-12, abs=1e-12)
    for region in ("back", "thigh"):
        mine, ref = getattr(got, region), getattr(same_scenario, region)
        hand = abs(mine.f_N) / (QUERY_MU * mine.N_N)  # the definition, from the reported loads
        assert mine.friction_utilization == pytest.approx(hand, rel=1e-12)
        assert mine.friction_utilization == pytest.approx(ref.friction_utilization, rel=1e-12)
    assert {c.name: c.value for c in got.checks} == pytest.approx({c.name: c.value for c in same_scenario.checks}, rel=1e-12)
    # and it is not the case's mu: at mu 0.5 the utilization is 0.3/0.5 of it for the same loads
    at_case_mu = abs(got.back.f_N) / (CASE_MU * got.back.N_N)
    assert got.back.friction_utilization == pytest.approx(at_case_mu * CASE_MU / QUERY_MU, rel=1e-12)
    assert abs(got.back.friction_utilization - at_case_mu) > 1e-3


def test_query_contacts_and_posture_are_used():
    """The other query fields: a query at other contacts and posture on the case equals the
    scenario holding them (support conditioning, loads, hip activation)."""
    from transfer_planner.human.posture import posture_to_q
    import numpy as np

    case = _case(CASE_MU)
    q = posture_to_q(*np.radians([30.0, 80.0, 70.0, 10.0]))
    query = dataclasses.replace(forces_query(case), q=q, d_b=0.3, d_t=0.2, mu=QUERY_MU)
    got = evaluate_forces(case, query)
    ref = evaluate_forces(prepare_case(Scenario.from_mapping({
        "robot": None, "friction": {"mu": QUERY_MU},
        "forces": {"posture_deg": {"alpha": 30.0, "theta_h": 80.0, "theta_k": 70.0, "theta_n": 10.0},
                   "contacts_m": {"d_back": 0.3, "d_thigh": 0.2}},
    })))
    assert got.support_conditioning == pytest.approx(ref.support_conditioning, rel=1e-12)
    assert got.hip_activation == pytest.approx(ref.hip_activation, rel=1e-12)
    for region in ("back", "thigh"):
        assert getattr(got, region).N_N == pytest.approx(getattr(ref, region).N_N, rel=1e-12)
        assert getattr(got, region).friction_utilization == pytest.approx(getattr(ref, region).friction_utilization, rel=1e-12)
        assert float(getattr(got, region).pressure.peak_kPa) == pytest.approx(float(getattr(ref, region).pressure.peak_kPa), rel=1e-12)
