"""Units, constants, frame and sign conventions, and the tolerance table.

Everything inside the package is SI (m, kg, s, rad, N, N·m, Pa). Names at I/O boundaries carry a
unit suffix (``height_m``, ``pressure_kPa``). The sign conventions are those of DESIGN.md:

* patient sagittal plane: ``x`` horizontal from the feet towards the head side, ``z`` up,
  gravity ``(0, -G)``;
* links 1 thigh (hip→knee), 2 shank+foot (knee→ankle), 3 upper body (hip→neck),
  4 head-neck (neck→vertex); absolute angles ``phi_i`` counter-clockwise from ``+x``;
* posture: ``phi3 = alpha``, ``phi1 = alpha + pi - theta_h``, ``phi2 = phi1 + theta_k``,
  ``phi4 = phi3 + theta_n``; generalized coordinates ``q = [x_hip, z_hip, phi3, phi1, phi2, phi4]``;
* planar moments and cross products are counter-clockwise positive (from ``+x`` towards ``+z``);
  joint moments are reported in the flexion sense.
"""

from __future__ import annotations

G = 9.81
"""Gravitational acceleration, m/s²."""

MMHG_PER_PA = 1.0 / 133.322387415
"""Millimetres of mercury per pascal."""

LINKS = ("thigh", "shank", "upper_body", "head")
"""Link order of the four-link human (index 0 = link 1 of DESIGN.md)."""

Q_NAMES = ("x_hip", "z_hip", "phi3", "phi1", "phi2", "phi4")
"""Order of the generalized coordinates q (m, m, rad, rad, rad, rad)."""

POSTURE_NAMES = ("alpha", "theta_h", "theta_k", "theta_n")
"""User-facing posture angles (trunk inclination, hip, knee, neck flexion), radians inside."""

# Tolerance table (cited by the tests; see tests/README.md for the reasoning).
TOL_TWIN = 1e-9
"""Package mechanics vs the independent re-derivation in the tests (float64, same model)."""
TOL_CASADI_NUMPY = 1e-10
"""CasADi function vs numpy evaluation of the same formulation."""
TOL_FD_RTOL = 1e-6
"""Jacobian vs central finite differences (step 1e-6 in SI units), relative."""
