"""``SurrogateHipMoment``: the MLP as a closure of the missing thirteenth equation.

Implements ``transfer_planner.human.closures.HipMomentClosure`` for numpy batches: the features
are built from the model (sex, height, mass, age group) and the query (posture from ``q``,
contacts ``d_b, d_t``, friction ``mu`` — required). A single CasADi query (``q`` a 6×1 symbol) is
also accepted, but inside an NLP call ``build_casadi_function(weights, n_knots)`` directly on a
block of lifted feature columns (one matrix product per layer for all knots).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.human.posture import q_to_posture
from transfer_planner.surrogate.evaluate import casadi_expression, evaluate_numpy
from transfer_planner.surrogate.features import casadi_features, features_from_state
from transfer_planner.surrogate.weights import SurrogateWeights


@dataclass(frozen=True, slots=True)
class SurrogateHipMoment:
    """Hip moment (N·m, flexion sense) predicted by the surrogate MLP.

    Parameters
    ----------
    weights : SurrogateWeights
        E.g. ``load_default_weights()`` or ``load_weights(path)``.
    """

    weights: SurrogateWeights

    def features(self, model: Any, query: Any) -> np.ndarray:
        """Feature rows ``(..., N_FEATURES)`` of a numpy load query."""
        if query.mu is None:
            raise InputError("query.mu", None, "the surrogate needs the friction coefficient mu (> 0)")
        alpha, theta_h, theta_k, theta_n = q_to_posture(query.q)
        return features_from_state(model, alpha, theta_h, theta_k, theta_n, query.d_b, query.d_t, query.mu)

    def hip_moment(self, model: Any, query: Any, affine: Any = None) -> Any:
        """``M_h`` of shape (...) for a numpy batch (or a 1×1 CasADi expression for a symbolic query)."""
        if isinstance(query.q, (ca.SX, ca.MX)):
            if query.mu is None:
                raise InputError("query.mu", None, "the surrogate needs the friction coefficient mu (> 0)")
            X = casadi_features(model, *q_to_posture(query.q), query.d_b, query.d_t, query.mu)
            return casadi_expression(self.weights, X)
        return evaluate_numpy(self.weights, self.features(model, query))
