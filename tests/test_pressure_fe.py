"""FE reference of the padded-forearm contact (coarse meshes only): classic limits and invariants.

Reference solutions are re-derived here, independently of the package:

* Hertz line contact (rigid cylinder on a half-space, plane strain): ``b = sqrt(4 q R/(pi E*))``,
  ``p0 = 2 q/(pi b)``, ``E* = E/(1 - nu²)``;
* Winkler (compressible thin bonded layer, ``nu = 0.3``): ``p(x) = M (delta - x²/2R)/h`` with the
  constrained modulus ``M = E (1-nu)/((1+nu)(1-2nu))``, so ``b = sqrt(2 R delta)``,
  ``p0 = M delta / h``;
* incompressible thin layer bonded to a rigid base, frictionless top (Johnson, Contact Mechanics
  §5.9 kind of lubrication solution): the lateral flow ``Q = -(h³/3G) p'`` and
  ``dQ/dx = -w(x)`` with ``w = delta - x²/2R`` give ``p(x) = G (b² - x²)² / (8 R h³)``,
  ``delta = b²/(6R)``, so ``p0 = E b⁴ / (24 R h³)`` and ``q = 2 E b⁵ / (45 R h³)``.

Tolerances: the issue's acceptance values (Hertz 3 %, thin-layer 5 %, hyperelastic→linear 2 %,
force balance 1e-6). The coarse meshes used here were checked against meshes 2–4× finer
(benchmarks/bench_pressure.py): their own discretization error is below 1 % for these cases,
and the asymptotic (theory) error at the chosen h/b is ~1 % (Winkler) and ~2–3 % (thin layer,
whose correction grows like (h/b)²), so each tolerance leaves margin but fails on a wrong
formula, a wrong modulus (e.g. E instead of M or E*) or a wrong exponent.
"""

import math

import numpy as np
import pytest

from transfer_planner.errors import InputError
from transfer_planner.pressure.fe import FEContactProblem, FELoading, FEMesh, FEStatus, solve_contact


def test_hertz_limit_thick_layer_small_load():
    E, nu, R = 30e3, 0.49, 0.05
    pr = FEContactProblem(pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=0.2, tissue_poisson=nu, material="linear")
    res = solve_contact(pr, FEMesh(n_contact=12, x_fine_m=0.012), FELoading(max_force_N_per_m=12.0, first_step=0.004, max_step=0.012))
    assert res.success
    s = res.steps[-1]
    q = s.force_per_length_N_per_m
    Es = E / (1 - nu**2)
    b = math.sqrt(4 * q * R / (math.pi * Es))
    p0 = 2 * q / (math.pi * b)
    assert b / R < 0.1  # small contact: Hertz's assumptions hold
    assert s.half_width_m < 0.05 * pr.tissue_thickness_m  # thick layer
    assert s.peak_Pa == pytest.approx(p0, rel=0.03)
    assert s.half_width_m == pytest.approx(b, rel=0.05)  # the edge is located to a fraction of an element


def test_thin_incompressible_layer_limit():
    E, R, h = 30e3, 0.06, 0.001
    pr = FEContactProblem(pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=h, tissue_poisson=0.5, material="linear")
    mesh = FEMesh(n_contact=16, x_fine_m=0.02, n_thickness_min=3)
    res = solve_contact(pr, mesh, FELoading(approaches_m=(0.4e-3,), bottom_fraction=1e9))
    s = res.steps[-1]
    q = s.force_per_length_N_per_m
    b = (45 * R * h**3 * q / (2 * E)) ** 0.2  # thin-layer half-width for this load
    assert h / b < 0.09
    assert s.peak_Pa == pytest.approx(E * b**4 / (24 * R * h**3), rel=0.05)
    assert s.indentation_m == pytest.approx(b**2 / (6 * R), rel=0.05)
    # the compressible (Winkler) answer at this approach would be far off: p0 = M delta / h
    assert s.peak_Pa < 0.2 * (E * 1e3) * s.indentation_m / h


def test_thin_compressible_layer_is_winkler():
    E, nu, R, h = 30e3, 0.3, 0.06, 0.001
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    pr = FEContactProblem(pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=h, tissue_poisson=nu, material="linear")
    delta = 0.012**2 / (2 * R)  # b = 12 mm: h/b = 0.08
    res = solve_contact(pr, FEMesh(n_contact=24, x_fine_m=0.02, n_thickness_min=3), FELoading(approaches_m=(delta,), bottom_fraction=1e9))
    s = res.steps[-1]
    assert s.peak_Pa == pytest.approx(M * delta / h, rel=0.05)
    assert s.half_width_m == pytest.approx(math.sqrt(2 * R * delta), rel=0.05)
    q = s.force_per_length_N_per_m
    assert q == pytest.approx(M / h * 2 * math.sqrt(2 * R * delta) ** 3 / (3 * R), rel=0.05)


@pytest.mark.parametrize("cover_m", [0.0, 0.008])
def test_force_balance_and_profile_integral(cover_m):
    pr = FEContactProblem(pad_radius_m=0.06, tissue_modulus_Pa=30e3, tissue_thickness_m=0.02, cover_thickness_m=cover_m, cover_modulus_Pa=150e3)
    res = solve_contact(pr, FEMesh(n_contact=10), FELoading(max_force_N_per_m=800.0))
    assert res.success and len(res.steps) >= 5
    node_spacing = 1.02 * pr.pad_radius_m / 10 / 2
    for s in res.steps:
        # contact tractions integrated over the surface vs the reaction on the bone
        assert s.force_balance < 1e-6
        # the reported profile integrates to the load to within its sampling: a trapezoid over
        # >= 6 nodes (rigid pad) or quadrature points (cover) is within 4 % of the integral
        if s.half_width_m > 6 * node_spacing:
            assert s.profile_integral_N_per_m == pytest.approx(s.force_per_length_N_per_m, rel=0.04)
    # pressure and width grow with the load
    assert np.all(np.diff(res.column("peak_Pa")) > 0)
    assert np.all(np.diff(res.column("force_per_length_N_per_m")) > 0)


def test_hyperelastic_tends_to_linear_at_small_load():
    kw = dict(pad_radius_m=0.06, tissue_modulus_Pa=30e3, tissue_thickness_m=0.02)
    sched = FELoading(approaches_m=(0.1e-3, 0.2e-3, 0.4e-3))
    mesh = FEMesh(n_contact=12, x_fine_m=0.02)
    nh = solve_contact(FEContactProblem(**kw, material="neo_hookean"), mesh, sched)
    lin = solve_contact(FEContactProblem(**kw, material="linear"), mesh, sched)
    a, b = nh.steps[0], lin.steps[0]
    assert a.indentation_m / kw["tissue_thickness_m"] < 0.01  # small strain
    assert a.force_per_length_N_per_m == pytest.approx(b.force_per_length_N_per_m, rel=0.02)
    assert a.peak_Pa == pytest.approx(b.peak_Pa, rel=0.02)
    # and they separate at large strain (finite strain matters): checked at 40 % compression in the bench


def test_named_limit_states():
    pr = FEContactProblem(pad_radius_m=0.06, tissue_modulus_Pa=30e3, tissue_thickness_m=0.01)
    res = solve_contact(pr, FEMesh(n_contact=8), FELoading(bottom_fraction=0.15))
    assert res.status is FEStatus.BOTTOMED_OUT
    q = res.column("force_per_length_N_per_m")
    assert q[-2] <= res.bottom_force_N_per_m <= q[-1]
    assert math.isnan(res.wrap_force_N_per_m)
    thick = FEContactProblem(pad_radius_m=0.03, tissue_modulus_Pa=30e3, tissue_thickness_m=0.09)
    res = solve_contact(thick, FEMesh(n_contact=8), FELoading(wrap_fraction=0.4))
    assert res.status is FEStatus.WRAP_AROUND
    assert res.steps[-1].half_width_m >= 0.4 * 0.03 > res.steps[-2].half_width_m


def test_surface_instability_is_a_named_end_state():
    # thin tissue (h/R 0.16) under a soft Winkler cover (Lambda 0.5): the smooth branch ends where
    # a surface element's volume ratio collapses within one load step (J ~ 1 +- 0.05 on the
    # branch for nu 0.49 at these pressures); the run stops there with the last stable force
    R, E, h = 0.06, 30e3, 0.0096
    pr = FEContactProblem(pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=h, cover_thickness_m=0.006, cover_modulus_Pa=E * 0.006 / (0.5 * R))
    res = solve_contact(pr, FEMesh(n_contact=12), FELoading(max_force_N_per_m=25 * E * R, bottom_fraction=0.4))
    assert res.status is FEStatus.UNSTABLE and res.success
    J = res.column("min_J")
    assert J[-1] < J[-2] - 0.1
    assert np.all(J[:-1] > 0.85)  # smooth branch before it
    assert res.unstable_force_N_per_m == res.steps[-2].force_per_length_N_per_m
    assert res.steps[-1].indentation_m < 0.35 * h and res.steps[-1].half_width_m < 0.9 * R  # before either geometric limit
    assert 0.0 < 1.0 - res.steps[-2].min_stretch < 0.5


def test_layer_cover_of_the_tissue_material_is_a_thicker_tissue_layer():
    # a "layer" cover with the tissue's own modulus and Poisson ratio, bonded on the tissue, is the
    # same body as a tissue layer of thickness h + t_c under the rigid core (radius R - t_c): the
    # same load curve to the discretization error (coarse meshes of different y-grading: 1 %)
    R, E, h, t = 0.06, 30e3, 0.02, 0.008
    kw = dict(tissue_modulus_Pa=E, tissue_poisson=0.49)
    layer = FEContactProblem(pad_radius_m=R, tissue_thickness_m=h, cover_thickness_m=t, cover_modulus_Pa=E, cover_poisson=0.49, cover_model="layer", **kw)
    plain = FEContactProblem(pad_radius_m=R - t, tissue_thickness_m=h + t, **kw)
    sched = FELoading(approaches_m=(1e-3, 2e-3, 4e-3))
    a = solve_contact(layer, FEMesh(n_contact=10, x_fine_m=1.02 * (R - t)), sched)
    b = solve_contact(plain, FEMesh(n_contact=10), sched)
    assert a.success and b.success and len(a.steps) == len(b.steps) == 3
    for sa, sb in zip(a.steps, b.steps):
        assert sa.force_balance < 1e-6
        assert sa.force_per_length_N_per_m == pytest.approx(sb.force_per_length_N_per_m, rel=0.01)
        assert sa.peak_Pa == pytest.approx(sb.peak_Pa, rel=0.01)
        # the pressure reaching the tissue is spread by the layer above it, and carries the load
        assert 0.3 * sa.peak_Pa < sa.tissue_peak_Pa < sa.peak_Pa
        # indentation is measured at the tissue surface (below the layer): less than the approach
        assert 0.0 < sa.indentation_m < sa.approach_m


def test_centre_mesh_zone():
    from transfer_planner.pressure.fe import build_mesh

    pr = FEContactProblem(pad_radius_m=0.06, tissue_modulus_Pa=30e3, tissue_thickness_m=0.02)
    m = build_mesh(pr, FEMesh(n_contact=24, n_centre=30))
    xs = np.unique(m.p[0])
    dx = np.diff(xs)
    assert np.allclose(dx[xs[:-1] < 0.3 * 0.06 - 1e-12], 0.3 * 0.06 / 30)  # centre zone: R/100
    outer = dx[(xs[:-1] >= 0.3 * 0.06 - 1e-12) & (xs[1:] <= 1.02 * 0.06 + 1e-12)]
    assert np.allclose(outer, outer[0]) and outer[0] == pytest.approx(1.02 * 0.06 / 24, rel=0.05)
    with pytest.raises(InputError, match="x_centre_m"):
        build_mesh(pr, FEMesh(n_contact=24, n_centre=30, x_centre_m=0.1))


def test_bad_input():
    with pytest.raises(InputError, match="tissue_poisson"):
        FEContactProblem(pad_radius_m=0.06, tissue_modulus_Pa=30e3, tissue_thickness_m=0.02, tissue_poisson=0.6)
    with pytest.raises(InputError, match="material"):
        FEContactProblem(pad_radius_m=0.06, tissue_modulus_Pa=30e3, tissue_thickness_m=0.02, material="ogden")


def test_cli_bad_flag_exits_2_and_writes_nothing(tmp_path, capsys):
    from transfer_planner.cli import main

    out = tmp_path / "cases"
    assert main(["pressure-fe", "--out", str(out), "--grid", "none", "--heldout", "0", "--heldout-point", "9,0"]) == 2
    assert "--heldout-point" in capsys.readouterr().err
    assert not out.exists()
