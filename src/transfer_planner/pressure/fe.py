"""Finite-element reference: padded forearm pressed into a soft-tissue layer bonded to bone.

Model (plane strain, the sagittal cross-section under the forearm; half-domain ``x >= 0`` by
symmetry):

* **Tissue**: a layer ``0 <= y <= h`` of width ``W`` (``x``), bonded to a rigid base (bone) at
  ``y = 0``, symmetry ``u_x = 0`` at ``x = 0``, traction-free at ``x = W`` and outside the contact.
  Nearly incompressible, either neo-Hookean at finite strain (default) or linear elastic (its
  small-strain limit), see :mod:`.fe_material`. Locking-free mixed u–p elements: Taylor–Hood
  Q2 displacement / Q1 continuous pressure (LBB-stable, also at ``nu = 0.5``) from scikit-fem.
* **Forearm**: a rigid core with a compliant cover; its outer surface is the exact circle of
  radius ``R`` (not Hertz's parabola), centre ``(0, h + R - delta)``, displacement-controlled by
  the approach ``delta``.
* **Cover**: modelled as a Winkler layer on the core: the cover compression at a point equals the
  radial overlap ``d = R - |y - c|`` of the tissue surface point ``y`` with the undeformed outer
  circle, and the contact pressure is ``p = (E_c / t_c) · max(d, 0)`` acting radially (uniaxial
  compression of a foam with Poisson ratio ~0, frictionless). Without a cover (``t_c = 0``) the
  contact with the rigid circle ``d <= 0`` is enforced by an **augmented Lagrangian**: one
  multiplier per surface node (Uzawa updates, penetration below ``1e-4`` of the approach; one
  per node rather than per quadrature point, so the constraint is not over-determined), the
  pressure field being their quadratic interpolant. Either way the contact zone is found by
  the solver, never prescribed. (Validated by the Winkler check in the benchmark: a bonded
  nu = 0 elastic cover layer against the Winkler law, peak within 0.6-3.2 %, half-width
  6-15 % narrower for b/t_c = 1-6.) ``cover_model="layer"`` instead makes the cover its own
  neo-Hookean body (flat on the tissue, bonded to it, pressed by the rigid core of radius
  R - t_c, augmented Lagrangian), to check the Winkler conversion of a silicone cover.
* **Contact tractions** are integrated over the deformed tissue surface with 10 Gauss points
  per quadratic surface edge; the pressure profile is reported at those points (cover) or at
  the surface nodes (rigid pad).
* ``material="linear"`` is the small-strain, small-displacement limit: linear elasticity and
  the contact overlap measured vertically at the reference abscissa.
* **Newton** with a consistent tangent (material, pressure coupling and contact), backtracking
  line search and load-step cutting; converged to a residual of ``1e-10`` of the load.

Named end states (reported with the force per unit length at which they start, interpolated
between load steps): ``WRAP_AROUND`` when the contact half-width reaches ``wrap_fraction · R``
(the contact arc approaching the pad's equator; a wider contact is impossible for a round forearm
and is never extrapolated) and ``BOTTOMED_OUT`` when the tissue under the centre is compressed
by ``bottom_fraction`` (default 35 %) of its thickness (squeezed onto the bone: beyond that the
neo-Hookean law with the small-strain modulus is not calibrated — real tissue stiffens strongly,
data/tissue/README.md). ``UNSTABLE`` when the solution leaves its smooth equilibrium branch: the
smallest volume ratio J of the tissue collapses within one load step (by more than
``instability_drop``) as a surface element under the contact buckles. It happens in thin tissue
under a compliant (Winkler) cover from a load group q/(E R) ~ 0.4 on (h/R <= 0.32, Lambda >= 0.05),
well before 0.35 h, and on a rigid pad near 0.35 h; the onset load moves by up to a third with the
mesh (an imperfection-sensitive bifurcation without an intrinsic length) while the solution before
it is mesh-converged to 0.2 % (benchmarks/bench_pressure.py). The run stops there and reports the
last stable force as the onset (``unstable_force_N_per_m``); the step after it is kept for the record.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, ElementQuad1, ElementQuad2, ElementVector, MeshQuad

from transfer_planner.errors import InputError, check_range
from transfer_planner.pressure.fe_material import _deformation, lame_from_young, linear_elastic, neo_hookean, neo_hookean_pressure_tangent

MATERIALS = ("neo_hookean", "linear")


class FEStatus(str, Enum):
    """How a displacement-controlled FE run ended."""

    MAX_FORCE = "max_force"  # reached the requested force per unit length
    WRAP_AROUND = "wrap_around"  # contact half-width reached wrap_fraction · R
    BOTTOMED_OUT = "bottomed_out"  # tissue compressed by bottom_fraction of its thickness
    MAX_APPROACH = "max_approach"  # reached the requested approach (explicit schedule)
    UNSTABLE = "unstable"  # the solution left the smooth equilibrium branch (surface instability)
    NOT_CONVERGED = "not_converged"  # Newton failed even after step cutting


@dataclass(frozen=True, slots=True, kw_only=True)
class FEContactProblem:
    """Geometry and materials of one padded-forearm / tissue contact (SI).

    Parameters
    ----------
    pad_radius_m : outer radius R of the padded forearm (cover surface), m
    cover_thickness_m : cover thickness t_c, m (0 = rigid pad)
    cover_modulus_Pa : cover compressive modulus E_c, Pa (Winkler stiffness E_c / t_c)
    tissue_modulus_Pa : tissue small-strain Young's modulus E, Pa
    tissue_thickness_m : tissue thickness h over bone, m
    tissue_poisson : tissue Poisson ratio (0 <= nu <= 0.5; 0.5 = incompressible)
    material : "neo_hookean" (finite strain) or "linear" (small strain)
    cover_model : "winkler" (default: the cover as a Winkler layer on the core, stiffness
        E_c / t_c) or "layer": the cover as its own elastic body (neo-Hookean, Young's modulus
        ``cover_modulus_Pa``, Poisson ``cover_poisson``) laid on the tissue and pressed by the
        rigid core (radius R - t_c), frictionless. A check of the Winkler conversion, with two
        approximations: the cover is flat instead of wrapped round the core, and bonded to the
        tissue and frictionless on the core instead of the reverse (for the cover itself one
        face bonded and one free either way)
    cover_poisson : Poisson ratio of a "layer" cover
    """

    pad_radius_m: float
    tissue_modulus_Pa: float
    tissue_thickness_m: float
    cover_thickness_m: float = 0.0
    cover_modulus_Pa: float = 200e3
    tissue_poisson: float = 0.49
    material: str = "neo_hookean"
    cover_model: str = "winkler"
    cover_poisson: float = 0.49

    def __post_init__(self) -> None:
        check_range("pad_radius_m", self.pad_radius_m, 1e-3, 1.0, "m")
        check_range("tissue_modulus_Pa", self.tissue_modulus_Pa, 1.0, 1e9, "Pa")
        check_range("tissue_thickness_m", self.tissue_thickness_m, 1e-4, 2.0, "m")
        check_range("cover_thickness_m", self.cover_thickness_m, 0.0, 0.5 * self.pad_radius_m, "m")
        check_range("cover_modulus_Pa", self.cover_modulus_Pa, 1.0, 1e10, "Pa")
        check_range("tissue_poisson", self.tissue_poisson, 0.0, 0.5)
        if self.material not in MATERIALS:
            raise InputError("material", self.material, f"one of {', '.join(MATERIALS)}")
        if self.cover_model not in ("winkler", "layer"):
            raise InputError("cover_model", self.cover_model, "winkler or layer")
        check_range("cover_poisson", self.cover_poisson, 0.0, 0.5)
        if self.layered_cover and self.material != "neo_hookean":
            raise InputError("material", self.material, "neo_hookean with cover_model layer")

    @property
    def layered_cover(self) -> bool:
        """The cover is its own elastic body (``cover_model == "layer"`` and a cover)."""
        return self.cover_model == "layer" and self.cover_thickness_m > 0.0

    @property
    def top_m(self) -> float:
        """Height of the top surface the pad touches above the bone, m."""
        return self.tissue_thickness_m + (self.cover_thickness_m if self.layered_cover else 0.0)

    @property
    def contact_radius_m(self) -> float:
        """Radius of the rigid circle in contact: the pad (Winkler cover) or its core (layer cover)."""
        return self.pad_radius_m - (self.cover_thickness_m if self.layered_cover else 0.0)

    @property
    def cover_stiffness_Pa_per_m(self) -> float:
        """Winkler stiffness of the cover, Pa/m (inf without a cover)."""
        return math.inf if self.cover_thickness_m == 0.0 else self.cover_modulus_Pa / self.cover_thickness_m


@dataclass(frozen=True, slots=True, kw_only=True)
class FEMesh:
    """Mesh controls of the half-domain.

    Parameters
    ----------
    n_contact : Q2 elements across the fine zone ``0 <= x <= x_fine`` (uniform)
    x_fine_m : width of the fine zone, m (default 1.02 R: the widest contact the pad allows)
    growth : size ratio of neighbouring elements outside the fine zone and through the thickness
    n_thickness_min : at least this many elements through the thickness
    width_m : half-width W of the domain, m (default x_fine + 4 h, at least 3 R)
    subdivide : split every element into ``subdivide × subdivide`` (uniform refinement)
    n_centre : if > 0, the part ``0 <= x <= x_centre`` of the fine zone gets its own ``n_centre``
        uniform elements and the rest of the fine zone keeps the element size of ``n_contact``
        (a rigid pad's contact edge is resolved to about a node; small contacts need smaller
        elements, see the half-width study in benchmarks/bench_pressure.py)
    x_centre_m : width of that centre zone, m (default 0.3 R)
    """

    n_contact: int = 24
    x_fine_m: float | None = None
    growth: float = 1.3
    n_thickness_min: int = 6
    width_m: float | None = None
    subdivide: int = 1
    n_centre: int = 0
    x_centre_m: float | None = None

    def __post_init__(self) -> None:
        check_range("n_contact", self.n_contact, 2, 2000)
        check_range("n_centre", self.n_centre, 0, 2000)
        check_range("growth", self.growth, 1.0, 3.0)
        check_range("n_thickness_min", self.n_thickness_min, 1, 1000)
        check_range("subdivide", self.subdivide, 1, 16)


@dataclass(frozen=True, slots=True, kw_only=True)
class FELoading:
    """Displacement-controlled load stepping.

    Parameters
    ----------
    max_force_N_per_m : stop once the force per unit length exceeds this, N/m
    approaches_m : explicit approach schedule (m); if given, the adaptive schedule is not used
    first_step : first approach increment as a fraction of the approach scale
        ``min(h, R) + E_t t_c / E_c`` (tissue plus cover compliance length)
    max_step : largest approach increment as a fraction of that scale
    step_growth : growth factor of the increment after each step
    wrap_fraction : WRAP_AROUND once the half-width reaches this fraction of R
    bottom_fraction : BOTTOMED_OUT once the centre indentation reaches this fraction of h
    max_steps : hard limit on the number of load steps
    instability_drop : UNSTABLE once the smallest volume ratio J of the tissue falls by more
        than this in one load step (on the smooth branch it changes by < 0.03 per step; a
        surface instability collapses a surface element within one step)
    """

    max_force_N_per_m: float = 6000.0
    approaches_m: tuple[float, ...] | None = None
    first_step: float = 0.004
    max_step: float = 0.04
    step_growth: float = 1.35
    wrap_fraction: float = 0.9
    bottom_fraction: float = 0.35
    max_steps: int = 120
    instability_drop: float = 0.1


@dataclass(frozen=True, slots=True)
class FEStep:
    """One converged load step (per unit length of contact; half-domain results mirrored).

    ``profile_x_m`` (n,) / ``profile_p_Pa`` (n,): contact pressure at the surface quadrature
    points (deformed ``x``, ``x >= 0``). ``indentation_m`` is the downward displacement of the
    tissue surface at the centre; ``approach_m`` that of the forearm core (adds the cover
    compression). ``force_balance`` = |contact force - bone reaction| / contact force.
    ``min_J`` / ``min_stretch``: smallest volume ratio and smallest principal stretch of the
    tissue over its quadrature points (``1 - min_stretch`` is the largest compressive strain).
    ``tissue_peak_Pa``: the pressure on the tissue at the centre (= ``peak_Pa`` unless the cover
    is its own layer: then the normal stress at the cover/tissue interface, extrapolated from the
    tissue element under the centre, while ``peak_Pa`` is the pressure on the core).
    """

    approach_m: float
    force_per_length_N_per_m: float
    base_reaction_N_per_m: float
    peak_Pa: float
    mean_Pa: float
    half_width_m: float
    indentation_m: float
    cover_compression_m: float
    max_penetration_m: float
    min_J: float
    newton_iterations: int
    min_stretch: float
    tissue_peak_Pa: float
    profile_x_m: np.ndarray = field(repr=False)
    profile_p_Pa: np.ndarray = field(repr=False)

    @property
    def force_balance(self) -> float:
        q = self.force_per_length_N_per_m
        return abs(q - self.base_reaction_N_per_m) / q if q > 0 else 0.0

    @property
    def profile_integral_N_per_m(self) -> float:
        """``2 ∫ p dx`` over the reported profile (trapezoid on the quadrature points)."""
        x, p = self.profile_x_m, self.profile_p_Pa
        return float(2.0 * np.trapezoid(p, x) + 2.0 * p[0] * x[0]) if len(x) else 0.0


@dataclass(frozen=True, slots=True)
class FEContactResult:
    """Load curve of one FE run: the converged steps, the end state and the named limits."""

    success: bool
    status: FEStatus
    message: str
    problem: FEContactProblem
    mesh: FEMesh
    steps: tuple[FEStep, ...]
    wrap_force_N_per_m: float  # force at which WRAP_AROUND starts (nan: not reached)
    bottom_force_N_per_m: float  # force at which BOTTOMED_OUT starts (nan: not reached)
    unstable_force_N_per_m: float  # force of the last step on the smooth branch before UNSTABLE (nan: stable)
    n_dofs: int
    wall_time_s: float

    def column(self, name: str) -> np.ndarray:
        """One scalar of every step as an array (e.g. ``"peak_Pa"``)."""
        return np.array([getattr(s, name) for s in self.steps], dtype=float)

    def at_force(self, q_N_per_m: float, name: str) -> float:
        """Quantity ``name`` at force per unit length ``q`` by monotone interpolation in log-log."""
        from scipy.interpolate import PchipInterpolator

        q = self.column("force_per_length_N_per_m")
        y = self.column(name)
        ok = (q > 0) & (y > 0)
        if not (q[ok].min() <= q_N_per_m <= q[ok].max()):
            raise InputError("q_N_per_m", q_N_per_m, f"inside the computed load range [{q[ok].min():.4g}, {q[ok].max():.4g}] N/m")
        return float(np.exp(PchipInterpolator(np.log(q[ok]), np.log(y[ok]))(math.log(q_N_per_m))))


# ----------------------------------------------------------------------------------------------
# discretization


def _graded(start: float, stop: float, h0: float, growth: float) -> np.ndarray:
    """Points from ``start`` to ``stop`` with sizes h0, h0·g, h0·g², … (last interval stretched)."""
    pts = [start]
    h = h0
    while pts[-1] + h < stop - 0.5 * h:
        pts.append(pts[-1] + h)
        h *= growth
    pts.append(stop)
    return np.array(pts)


def _subdivide(x: np.ndarray, k: int) -> np.ndarray:
    """Split every interval of ``x`` into ``k`` equal parts."""
    if k == 1:
        return x
    t = np.linspace(0.0, 1.0, k + 1)[:-1]
    return np.append((x[:-1, None] + np.diff(x)[:, None] * t[None, :]).ravel(), x[-1])


def build_mesh(problem: FEContactProblem, mesh: FEMesh) -> MeshQuad:
    """Tensor-product quadrilateral mesh of the half-domain, fine under the pad and near the top."""
    R, h = problem.pad_radius_m, problem.tissue_thickness_m
    x_fine = mesh.x_fine_m if mesh.x_fine_m is not None else 1.02 * R
    dx = x_fine / mesh.n_contact
    W = mesh.width_m if mesh.width_m is not None else max(x_fine + 4.0 * h, 3.0 * R)
    if W <= x_fine:
        raise InputError("width_m", W, f"must exceed the fine zone {x_fine:g} m")
    if mesh.n_centre > 0:
        xc = mesh.x_centre_m if mesh.x_centre_m is not None else 0.3 * R
        if not 0.0 < xc < x_fine:
            raise InputError("x_centre_m", xc, f"inside the fine zone (0, {x_fine:g}) m")
        n_out = max(1, round((x_fine - xc) / dx))
        fine = np.concatenate([np.linspace(0.0, xc, mesh.n_centre + 1), np.linspace(xc, x_fine, n_out + 1)[1:]])
    else:
        fine = np.linspace(0.0, x_fine, mesh.n_contact + 1)
    xs = np.concatenate([fine, _graded(x_fine, W, dx * mesh.growth, mesh.growth)[1:]])
    dy0 = min(float(np.min(np.diff(fine))), h / mesh.n_thickness_min)
    ys = h - _graded(0.0, h, dy0, mesh.growth)[::-1]
    # cap the largest element through the thickness at h / n_thickness_min
    while np.max(np.diff(ys)) > h / mesh.n_thickness_min * 1.0001:
        i = int(np.argmax(np.diff(ys)))
        ys = np.insert(ys, i + 1, 0.5 * (ys[i] + ys[i + 1]))
    ys[0], ys[-1] = 0.0, h
    if problem.layered_cover:  # the cover layer on top: uniform, elements no thicker than the top tissue row
        t = problem.cover_thickness_m
        n_c = max(4, math.ceil(t / max(ys[-1] - ys[-2], 1e-12)))
        ys = np.concatenate([ys, np.linspace(h, h + t, n_c + 1)[1:]])
    xs = np.asarray(_subdivide(xs, mesh.subdivide))
    ys = np.asarray(_subdivide(ys, mesh.subdivide))
    return MeshQuad.init_tensor(xs, ys)


_GAUSS_N = 10
_XI, _WG = np.polynomial.legendre.leggauss(_GAUSS_N)
# quadratic Lagrange shape functions on [-1, 1] with nodes -1, 0, 1 (values and derivatives)
_NS = np.stack([0.5 * _XI * (_XI - 1.0), 1.0 - _XI**2, 0.5 * _XI * (_XI + 1.0)])  # (3, ng)
_DNS = np.stack([_XI - 0.5, -2.0 * _XI, _XI + 0.5])  # (3, ng)


class _Discretization:
    """Bases, dof maps and the contact surface of one mesh (solver state lives in the solver)."""

    def __init__(self, problem: FEContactProblem, mesh_spec: FEMesh):
        m = build_mesh(problem, mesh_spec)
        self.mesh = m
        self.bu = Basis(m, ElementVector(ElementQuad2()), intorder=4)
        self.bp = Basis(m, ElementQuad1(), intorder=4)
        self.Nu, self.Np = self.bu.N, self.bp.N
        bu = self.bu
        comp = np.empty(self.Nu, dtype=int)
        for dofs in (bu.nodal_dofs, bu.facet_dofs, bu.interior_dofs):
            comp[dofs[0]] = 0
            comp[dofs[1]] = 1
        self.comp = comp
        loc = bu.doflocs
        h = problem.top_m
        tol = 1e-9 * h
        fixed = (loc[1] < tol) | ((comp == 0) & (loc[0] < tol))
        self.bottom_y = np.flatnonzero((loc[1] < tol) & (comp == 1))
        self.free = np.flatnonzero(~fixed)
        self.free_all = np.concatenate([self.free, self.Nu + np.arange(self.Np)])
        # surface chain: vertex, midpoint, vertex, ... ordered by x
        p = m.p
        top_facets = np.flatnonzero(np.all(np.abs(p[1, m.facets] - h) < tol, axis=0))
        xm = p[0, m.facets[:, top_facets]].mean(axis=0)
        top_facets = top_facets[np.argsort(xm)]
        verts = []
        mids = []
        for f in top_facets:
            a, b = m.facets[:, f]
            if p[0, a] > p[0, b]:
                a, b = b, a
            if not verts:
                verts.append(a)
            verts.append(b)
            mids.append(f)
        verts = np.array(verts)
        mids = np.array(mids)
        n_edges = len(mids)
        sx = np.empty(2 * n_edges + 1, dtype=int)
        sy = np.empty(2 * n_edges + 1, dtype=int)
        sx[0::2], sy[0::2] = bu.nodal_dofs[0, verts], bu.nodal_dofs[1, verts]
        sx[1::2], sy[1::2] = bu.facet_dofs[0, mids], bu.facet_dofs[1, mids]
        assert np.allclose(loc[1, sy], h) and np.all(np.diff(loc[0, sx]) > 0)
        self.sx, self.sy = sx, sy
        self.s_X = np.stack([loc[0, sx], loc[1, sy]], axis=-1)  # (ns, 2) reference positions
        self.edges = np.stack([np.arange(0, 2 * n_edges, 2), np.arange(1, 2 * n_edges + 1, 2), np.arange(2, 2 * n_edges + 2, 2)], axis=1)
        self.centre_y_dof = sy[0]
        # the tissue surface at the centre (below a layer cover: the cover/tissue interface)
        ht = problem.tissue_thickness_m
        self.tissue_centre_y_dof = int(np.flatnonzero((comp == 1) & (np.abs(loc[0]) < tol) & (np.abs(loc[1] - ht) < tol))[0])
        yc = m.p[1, m.t].mean(axis=0)
        self.cover_elements = yc > ht if problem.layered_cover else np.zeros(m.t.shape[1], dtype=bool)
        below = np.flatnonzero(~self.cover_elements & (m.p[1, m.t].max(axis=0) > ht - tol))
        self.interface_element = int(below[np.argmin(m.p[0, m.t[:, below]].min(axis=0))])  # tissue element under the centre
        self.xq_interface = np.asarray(self.bu.mapping.F(self.bu.X))[:, self.interface_element, :]  # (2, nq)
        self.dx_contact = float(np.min(np.diff(self.s_X[0::2, 0])))  # smallest surface element
        # element quantities on the reference configuration
        self.G = np.stack([bu.basis[a][0].grad for a in range(bu.Nbfun)])  # (18, 2, 2, ne, nq)
        self.Phi = np.stack([self.bp.basis[a][0].value for a in range(self.bp.Nbfun)])  # (4, ne, nq)
        self.dxq = bu.dx  # (ne, nq)
        self.edofs_u = bu.element_dofs  # (18, ne)
        self.edofs_p = self.bp.element_dofs + self.Nu  # (4, ne)
        edofs = np.concatenate([self.edofs_u, self.edofs_p])  # (22, ne)
        nl = edofs.shape[0]
        self.rows = np.broadcast_to(edofs.T[:, :, None], (edofs.shape[1], nl, nl)).ravel()
        self.cols = np.broadcast_to(edofs.T[:, None, :], (edofs.shape[1], nl, nl)).ravel()
        self.edofs = edofs


# ----------------------------------------------------------------------------------------------
# assembly


def _assemble_bulk(d: _Discretization, problem: FEContactProblem, U: np.ndarray, Pp: np.ndarray):
    """Residual (Nu+Np,) and tangent (CSR) of the tissue (and a layer cover), no contact."""
    mu, inv_kappa = lame_from_young(problem.tissue_modulus_Pa, problem.tissue_poisson)
    if problem.layered_cover:  # per-element moduli, shape (ne, 1)
        mu_c, ik_c = lame_from_young(problem.cover_modulus_Pa, problem.cover_poisson)
        mu = np.where(d.cover_elements, mu_c, mu)[:, None]
        inv_kappa = np.where(d.cover_elements, ik_c, inv_kappa)[:, None]
    ue = U[d.edofs_u]  # (18, ne)
    pe = Pp[d.edofs_p - d.Nu]  # (4, ne)
    gu = np.einsum("aijeq,ae->ijeq", d.G, ue)
    pq = np.einsum("aeq,ae->eq", d.Phi, pe)
    if problem.material == "neo_hookean":
        P_iso, A, B, c, J = neo_hookean(gu, mu)
        A = A + neo_hookean_pressure_tangent(gu, pq)
    else:
        P_iso, A, B, c, J = linear_elastic(gu, mu)
    P = P_iso + pq * B
    dx = d.dxq
    Ru = np.einsum("aijeq,ijeq->ae", d.G, P * dx)
    Rp = np.einsum("beq,eq->be", d.Phi, (c - pq * inv_kappa) * dx)
    ne, nq = dx.shape
    na, nb = d.G.shape[0], d.Phi.shape[0]
    GA = np.einsum("aijeq,ijkleq->eaklq", d.G, A * dx)  # (ne, 18, 2, 2, nq)
    Gt = np.transpose(d.G, (3, 0, 1, 2, 4)).reshape(ne, na, 4 * nq)
    Kuu = np.matmul(GA.reshape(ne, na, 4 * nq), np.transpose(Gt, (0, 2, 1)))
    GB = np.einsum("aijeq,ijeq->eaq", d.G, B * dx)  # (ne, 18, nq)
    Ph = np.transpose(d.Phi, (1, 2, 0))  # (ne, nq, 4)
    Kup = np.matmul(GB, Ph)  # (ne, 18, 4)
    Kpp = -np.matmul(np.transpose(Ph, (0, 2, 1)) * (inv_kappa * dx)[:, None, :], Ph)
    Ke = np.empty((ne, na + nb, na + nb))
    Ke[:, :na, :na] = Kuu
    Ke[:, :na, na:] = Kup
    Ke[:, na:, :na] = np.transpose(Kup, (0, 2, 1))
    Ke[:, na:, na:] = Kpp
    N = d.Nu + d.Np
    K = sp.coo_matrix((Ke.ravel(), (d.rows, d.cols)), shape=(N, N)).tocsr()
    R = np.zeros(N)
    np.add.at(R, d.edofs_u.ravel(), Ru.ravel())
    np.add.at(R, d.edofs_p.ravel(), Rp.ravel())
    return R, K, float(J.min())


def _overlap(Y: np.ndarray, X: np.ndarray, centre: np.ndarray, R: float, small: bool):
    """Radial overlap with the pad circle, its normal (direction of the force on the tissue), r.

    ``small``: linearized (small-displacement) contact: vertical overlap of the displaced surface
    at the reference abscissa with the circle ``y = c_y - sqrt(R² - X²)``, normal ``(0, -1)``.
    """
    if small:
        inside = np.abs(X[..., 0]) < R
        ypad = centre[1] - np.sqrt(np.where(inside, R**2 - X[..., 0] ** 2, 0.0))
        over = np.where(inside, Y[..., 1] - ypad, -R)
        n = np.zeros_like(Y)
        n[..., 1] = -1.0
        return over, n, np.full(over.shape, np.inf)
    rel = Y - centre
    r = np.linalg.norm(rel, axis=-1)
    return R - r, rel / r[..., None], r


def _surface_geometry(d: _Discretization, U: np.ndarray, centre: np.ndarray, R: float, small: bool):
    """Quadrature-point positions, tangents, normals and overlaps of the tissue surface."""
    Y = d.s_X + np.stack([U[d.sx], U[d.sy]], axis=-1)  # (ns, 2)
    Ye = (d.s_X if small else Y)[d.edges]  # (ne_s, 3, 2) (reference geometry if small)
    yg = np.einsum("ag,eac->egc", _NS, Y[d.edges])  # (ne_s, ng, 2)
    Xg = np.einsum("ag,eac->egc", _NS, d.s_X[d.edges])
    tg = np.einsum("ag,eac->egc", _DNS, Ye)
    jac = np.linalg.norm(tg, axis=-1)
    over, n, r = _overlap(yg, Xg, centre, R, small)
    return yg, tg, jac, r, n, over, Xg


def _scatter_contact(d, fe, Kc):
    """Global force (Nu,) and stiffness (CSR, = -df/dU) from per-edge blocks."""
    f = np.zeros(d.Nu)
    np.add.at(f, d.sx[d.edges].ravel(), fe[..., 0].ravel())
    np.add.at(f, d.sy[d.edges].ravel(), fe[..., 1].ravel())
    dof = np.stack([d.sx[d.edges], d.sy[d.edges]], axis=-1)  # (ne_s, 3, 2)
    ne_s = dof.shape[0]
    rows = np.broadcast_to(dof[:, :, :, None, None], (ne_s, 3, 2, 3, 2)).ravel()
    cols = np.broadcast_to(dof[:, None, None, :, :], (ne_s, 3, 2, 3, 2)).ravel()
    N = d.Nu + d.Np
    return f, sp.coo_matrix((-Kc.ravel(), (rows, cols)), shape=(N, N)).tocsr()


def _contact_terms(d, U, centre, R, lam, eps, rigid, small=False):
    """Contact force on the tissue (Nu,), its stiffness (CSR, = -df/dU) and the pressure.

    Winkler cover (``rigid`` false): ``p = eps·max(0, overlap)`` with ``eps = E_c/t_c`` at every
    surface quadrature point (a distributed spring, no constraint). Rigid pad: the pressure is
    the quadratic interpolant of nodal values ``p_b = max(0, lam_b + eps·overlap_b)`` (one
    multiplier per surface node, so the constraint is not over-determined); ``lam`` is updated by
    the augmented-Lagrangian (Uzawa) loop. Tractions act along the pad's radial normal and are
    integrated over the deformed surface. Returns (f, K, p, overlap, x) with ``p``, ``overlap``,
    ``x`` at the quadrature points (cover) or at the surface nodes (rigid).
    """
    yg, tg, jac, r, n, over, Xg = _surface_geometry(d, U, centre, R, small)
    nn = n[..., :, None] * n[..., None, :]
    eye = np.zeros((2, 2)) if small else np.eye(2)  # (I - n n^T)/r vanishes for a fixed normal
    if not rigid:
        active = over > 0.0
        pg = np.where(active, eps * over, 0.0)
        Dy = jac[..., None, None] * (-(eps * active)[..., None, None] * nn + (pg / r)[..., None, None] * (eye - nn))
        Kc = np.einsum("g,ag,bg,egck->eacbk", _WG, _NS, _NS, Dy)
        p_out, over_out, x_out = pg.ravel(), over.ravel(), (Xg if small else yg)[..., 0].ravel()
    else:
        Y = d.s_X + np.stack([U[d.sx], U[d.sy]], axis=-1)
        ob, nb, _ = _overlap(Y, d.s_X, centre, R, small)
        trial = lam + eps * ob
        act = trial > 0.0
        pb = np.where(act, trial, 0.0)
        pe = pb[d.edges]  # (ne_s, 3)
        pg = np.einsum("ag,ea->eg", _NS, pe)
        dpb = -(eps * act)[:, None] * nb  # dp_b/dY_b (ns, 2)
        dpe = dpb[d.edges]  # (ne_s, 3, 2)
        # term from the nodal pressures: sum_g w N_a N_c jac n_g (x) dp_c/dY_c
        Kp = np.einsum("g,ag,bg,eg,egc,ebk->eacbk", _WG, _NS, _NS, jac, n, dpe)
        Dy = jac[..., None, None] * (pg / r)[..., None, None] * (eye - nn)
        Kc = Kp + np.einsum("g,ag,bg,egck->eacbk", _WG, _NS, _NS, Dy)
        p_out, over_out, x_out = pb, ob, (d.s_X if small else Y)[:, 0]
    # force density p n |t| and its derivative through |t|
    fg = (pg * jac * _WG[None, :])[..., None] * n
    fe = np.einsum("ag,egc->eac", _NS, fg)
    if not small:  # the integration length follows the deformed surface
        Dt = pg[..., None, None] * n[..., :, None] * (tg / jac[..., None])[..., None, :]
        Kc = Kc + np.einsum("g,ag,bg,egck->eacbk", _WG, _NS, _DNS, Dt)
    f, K = _scatter_contact(d, fe, Kc)
    return f, K, p_out, over_out, x_out


# ----------------------------------------------------------------------------------------------
# solver


def _linear_solve(K: sp.csc_matrix, rhs: np.ndarray) -> np.ndarray | None:
    """Sparse direct solve (SuperLU; MMD on A^T A ordering, COLAMD if that meets a zero pivot)."""
    import warnings

    for spec in ("MMD_ATA", "COLAMD"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", spla.MatrixRankWarning)
            try:
                x = spla.spsolve(K, rhs, permc_spec=spec)
            except RuntimeError:
                continue
        if np.all(np.isfinite(x)):
            return x
    return None


class _Solver:
    def __init__(self, problem: FEContactProblem, mesh: FEMesh):
        self.problem = problem
        self.d = _Discretization(problem, mesh)
        mu, _ = lame_from_young(problem.tissue_modulus_Pa, problem.tissue_poisson)
        self.mu = mu
        self.rigid = problem.cover_thickness_m == 0.0 or problem.layered_cover
        self.small = problem.material == "linear"
        if problem.layered_cover:
            mu = max(mu, lame_from_young(problem.cover_modulus_Pa, problem.cover_poisson)[0])
        self.eps = (50.0 * mu / self.d.dx_contact) if self.rigid else problem.cover_stiffness_Pa_per_m
        self.lam = np.zeros(len(self.d.sx))
        self.U = np.zeros(self.d.Nu)
        self.P = np.zeros(self.d.Np)

    def centre(self, delta: float) -> np.ndarray:
        pr = self.problem
        return np.array([0.0, pr.top_m + pr.contact_radius_m - delta])

    def _residual(self, U, P, centre, lam):
        Rb, Kb, minJ = _assemble_bulk(self.d, self.problem, U, P)
        f, Kc, p, over, x = _contact_terms(self.d, U, centre, self.problem.contact_radius_m, lam, self.eps, self.rigid, self.small)
        R = Rb.copy()
        R[: self.d.Nu] -= f
        return R, Kb + Kc, minJ, f, p, over, x

    def _norm(self, R) -> float:
        """Absolute residual norm (N/m; pressure rows scaled by mu to force units)."""
        d = self.d
        Ru = R[: d.Nu][d.free]
        Rp = R[d.Nu :] * self.mu
        return math.sqrt(float(Ru @ Ru + Rp @ Rp))

    def newton(self, centre, lam, U0, P0, max_iter=25):
        """Solve equilibrium for a fixed pad position and multiplier; returns (ok, U, P, iters).

        Semi-smooth Newton (the active set may change between iterations): a full step is taken
        unless it inverts an element or blows the residual up (then halved). Converged when the
        residual is below ``1e-10`` of the contact force (and of ``mu R``·1e-6 near no load).
        """
        d = self.d
        U, P = U0.copy(), P0.copy()
        floor = self.mu * self.problem.pad_radius_m * 1e-6
        R, K, minJ, f, *_ = self._residual(U, P, centre, lam)
        res = self._norm(R)
        worse = 0
        for it in range(1, max_iter + 1):
            x = np.concatenate([U, P])
            Kff = K[d.free_all][:, d.free_all]
            dx = _linear_solve(Kff.tocsc(), -R[d.free_all])
            if dx is None:
                return False, U0, P0, it
            alpha = 1.0
            for _ in range(10):
                xn = x.copy()
                xn[d.free_all] += alpha * dx
                Un, Pn = xn[: d.Nu], xn[d.Nu :]
                Rn, Kn, minJn, fn, *_ = self._residual(Un, Pn, centre, lam)
                resn = self._norm(Rn)
                if minJn > 0.0 and np.isfinite(resn) and resn < 1e3 * res + floor:
                    break
                alpha *= 0.5
            else:
                return False, U0, P0, it
            worse = worse + 1 if resn > res else 0
            if worse >= 4:  # diverging (or cycling): give up early, the caller cuts the step
                return False, U0, P0, it
            U, P, R, K, res = Un, Pn, Rn, Kn, resn
            force = max(abs(float(fn[d.sy].sum())), floor)
            if res < 1e-10 * force and alpha == 1.0:
                return True, U, P, it
        return False, U0, P0, max_iter

    def solve_step(self, delta: float, U0, P0, lam0):
        """Equilibrium at approach ``delta`` (augmented-Lagrangian loop for the rigid pad)."""
        centre = self.centre(delta)
        lam = lam0.copy()
        U, P = U0, P0
        total = 0
        for _ in range(30 if self.rigid else 1):
            ok, U, P, it = self.newton(centre, lam, U, P)
            total += it
            if not ok:
                return False, None
            _, _, minJ, f, p, over, _ = self._residual(U, P, centre, lam)
            if not self.rigid:
                break
            pen = float(np.max(np.where(p > 0, over, 0.0), initial=0.0))
            if pen <= 1e-4 * delta:
                break
            lam = p.copy()
        else:
            return False, None
        return True, (U, P, lam, total, centre)

    def step_result(self, delta, U, P, lam, iters, centre) -> FEStep:
        d, pr = self.d, self.problem
        Rb, _, minJ = _assemble_bulk(d, pr, U, P)
        lam_min = _min_stretch(d, U)
        f, _, p, over, xg = _contact_terms(d, U, centre, pr.contact_radius_m, lam, self.eps, self.rigid, self.small)
        q = -2.0 * float(f[d.sy].sum())  # the pad pushes the tissue down
        q_base = 2.0 * float(Rb[d.bottom_y].sum())
        pg = p
        order = np.argsort(xg)
        xg, pg = xg[order], pg[order]
        active = np.flatnonzero(pg > 0)
        if len(active) == 0:
            return FEStep(delta, q, q_base, 0.0, 0.0, 0.0, -float(U[d.tissue_centre_y_dof]), 0.0, 0.0, minJ, iters, lam_min, 0.0, xg[:0], pg[:0])
        i = int(active[-1])
        # contact edge between the last loaded and the next quadrature point: extrapolate p² linearly
        x_hi = xg[i + 1] if i + 1 < len(xg) else xg[i]
        if i >= 1 and pg[i - 1] ** 2 > pg[i] ** 2:
            b = xg[i] + pg[i] ** 2 * (xg[i] - xg[i - 1]) / (pg[i - 1] ** 2 - pg[i] ** 2)
            b = min(max(b, xg[i]), x_hi)
        else:
            b = 0.5 * (xg[i] + x_hi)
        # peak: even fit p(x) = a0 + a2 x² + a4 x⁴ to the four points nearest the centre
        k = min(4, i + 1)
        if k >= 3:
            Vm = np.stack([np.ones(k), xg[:k] ** 2, xg[:k] ** 4], axis=1)
            a0 = float(np.linalg.lstsq(Vm, pg[:k], rcond=None)[0][0])
        else:
            a0 = float(pg[0])
        peak = max(a0, float(pg.max()))
        keep = xg <= x_hi
        cover = float(np.max(np.where(p > 0, over, 0.0))) if not self.rigid else 0.0
        if pr.layered_cover:
            cover = float(U[d.tissue_centre_y_dof] - U[d.centre_y_dof])
        pen = float(np.max(np.where(p > 0, over, 0.0))) if self.rigid else 0.0
        return FEStep(
            approach_m=delta,
            force_per_length_N_per_m=q,
            base_reaction_N_per_m=q_base,
            peak_Pa=peak,
            mean_Pa=q / (2.0 * b),
            half_width_m=float(b),
            indentation_m=-float(U[d.tissue_centre_y_dof]),
            cover_compression_m=cover,
            max_penetration_m=pen,
            min_J=minJ,
            newton_iterations=iters,
            min_stretch=lam_min,
            tissue_peak_Pa=_interface_pressure(d, pr, U, P) if pr.layered_cover else peak,
            profile_x_m=xg[keep],
            profile_p_Pa=pg[keep],
        )


def _interface_pressure(d: _Discretization, problem: FEContactProblem, U: np.ndarray, P: np.ndarray) -> float:
    """Normal pressure on the tissue at the centre under a layer cover, Pa: ``-sigma_yy`` (Cauchy)
    at the quadrature points of the tissue element under the centre, fitted by ``a + b x² + c y``
    and evaluated at the interface ``(0, h)``."""
    e = d.interface_element
    gu = np.einsum("aijq,a->ijq", d.G[:, :, :, e, :], U[d.edofs_u[:, e]])
    pq = np.einsum("aq,a->q", d.Phi[:, e, :], P[d.edofs_p[:, e] - d.Nu])
    F, J, FiT = _deformation(gu)
    P_iso = neo_hookean(gu, lame_from_young(problem.tissue_modulus_Pa, problem.tissue_poisson)[0])[0]
    sigma = np.einsum("ikq,jkq->ijq", P_iso + pq * J * FiT, F) / J
    xq = d.xq_interface
    V = np.stack([np.ones(xq.shape[1]), xq[0] ** 2, xq[1] - problem.tissue_thickness_m], axis=1)
    return -float(np.linalg.lstsq(V, sigma[1, 1], rcond=None)[0][0])


def _min_stretch(d: _Discretization, U: np.ndarray) -> float:
    """Smallest in-plane principal stretch of the tissue over its quadrature points."""
    F, _, _ = _deformation(np.einsum("aijeq,ae->ijeq", d.G, U[d.edofs_u]))
    C = np.einsum("kieq,kjeq->ijeq", F, F)  # right Cauchy-Green tensor
    tr, det = C[0, 0] + C[1, 1], C[0, 0] * C[1, 1] - C[0, 1] * C[1, 0]
    return float(np.sqrt(np.min(tr / 2 - np.sqrt(np.maximum(tr**2 / 4 - det, 0.0)))))


def _onset(steps: list[FEStep], value, threshold: float) -> float:
    """Force per unit length where ``value(step)`` first reaches ``threshold`` (linear interpolation)."""
    prev = None
    for s in steps:
        v = value(s)
        if v >= threshold:
            if prev is None:
                return s.force_per_length_N_per_m
            v0, q0 = value(prev), prev.force_per_length_N_per_m
            t = (threshold - v0) / (v - v0) if v != v0 else 1.0
            return q0 + t * (s.force_per_length_N_per_m - q0)
        prev = s
    return math.nan


def solve_contact(problem: FEContactProblem, mesh: FEMesh = FEMesh(), loading: FELoading = FELoading()) -> FEContactResult:
    """Displacement-controlled FE load curve of the padded forearm on the tissue layer.

    Returns every converged step (force per unit length, peak and mean pressure, half-width,
    indentation, pressure profile) and the forces at which WRAP_AROUND and BOTTOMED_OUT start.
    """
    t0 = time.perf_counter()
    pr = problem
    s = _Solver(pr, mesh)
    # approach scale: tissue (min(h, R)) plus the cover's compliance length E_t t_c / E_c
    scale = min(pr.tissue_thickness_m, pr.pad_radius_m) + pr.tissue_modulus_Pa * pr.cover_thickness_m / pr.cover_modulus_Pa
    wrap_b = loading.wrap_fraction * pr.pad_radius_m
    bottom_d = loading.bottom_fraction * pr.tissue_thickness_m
    steps: list[FEStep] = []
    U, P, lam = s.U, s.P, s.lam
    history = [(0.0, U, P, lam)]  # converged states for the secant predictor
    delta = 0.0
    inc = loading.first_step * scale
    schedule = list(loading.approaches_m) if loading.approaches_m is not None else None
    status, message = FEStatus.MAX_APPROACH, ""
    unstable_q = math.nan
    cuts = 0
    while len(steps) < loading.max_steps:
        target = schedule.pop(0) if schedule is not None else delta + inc
        if schedule is not None and target <= delta:
            continue
        # secant predictor: extrapolate the last two converged states linearly in the approach
        if len(history) >= 2:
            (d0, U0, P0, l0), (d1, U1, P1, l1) = history[-2], history[-1]
            t = (target - d1) / (d1 - d0)
            Ug, Pg, lg = U1 + t * (U1 - U0), P1 + t * (P1 - P0), np.maximum(l1 + t * (l1 - l0), 0.0)
        else:
            Ug, Pg, lg = U, P, lam
        ok, sol = s.solve_step(target, Ug, Pg, lg)
        if not ok and len(history) >= 2:  # retry from the last converged state
            ok, sol = s.solve_step(target, U, P, lam)
        if not ok:
            cuts += 1
            if cuts > 5 or (schedule is None and inc < 0.05 * loading.first_step * scale):
                status, message = FEStatus.NOT_CONVERGED, f"Newton failed beyond approach {delta:.4g} m (step cuts exhausted)"
                break
            if schedule is not None:
                schedule.insert(0, target)
                schedule.insert(0, 0.5 * (delta + target))
            else:
                inc *= 0.5
            continue
        cuts = 0
        U, P, lam, iters, centre = sol
        delta = target
        history = [history[-1], (delta, U, P, lam)]
        st = s.step_result(delta, U, P, lam, iters, centre)
        steps.append(st)
        if len(steps) >= 2 and pr.material != "linear" and st.min_J < steps[-2].min_J - loading.instability_drop:
            unstable_q = steps[-2].force_per_length_N_per_m
            status = FEStatus.UNSTABLE
            message = (f"left the smooth branch after {unstable_q:.4g} N/m: smallest volume ratio J fell from "
                       f"{steps[-2].min_J:.3f} to {st.min_J:.3f} in one step (surface instability)")
            break
        if schedule is None:
            inc = min(inc * loading.step_growth, loading.max_step * scale)
        if st.half_width_m >= wrap_b:
            status = FEStatus.WRAP_AROUND
            message = f"contact half-width reached {loading.wrap_fraction:g} R"
            break
        if st.indentation_m >= bottom_d:
            status = FEStatus.BOTTOMED_OUT
            message = f"centre indentation reached {loading.bottom_fraction:g} h"
            break
        if st.force_per_length_N_per_m >= loading.max_force_N_per_m:
            status, message = FEStatus.MAX_FORCE, "reached the requested force"
            break
        if schedule is not None and not schedule:
            status, message = FEStatus.MAX_APPROACH, "end of the approach schedule"
            break
    else:
        status, message = FEStatus.NOT_CONVERGED, f"step limit {loading.max_steps} reached"
    wrap_q = _onset(steps, lambda st: st.half_width_m, wrap_b)
    bottom_q = _onset(steps, lambda st: st.indentation_m, bottom_d)
    return FEContactResult(
        success=status is not FEStatus.NOT_CONVERGED,
        status=status,
        message=message,
        problem=pr,
        mesh=mesh,
        steps=tuple(steps),
        wrap_force_N_per_m=wrap_q,
        bottom_force_N_per_m=bottom_q,
        unstable_force_N_per_m=unstable_q,
        n_dofs=s.d.Nu + s.d.Np,
        wall_time_s=time.perf_counter() - t0,
    )
