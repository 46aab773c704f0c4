"""Timing dynamics: base-travel limits from the mechanics (and, below, robot link dynamics).

The plan is the default scenario's (8 knots, solved once per module, ~2-3 s); the carry posture is
its last knot.

Tolerances (written down, with their reasons):

* base travel: at the returned acceleration the binding row is active to 1e-9 of its limit (the
  bound is a closed-form ratio of float64 evaluations of the same affine loads; the recomputation
  here goes through ``HumanLimits.loads`` at the translated state, a different route to the same
  numbers); 1 % more acceleration must violate that row by at least 0.5 % of its slope·a (affine).
"""

import dataclasses

import numpy as np
import pytest

from transfer_planner.case import prepare_case
from transfer_planner.planning import PlanSettings, problem_from_case, solve
from transfer_planner.scenario import Scenario
from transfer_planner.timing import HumanLimits, plan_path
from transfer_planner.timing.base_travel import BaseTravelStatus, base_travel_limits, travel_state


@pytest.fixture(scope="module")
def planned():
    problem = problem_from_case(prepare_case(Scenario.from_mapping({})), n_knots=8)
    result = solve(problem, PlanSettings(n_starts=1))
    assert result.success, result.message
    opt = result.optimum
    return problem, opt, plan_path(opt), HumanLimits.from_problem(problem, opt.d_back_m, opt.d_thigh_m)


def _row_slack(human, q, qd, qdd, name):
    """Slack of a named human-side limit, recomputed from the loads (N) or the head acceleration (m/s²)."""
    if name == "patient/head_acceleration":
        return human.head_acceleration_m_s2 - np.linalg.norm(human.head_acceleration(q, qd, qdd), axis=-1)
    L = human.loads(q, qd, qdd)
    _, region, kind = name.split("/")
    N, f = L.normal(region), L.friction(region)
    if kind == "normal_min":
        return N - human.N_min_N
    if kind == "pressure":
        return human.force_limit_N[region] - N
    return human.friction_bound * N - np.abs(f)


@pytest.mark.parametrize("head_limit", [None, 20.0])
def test_base_travel_bound_is_exactly_active_and_one_percent_more_violates(planned, head_limit):
    """Default head bound (1 m/s²) binds a pure translation; with a loose one a contact row binds."""
    _, _, path, human = planned
    if head_limit is not None:
        human = dataclasses.replace(human, head_acceleration_m_s2=head_limit)
    q_carry = path.waypoints[-1, path.layout.human]
    res = base_travel_limits(human, q_carry, (1.0, 0.0))
    assert res.success and res.status is BaseTravelStatus.OK, res.message
    assert res.max_acceleration_m_s2 == min(res.forward_m_s2, res.backward_m_s2) > 0
    assert (res.binding == "patient/head_acceleration") == (head_limit is None)
    for a, name in ((res.forward_m_s2, res.binding_forward), (-res.backward_m_s2, res.binding_backward)):
        q, qd, qdd = travel_state(q_carry, res.direction, [0.0, a, 1.01 * a])
        rest, at, beyond = _row_slack(human, q, qd, qdd, name)
        scale = max(abs(rest), 1.0)
        assert abs(at) <= 1e-9 * scale, (name, at)
        assert beyond < -0.005 * rest, (name, beyond)
        # every other row holds at the bound
        for other in res.per_constraint:
            assert _row_slack(human, q[1:2], qd[1:2], qdd[1:2], other)[0] >= -1e-9 * scale, other
    # pure translation: the head accelerates exactly as the base
    q, qd, qdd = travel_state(q_carry, (0.6, 0.8), [1.7])
    np.testing.assert_allclose(human.head_acceleration(q, qd, qdd)[0], [1.7 * 0.6, 1.7 * 0.8], rtol=0, atol=1e-12)


def test_base_travel_infeasible_at_rest_is_a_status(planned):
    problem, opt, path, _ = planned
    heavy = HumanLimits.from_problem(dataclasses.replace(problem, N_min_N=5000.0), opt.d_back_m, opt.d_thigh_m)
    res = base_travel_limits(heavy, path.waypoints[-1, path.layout.human])
    assert not res.success and res.status is BaseTravelStatus.INFEASIBLE_AT_REST
    assert res.binding.endswith("normal_min") and res.max_acceleration_m_s2 == 0.0
