"""Patient-plane geometry of a knot, written once for numpy and CasADi.

Posture → generalized coordinates (``human.posture`` map), contact points
``p = p_hip + d u + e n`` and outward (posterior) normals ``n3 = (sin phi3, -cos phi3)``,
``n1 = (-sin phi1, cos phi1)`` (DESIGN.md conventions), and the pad-axis targets ``p + R n``
(DESIGN.md "Pad geometry"). ``lib`` is ``numpy`` or ``casadi``.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np


def knot_q(alpha, theta_h, theta_k, theta_n, x_hip, z_hip, *, lib=np):
    """``q = [x_hip, z_hip, phi3, phi1, phi2, phi4]`` (CasADi column or a list for numpy)."""
    phi3 = alpha
    phi1 = alpha + math.pi - theta_h
    entries = [x_hip, z_hip, phi3, phi1, phi1 + theta_k, alpha + theta_n]
    return ca.vertcat(*entries) if lib is ca else entries


def contact_geometry(human, phi3, phi1, x_hip, z_hip, d_b, d_t, *, lib=np):
    """Contact points and outward unit normals in the patient plane.

    Returns
    -------
    dict
        ``{"back": ((x, z), (n_x, n_z)), "thigh": (...)}``, m and unit vectors.
    """
    c3, s3, c1, s1 = lib.cos(phi3), lib.sin(phi3), lib.cos(phi1), lib.sin(phi1)
    e_b, e_t = human.surfaces.e_back_m, human.surfaces.e_thigh_m
    n3, n1 = (s3, -c3), (-s1, c1)
    back = (x_hip + d_b * c3 + e_b * n3[0], z_hip + d_b * s3 + e_b * n3[1])
    thigh = (x_hip + d_t * c1 + e_t * n1[0], z_hip + d_t * s1 + e_t * n1[1])
    return {"back": (back, n3), "thigh": (thigh, n1)}


def dead_point_hip_rad(human, d_b, d_t, *, lib=np):
    """Hip flexion at which the hip and both contact points are collinear, rad.

    ``theta_c = atan(e_b / d_b) + atan(e_t / d_t)``: the lever arms ``r_b = d_b u3 + e_b n3`` and
    ``r_t = d_t u1 + e_t n1`` point at ``phi3 - atan(e_b/d_b)`` and ``phi1 + atan(e_t/d_t)``, so the
    angle between them is ``pi - theta_h + theta_c`` (``phi1 = phi3 + pi - theta_h``). It depends on
    the contacts only, not on ``alpha``, ``theta_k``, ``theta_n`` or the hip position.
    """
    s = human.surfaces
    return lib.arctan2(s.e_back_m, d_b) + lib.arctan2(s.e_thigh_m, d_t) if lib is np else (
        ca.atan2(s.e_back_m, d_b) + ca.atan2(s.e_thigh_m, d_t))


def signed_support(human, theta_h, d_b, d_t, *, lib=np):
    """Signed support conditioning ``(r_b × r_t) / (|r_b| |r_t|) = sin(theta_h - theta_c)`` (1).

    Its absolute value is ``mechanics.support_conditioning``; the sign tells on which side of the
    collinear (dead-point) configuration ``theta_h = theta_c`` (``dead_point_hip_rad``) a posture is:
    negative below it (e.g. lying flat), positive above it (a flexed carry).
    """
    return lib.sin(theta_h - dead_point_hip_rad(human, d_b, d_t, lib=lib))
