"""Posture angles ↔ generalized coordinates, and the anatomical ranges that bound them.

The map (DESIGN.md) is linear: ``phi3 = alpha``, ``phi1 = alpha + pi - theta_h``,
``phi2 = phi1 + theta_k``, ``phi4 = phi3 + theta_n``, so the same functions convert rates and
accelerations (with ``offset=False``, which drops the constant ``pi``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from transfer_planner.errors import InputError


@dataclass(frozen=True, slots=True)
class AngleRange:
    """Allowed range of one posture angle, degrees."""

    name: str
    low_deg: float
    high_deg: float
    source: str


ANATOMICAL_RANGES: dict[str, AngleRange] = {
    r.name: r
    for r in (
        # Trunk inclination: 0 = lying flat, 90 = upright; a little beyond both for tilted beds.
        AngleRange("alpha", -10.0, 100.0, "task range: lying (0) to upright (90), ±10 margin"),
        AngleRange("theta_h", -30.0, 120.0, "Rajagopal 2016 hip_flexion range; AAOS 0-120"),
        AngleRange("theta_k", 0.0, 135.0, "AAOS-style knee flexion norm 0-135"),
        AngleRange("theta_n", -60.0, 50.0, "cervical flexion ~45-50 (commonly quoted), extension ~60"),
    )
}
"""Anatomical/task ranges of the posture angles (degrees) with their sources."""


def check_posture_deg(alpha_deg, theta_h_deg, theta_k_deg, theta_n_deg) -> None:
    """Raise ``InputError`` if any posture angle (degrees, scalars or arrays) is NaN or out of range."""
    for name, value in zip(ANATOMICAL_RANGES, (alpha_deg, theta_h_deg, theta_k_deg, theta_n_deg)):
        r = ANATOMICAL_RANGES[name]
        v = np.asarray(value, dtype=float)
        bad = ~np.isfinite(v) | (v < r.low_deg) | (v > r.high_deg)
        if np.any(bad):
            worst = v[bad].flat[0] if v.ndim else float(v)
            raise InputError(f"posture.{name}_deg", float(worst), f"anatomical range is [{r.low_deg:g}, {r.high_deg:g}] deg")


def posture_to_q(alpha, theta_h, theta_k, theta_n, x_hip=0.0, z_hip=0.0, *, offset: bool = True) -> np.ndarray:
    """Generalized coordinates from posture angles.

    Parameters
    ----------
    alpha, theta_h, theta_k, theta_n : float or array_like, shape (...)
        Trunk inclination and hip, knee, neck flexion, rad.
    x_hip, z_hip : float or array_like, shape (...)
        Hip position in the patient plane, m.
    offset : bool
        Add the constant ``pi`` of ``phi1`` (positions). Use ``False`` for rates and accelerations.

    Returns
    -------
    q : ndarray, shape (..., 6)
        ``[x_hip, z_hip, phi3, phi1, phi2, phi4]`` (m, m, rad, rad, rad, rad).
    """
    alpha, theta_h, theta_k, theta_n, x_hip, z_hip = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (alpha, theta_h, theta_k, theta_n, x_hip, z_hip))
    )
    phi3 = alpha
    phi1 = alpha - theta_h + (math.pi if offset else 0.0)
    phi2 = phi1 + theta_k
    phi4 = phi3 + theta_n
    return np.stack([x_hip, z_hip, phi3, phi1, phi2, phi4], axis=-1)


def q_to_posture(q, *, offset: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Posture angles ``(alpha, theta_h, theta_k, theta_n)`` in rad from ``q`` of shape (..., 6).

    ``q`` may also be a CasADi 6×1 column (``SX``/``MX``/``DM``); the angles are then CasADi
    scalars built from ``q[2] … q[5]``.
    """
    if type(q).__module__.startswith("casadi"):  # symbolic: index the column, no numpy conversion
        phi3, phi1, phi2, phi4 = q[2], q[3], q[4], q[5]
    else:
        q = np.asarray(q, dtype=float)
        phi3, phi1, phi2, phi4 = q[..., 2], q[..., 3], q[..., 4], q[..., 5]
    theta_h = phi3 - phi1 + (math.pi if offset else 0.0)
    return phi3, theta_h, phi2 - phi1, phi4 - phi3
