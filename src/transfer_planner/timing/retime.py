"""Time-optimal retiming of the posture adjustment with toppra (reachability analysis, seidel LPs).

The geometric path (``timing.path``) is the plan's robot joint knots together with the patient's coordinates
(``limits.PathLayout``), interpolated by a C2 cubic spline (not-a-knot) in a path parameter
``s ∈ [0, 1]`` proportional to the cumulative chord length of the knots. Along it toppra finds the
fastest ``s(t)`` from rest to rest subject to

* robot joint velocity ``|p'_j(s) ṡ| <= v_j`` and acceleration ``|p'_j s̈ + p''_j ṡ²| <= a_j``
  (``robot.max_velocity``, ``robot.max_acceleration``);
* ONE second-order constraint carrying the human-side limits with the D'Alembert inertial terms:
  ``w = [N_b, f_b, N_t, f_t] = a(s) s̈ + b(s) ṡ² + c(s)`` with
  ``N_min <= N <= N_limit`` at both contacts (``N_limit``: the force at which the monotone pressure
  model reaches the region's pressure limit, ``planning.pressure_force_limit``) and the friction
  cones with the safety margin, ``|f| <= (1 - margin) mu N`` (two linear rows each);
* robot joint torques with the robot's own link dynamics and the patient's pad wrenches
  (``RobotTorqueConstraint``, ``dynamics.torque_coefficients``: ``tau = A s̈ + B ṡ² + C`` exactly,
  pinocchio RNEA): ``|tau_j| <= effort_j`` for base, torso and arm joints and the coupled pairs'
  motor rows ``|tau_1| + |tau_2| <= 2 motor_torque`` (``dynamics.torque_rows``);
* the head acceleration (``HeadAccelerationConstraint``): the kinematic acceleration of the
  head-neck segment's centre of mass (gravity excluded; ``HumanLimits.head_acceleration``), a
  2-vector ``A_h s̈ + B_h ṡ²`` in the patient plane, ``|a_head| <= limits.head_acceleration_m_s2``.
  The norm bound is made linear by the regular polygon of ``head_polygon_sides`` (16) sides
  inscribed in the circle: rows ``n_k · a <= a_max cos(pi / M)``. It is conservative: in the worst
  direction toppra may use only ``cos(pi / 16) = 0.981`` of the bound (the dense check uses the norm).
  The head COM is the point the mechanics already accelerates (its neck reaction is
  ``m_head (a_head - g)``) and lies near the vestibular organs; the vertex would add the head
  link's own rotational terms over the further distance to the crown.

Each is switched by a ``RetimeSettings`` field (``torque``, ``head_acceleration``; default on; the
torque rows need the robot's placement of the patient when a patient is given).

**Assumption: the closure is quasi-static.** The squeeze ``s`` that closes the statically
indeterminate system is the closure's (the surrogate's) value at the instantaneous posture,
evaluated at zero rates; inertia enters exactly, through the offset ``L0(q, qd, qdd)`` of the load
family (``mechanics.load_family``), which is linear in ``qdd`` and quadratic in ``qd``. So with
``qd = p' ṡ`` and ``qdd = p' s̈ + p'' ṡ²`` the loads are exactly affine in ``s̈`` and ``ṡ²``:
``c = L0(q, 0, 0) + s(q) v(q)``, ``a = L0(q, 0, p'; g = 0)``, ``b = L0(q, p', p''; g = 0)`` —
toppra's second-order form, evaluated here vectorized over all gridpoints (the robot's link terms:
one pinocchio RNEA call per gridpoint and term).

Gridpoints: toppra's *interpolation* discretization (each constraint imposed at both ends of every
interval with the interval's constant ``s̈``), limits derated by ``RetimeSettings.limit_margin``,
then a dense re-check between the gridpoints with ``verify.verify_trajectory`` (every limit at its
full value, with the dynamic loads, RNEA torques and the exact head-acceleration norm); where a limit
toppra was given fails there the grid is doubled, up to ``max_gridpoints``. toppra's own spline parametrizer overshoots
limits, so the time law is the constant-acceleration one (``ParametrizeConstAccel``, reproduced
vectorized in ``ConstAccelTrajectory``). Failures are a ``RetimeStatus`` with a message naming the
constraint that cannot hold at rest, never ``None``.
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass

import numpy as np
import toppra
from toppra.constraint import DiscretizationType, LinearConstraint
from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

from transfer_planner.errors import InputError
from transfer_planner.human.mechanics import load_family
from transfer_planner.timing.limits import REGIONS, HumanLimits, PathLayout
from transfer_planner.timing.path import GeometricPath, geometric_path, plan_path  # noqa: F401  (re-exported)

LOAD_ROWS = ("N_back", "f_back", "N_thigh", "f_thigh")
"""Components of the second-order constraint's ``w`` (N)."""

_X_CAP = 1e10
"""Upper bound of ``ṡ²`` where no velocity limit applies (toppra's LPs need finite bounds)."""


# ---------------------------------------------------------------------------------------------
# constraints (vectorized over gridpoints)
# ---------------------------------------------------------------------------------------------


class RobotVelocityConstraint(LinearConstraint):
    """``|p'_j ṡ| <= v_j`` for the robot joints of the path only (an ``ṡ²`` bound per gridpoint)."""

    def __init__(self, layout: PathLayout, v_max) -> None:
        super().__init__()
        self.dof, self.layout, self.v_max = layout.dof, layout, np.asarray(v_max, dtype=float)
        self._format_string = f"    robot joint velocity ({layout.n_robot} joints)\n"

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        dp = np.atleast_2d(path(gridpoints, 1))[:, self.layout.robot]
        big = np.abs(dp) > 1e-12
        x = np.full(dp.shape, np.inf)
        x[big] = (np.broadcast_to(self.v_max, dp.shape)[big] / np.abs(dp[big])) ** 2
        xmax = np.minimum(np.min(x, axis=1, initial=np.inf), _X_CAP)
        return None, None, None, None, None, None, np.column_stack([np.zeros_like(xmax), xmax])


class RobotAccelerationConstraint(LinearConstraint):
    """``|p'_j s̈ + p''_j ṡ²| <= a_j`` for the robot joints, interpolation discretization."""

    def __init__(self, layout: PathLayout, a_max) -> None:
        super().__init__()
        self.dof, self.layout, self.a_max = layout.dof, layout, np.asarray(a_max, dtype=float)
        self.discretization_type, self.identical = DiscretizationType.Interpolation, True
        self._format_string = f"    robot joint acceleration ({layout.n_robot} joints)\n"

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        n = self.layout.n_robot
        a = np.atleast_2d(path(gridpoints, 1))[:, self.layout.robot]
        b = np.atleast_2d(path(gridpoints, 2))[:, self.layout.robot]
        F = np.vstack([np.eye(n), -np.eye(n)])
        g = np.concatenate([self.a_max, self.a_max])
        return canlinear_colloc_to_interpolate(a, b, np.zeros_like(a), F, g, None, None, gridpoints, identical=True)


class RobotTorqueConstraint(LinearConstraint):
    """Robot joint and coupled-pair motor torques along the path (module docstring), interpolation discretization.

    ``human`` (``HumanLimits`` with a placement) adds the patient's pad wrenches; ``None``: the robot alone.
    ``dynamic=False``: static torques only (the quasi-static baseline).
    """

    def __init__(self, robot, human: HumanLimits | None, layout: PathLayout, *, margin: float = 0.0, dynamic: bool = True,
                 coefficients: _HumanCoefficients | None = None) -> None:
        from transfer_planner.timing.dynamics import robot_dynamics, torque_rows

        super().__init__()
        if human is not None and human.placement is None:
            raise InputError("human_limits.placement", None,
                             "robot torques with the patient on the pads need the placement (or RetimeSettings(torque=False))")
        robot_dynamics(robot)  # build (and check) the pinocchio twin once, here
        self.dof, self.robot, self.human, self.dynamic = layout.dof, robot, human, dynamic
        self.discretization_type, self.identical = DiscretizationType.Interpolation, True
        self.names, self.F, g = torque_rows(robot)
        self.g = (1.0 - margin) * g
        self.coefficients = coefficients or (_HumanCoefficients(human, dynamic) if human is not None else None)
        self._format_string = f"    robot joint torques ({len(self.names)} rows, link dynamics + pad wrenches)\n"

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        from transfer_planner.timing.dynamics import torque_coefficients

        human = self.coefficients(path, gridpoints) if self.human is not None else None
        a, b, c = torque_coefficients(path, self.robot, self.human, gridpoints, dynamic=self.dynamic, human_coefficients=human)
        return canlinear_colloc_to_interpolate(a, b, c, self.F, self.g, None, None, gridpoints, identical=True)


def head_polygon(limit: float, sides: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """``F`` (M, 2), ``g`` (M,): the regular ``M``-gon inscribed in ``|a| <= limit`` as rows ``F a <= g``.

    Every point of the polygon lies in the disc (conservative); the disc's points along an edge
    normal are cut to ``cos(pi / M)`` of the radius.
    """
    theta = 2.0 * np.pi * np.arange(sides) / sides
    return np.column_stack([np.cos(theta), np.sin(theta)]), np.full(sides, limit * np.cos(np.pi / sides))


def head_acceleration_coefficients(path, human: HumanLimits, gridpoints) -> tuple[np.ndarray, np.ndarray]:
    """``a_head = A s̈ + B ṡ²`` (each (n, 2), m/s² per unit) of the head COM at path parameters ``gridpoints``."""
    lay = path.layout
    grid = np.atleast_1d(np.asarray(gridpoints, dtype=float))
    q, dq, ddq = (np.atleast_2d(path(grid, k))[:, lay.human] for k in (0, 1, 2))
    zeros = np.zeros_like(q)
    return human.head_acceleration(q, zeros, dq), human.head_acceleration(q, dq, ddq)


class HeadAccelerationConstraint(LinearConstraint):
    """``|a_head| <= limit`` by the inscribed polygon (module docstring), interpolation discretization."""

    def __init__(self, human: HumanLimits, layout: PathLayout, *, margin: float = 0.0, sides: int = 16) -> None:
        super().__init__()
        if not layout.with_human:
            raise InputError("path.layout", "no patient coordinates", "the head constraint needs a path with the patient's q")
        self.dof, self.human = layout.dof, human
        self.discretization_type, self.identical = DiscretizationType.Interpolation, True
        self.F, self.g = head_polygon((1.0 - margin) * human.head_acceleration_m_s2, sides)
        self._format_string = f"    head acceleration <= {human.head_acceleration_m_s2:g} m/s^2 ({sides}-gon)\n"

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        a, b = head_acceleration_coefficients(path, self.human, gridpoints)
        return canlinear_colloc_to_interpolate(a, b, np.zeros_like(a), self.F, self.g, None, None, gridpoints, identical=True)


def human_load_coefficients(path, human: HumanLimits, gridpoints, *, dynamic: bool = True):
    """``w = a s̈ + b ṡ² + c`` of ``w = [N_b, f_b, N_t, f_t]`` (N) at path parameters ``gridpoints``.

    ``path`` has a patient block (``PathLayout.with_human``). Returns ``a, b, c``, each (n, 4);
    ``dynamic=False`` drops the inertial terms (``a = b = 0``: quasi-static limits only).
    """
    lay = path.layout
    if not lay.with_human:
        raise InputError("path.layout", "no patient coordinates", "the human constraint needs a path with the patient's q")
    grid = np.atleast_1d(np.asarray(gridpoints, dtype=float))
    q, dq, ddq = (np.atleast_2d(path(grid, k))[:, lay.human] for k in (0, 1, 2))
    zeros = np.zeros_like(q)
    d_b, d_t = human.d_back_m, human.d_thigh_m
    static = load_family(human.human, q, zeros, zeros, d_b, d_t)
    s = human.squeeze_N(q)
    c = np.column_stack([np.asarray(getattr(static.at(s), n), float) for n in LOAD_ROWS])
    if not dynamic:
        return np.zeros_like(c), np.zeros_like(c), c
    fa = load_family(human.human, q, zeros, dq, d_b, d_t, g=0.0).offset
    fb = load_family(human.human, q, dq, ddq, d_b, d_t, g=0.0).offset
    a = np.column_stack([np.asarray(getattr(fa, n), float) for n in LOAD_ROWS])
    b = np.column_stack([np.asarray(getattr(fb, n), float) for n in LOAD_ROWS])
    return a, b, c


HUMAN_ROWS = tuple(f"contact/{r}/{k}" for r in REGIONS for k in ("normal_min", "pressure", "friction+", "friction-"))
"""Names of the rows of ``human_load_rows`` (``F w <= g``)."""


def human_load_rows(human: HumanLimits, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``F`` (8, 4) and ``g`` (8,) of ``F w <= g``: normal force window and friction cones, derated by ``margin``.

    Row order ``HUMAN_ROWS``. A region whose pressure never reaches its limit gets a very large bound.
    """
    eta = (1.0 - margin) * human.friction_bound
    F, g = np.zeros((8, 4)), np.zeros(8)
    for k, region in enumerate(REGIONS):
        iN, i_f, r = 2 * k, 2 * k + 1, 4 * k
        limit = human.force_limit_N[region]
        F[r, iN], g[r] = -1.0, -(human.N_min_N * (1.0 + margin))
        F[r + 1, iN], g[r + 1] = 1.0, (1.0 - margin) * limit if np.isfinite(limit) else 1e12
        F[r + 2, i_f], F[r + 2, iN] = 1.0, -eta
        F[r + 3, i_f], F[r + 3, iN] = -1.0, -eta
    return F, g


class _HumanCoefficients:
    """``human_load_coefficients`` of the last (path, gridpoints), shared by the constraints that need them."""

    def __init__(self, human: HumanLimits, dynamic: bool) -> None:
        self.human, self.dynamic, self._key, self._value = human, dynamic, None, None

    def __call__(self, path, gridpoints):
        grid = np.asarray(gridpoints, dtype=float)
        key = (path, grid.tobytes())
        if self._key is None or self._key[0] is not path or self._key[1] != key[1]:
            self._key, self._value = key, human_load_coefficients(path, self.human, grid, dynamic=self.dynamic)
        return self._value


class HumanLoadConstraint(LinearConstraint):
    """The second-order human-side constraint (module docstring), interpolation discretization."""

    def __init__(self, human: HumanLimits, layout: PathLayout, *, margin: float = 0.0, dynamic: bool = True,
                 coefficients: _HumanCoefficients | None = None) -> None:
        super().__init__()
        self.dof, self.human, self.dynamic = layout.dof, human, dynamic
        self.discretization_type, self.identical = DiscretizationType.Interpolation, True
        self.F, self.g = human_load_rows(human, margin)
        self.coefficients = coefficients or _HumanCoefficients(human, dynamic)
        self._format_string = "    human contact loads: N window, friction cones (D'Alembert)\n"

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        a, b, c = self.coefficients(path, gridpoints)
        return canlinear_colloc_to_interpolate(a, b, c, self.F, self.g, None, None, gridpoints, identical=True)


class _PathView:
    """toppra's view of a ``GeometricPath`` that the constraints can also read the layout from."""

    def __init__(self, path: GeometricPath) -> None:
        self.layout, self._path = path.layout, path
        self.dof, self.path_interval = path.layout.dof, np.array([0.0, 1.0])

    def __call__(self, s, order=0):
        return self._path.spline(s, order)


# ---------------------------------------------------------------------------------------------
# time law
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, eq=False)
class ConstAccelTrajectory:
    """``s(t)`` with constant ``s̈`` between gridpoints (toppra's ``ParametrizeConstAccel``), vectorized.

    Attributes
    ----------
    path : GeometricPath
    gridpoints, sd : ndarray, shape (N,)
        Path parameters and path speeds ``ṡ`` (1/s) at the gridpoints.
    t_grid : ndarray, shape (N,)
        Time at each gridpoint, s.
    sdd : ndarray, shape (N - 1,)
        Path acceleration on each interval, 1/s².
    """

    path: GeometricPath
    gridpoints: np.ndarray
    sd: np.ndarray
    t_grid: np.ndarray
    sdd: np.ndarray

    @classmethod
    def from_speeds(cls, path: GeometricPath, gridpoints, sd) -> "ConstAccelTrajectory":
        s, v = np.asarray(gridpoints, float), np.maximum(np.asarray(sd, float), 0.0)
        ds = np.diff(s)
        dt = 2.0 * ds / np.maximum(v[:-1] + v[1:], 1e-300)
        sdd = (v[1:] ** 2 - v[:-1] ** 2) / (2.0 * ds)
        return cls(path=path, gridpoints=s, sd=v, t_grid=np.concatenate([[0.0], np.cumsum(dt)]), sdd=sdd)

    @property
    def duration(self) -> float:
        return float(self.t_grid[-1])

    def path_state(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``s, ṡ, s̈`` at times ``t`` (clipped to ``[0, duration]``)."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t_grid, t, side="right") - 1, 0, self.sdd.size - 1)
        tau = t - self.t_grid[i]
        u = self.sdd[i]
        sd = self.sd[i] + u * tau
        s = np.minimum(self.gridpoints[i] + self.sd[i] * tau + 0.5 * u * tau**2, self.gridpoints[-1])
        return s, sd, u

    def __call__(self, t, order: int = 0) -> np.ndarray:
        s, sd, u = self.path_state(t)
        if order == 0:
            return self.path(s, 0)
        if order == 1:
            return self.path(s, 1) * sd[:, None]
        if order == 2:
            return self.path(s, 2) * sd[:, None] ** 2 + self.path(s, 1) * u[:, None]
        raise InputError("order", order, "allowed values are 0, 1, 2")


# ---------------------------------------------------------------------------------------------
# retime
# ---------------------------------------------------------------------------------------------


class RetimeStatus(enum.Enum):
    """Outcome of ``retime`` (toppra's ``ParameterizationReturnCode`` mapped, plus the dense check)."""

    OK = "ok"
    SHORT_PATH = "short_path"
    UNCONTROLLABLE = "uncontrollable"
    FORWARD_PASS_FAILED = "forward_pass_failed"
    UNKNOWN = "unknown_toppra_error"
    DENSE_CHECK_FAILED = "dense_check_failed"


TOPPRA_STATUS = {
    "Ok": RetimeStatus.OK,
    "ErrShortPath": RetimeStatus.SHORT_PATH,
    "FailUncontrollable": RetimeStatus.UNCONTROLLABLE,
    "ErrForwardPassFail": RetimeStatus.FORWARD_PASS_FAILED,
    "ErrUnknown": RetimeStatus.UNKNOWN,
}


@dataclass(frozen=True, slots=True)
class RetimeSettings:
    """How to retime.

    Attributes
    ----------
    n_gridpoints : int
        Gridpoints of the first attempt (uniform in ``s``), >= 3.
    max_gridpoints : int
        Doubling stops here; a dense-check failure at this size is ``DENSE_CHECK_FAILED``.
    limit_margin : float
        Every limit toppra sees is derated by this fraction (dense check uses the full limits).
    velocity_scale, acceleration_scale : float
        Fractions of the robot's velocity / acceleration limits toppra may use (``<= 1``; e.g. 0.8
        to leave a jerk-limited tracker head-room).
    dynamic : bool
        Include the inertial terms in the human constraint (``False``: quasi-static limits only;
        the dense check is then not used for refinement, the report still shows the dynamic loads).
    check_dt : float
        Largest time step of the dense re-check, s (also at most a quarter of the mean gridpoint step).
    torque : bool
        Robot joint / motor torque constraint with link dynamics and the pad wrenches (``RobotTorqueConstraint``).
    head_acceleration : bool
        Head-acceleration constraint (with a patient; dropped when ``dynamic=False``: it is purely inertial).
    head_polygon_sides : int
        Sides of the polygon inscribed in the head-acceleration disc, >= 4 (16: 0.981 of the bound).
    """

    n_gridpoints: int = 200
    max_gridpoints: int = 1600
    limit_margin: float = 0.005
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    dynamic: bool = True
    check_dt: float = 2e-3
    torque: bool = True
    head_acceleration: bool = True
    head_polygon_sides: int = 16

    def __post_init__(self) -> None:
        if isinstance(self.n_gridpoints, bool) or not isinstance(self.n_gridpoints, int) or self.n_gridpoints < 3:
            raise InputError("timing.n_gridpoints", self.n_gridpoints, "must be an integer >= 3")
        if not isinstance(self.max_gridpoints, int) or self.max_gridpoints < self.n_gridpoints:
            raise InputError("timing.max_gridpoints", self.max_gridpoints, f"must be an integer >= n_gridpoints ({self.n_gridpoints})")
        if isinstance(self.head_polygon_sides, bool) or not isinstance(self.head_polygon_sides, int) or self.head_polygon_sides < 4:
            raise InputError("timing.head_polygon_sides", self.head_polygon_sides, "must be an integer >= 4")
        for name, lo, hi in (("limit_margin", 0.0, 0.5), ("velocity_scale", 1e-3, 1.0), ("acceleration_scale", 1e-3, 1.0),
                             ("check_dt", 1e-5, 1.0)):
            v = getattr(self, name)
            if not (np.isfinite(v) and lo <= v <= hi):
                raise InputError(f"timing.{name}", v, f"must be in [{lo:g}, {hi:g}]")


@dataclass(frozen=True, slots=True, eq=False)
class RetimeResult:
    """Result of ``retime`` (never ``None``; ``trajectory`` is ``None`` only when toppra failed).

    Attributes
    ----------
    success : bool
        toppra succeeded and the dense re-check of every limit (``dense_checks``: always with the
        dynamic loads, torques and head acceleration) holds. The status is ``OK`` when the limits
        toppra was given hold (``imposed``): with ``dynamic=False`` (or ``torque`` /
        ``head_acceleration`` off) ``success`` tells whether that timing happens to respect the rest.
    status : RetimeStatus
    message : str
    trajectory : ConstAccelTrajectory or None
    duration_s : float
        ``nan`` on failure.
    n_gridpoints : int
        Gridpoints of the returned attempt.
    attempts : tuple of int
        Gridpoints tried, in order.
    check : VerificationReport or None
        Dense re-check of the returned trajectory (robot position/velocity/acceleration, human side).
    static_violations : tuple of str
        Human rows that fail at rest somewhere on the path (why a path is uncontrollable).
    solve_time_s : float
        Wall time of the toppra calls (construction + parameterization), s.
    """

    success: bool
    status: RetimeStatus
    message: str
    trajectory: ConstAccelTrajectory | None
    duration_s: float
    n_gridpoints: int
    attempts: tuple[int, ...]
    check: object | None
    static_violations: tuple[str, ...]
    solve_time_s: float


def build_constraints(path: GeometricPath, robot, human: HumanLimits | None, settings: RetimeSettings) -> list:
    """toppra constraints of ``retime`` for ``path`` (robot limits on the robot block; human if given)."""
    m = settings.limit_margin
    lay = path.layout
    cons = [RobotVelocityConstraint(lay, robot.max_velocity * settings.velocity_scale * (1 - m)),
            RobotAccelerationConstraint(lay, robot.max_acceleration * settings.acceleration_scale * (1 - m))]
    shared = _HumanCoefficients(human, settings.dynamic) if human is not None else None
    if human is not None:
        cons.append(HumanLoadConstraint(human, lay, margin=m, dynamic=settings.dynamic, coefficients=shared))
        if settings.head_acceleration and settings.dynamic:
            cons.append(HeadAccelerationConstraint(human, lay, margin=m, sides=settings.head_polygon_sides))
    if settings.torque:
        cons.append(RobotTorqueConstraint(robot, human, lay, margin=m, dynamic=settings.dynamic, coefficients=shared))
    return cons


def dense_checks(human: HumanLimits | None) -> tuple[str, ...]:
    """``verify`` check groups of ``retime``'s dense re-check: every limit that applies, always with the
    dynamic loads, whichever constraints toppra was given (torque needs the placement with a patient)."""
    out = ["position", "velocity", "acceleration"]
    if human is None or human.placement is not None:
        out.append("torque")
    if human is not None:
        out += ["human", "head"]
    return tuple(out)


def imposed(name: str, settings: RetimeSettings) -> bool:
    """Whether the limit ``name`` of the dense check was one of toppra's constraints under ``settings``
    (its violation between gridpoints is refined away; the others are only reported)."""
    kind = name.rsplit("/", 1)[-1]
    if name.startswith("robot/") and kind in ("position", "velocity", "acceleration"):
        return True
    if not settings.dynamic:
        return False
    if name.startswith("contact/"):
        return True
    if kind in ("torque", "motor_torque"):
        return settings.torque
    if name == "patient/head_acceleration":
        return settings.head_acceleration
    return True


def solve_toppra(path: GeometricPath, constraints: list, gridpoints) -> tuple[RetimeStatus, np.ndarray | None]:
    """One toppra run (seidel, constant-acceleration parametrizer): status and path speeds ``ṡ`` at the gridpoints."""
    instance = toppra.algorithm.TOPPRA(constraints, _PathView(path), gridpoints=gridpoints, solver_wrapper="seidel",
                                       parametrizer="ParametrizeConstAccel")
    sdd, sd, _ = instance.compute_parameterization(0.0, 0.0)
    status = TOPPRA_STATUS.get(instance.problem_data.return_code.name, RetimeStatus.UNKNOWN)
    if status is RetimeStatus.OK and (sd is None or not np.all(np.isfinite(sd))):
        status = RetimeStatus.UNKNOWN
    return status, (np.asarray(sd, float) if status is RetimeStatus.OK else None)


def static_violations(path: GeometricPath, human: HumanLimits | None, n: int = 400, robot=None) -> tuple[str, ...]:
    """Human rows (``HUMAN_ROWS``) and, with ``robot``, torque rows violated at rest somewhere on ``path``."""
    s = np.linspace(0.0, 1.0, n)
    out = []
    if human is not None:
        _, _, c = human_load_coefficients(path, human, s, dynamic=False)
        F, g = human_load_rows(human)
        r = c @ F.T - g
        for k, name in enumerate(HUMAN_ROWS):
            if np.any(r[:, k] > 0):
                i = int(np.argmax(r[:, k]))
                out.append(f"{name.rstrip('+-')} at rest (s={s[i]:.3f}, by {r[i, k]:.3g} N)")
    if robot is not None and (human is None or human.placement is not None):
        from transfer_planner.timing.dynamics import torque_coefficients, torque_rows

        names, F, g = torque_rows(robot)
        _, _, c = torque_coefficients(path, robot, human, s, dynamic=False)
        r = c @ F.T - g
        for k, name in enumerate(names):
            if np.any(r[:, k] > 0):
                i = int(np.argmax(r[:, k]))
                out.append(f"{name} at rest (s={s[i]:.3f}, by {r[i, k]:.3g} N*m)")
    return tuple(dict.fromkeys(out))


def retime(path: GeometricPath, robot, human: HumanLimits | None = None, settings: RetimeSettings | None = None) -> RetimeResult:
    """Fastest rest-to-rest timing of ``path`` within the robot's and (if given) the patient's limits.

    Parameters
    ----------
    path : GeometricPath
        ``geometric_path`` / ``plan_path``; needs the patient block when ``human`` is given.
    robot : RobotModel
        Velocity, acceleration and position limits (the path's robot block is in ``robot.joint_names`` order).
    human : HumanLimits, optional
    settings : RetimeSettings, optional
    """
    from transfer_planner.timing.verify import verify_trajectory

    settings = settings or RetimeSettings()
    if path.layout.n_robot != robot.n_dof:
        raise InputError("path.layout.n_robot", path.layout.n_robot, f"the robot {robot.name} has {robot.n_dof} joints")
    constraints = build_constraints(path, robot, human, settings)
    n, attempts, elapsed = settings.n_gridpoints, [], 0.0
    while True:
        attempts.append(n)
        grid = np.linspace(0.0, 1.0, n)
        t0 = time.perf_counter()
        status, sd = solve_toppra(path, constraints, grid)
        elapsed += time.perf_counter() - t0
        if status is not RetimeStatus.OK:
            why = static_violations(path, human, robot=robot if settings.torque else None)
            detail = f": {'; '.join(why)}" if why else ""
            return RetimeResult(False, status, f"toppra {status.value} with {n} gridpoints{detail}", None, float("nan"), n,
                                tuple(attempts), None, why, elapsed)
        traj = ConstAccelTrajectory.from_speeds(path, grid, sd)
        dt = min(settings.check_dt, traj.duration / (4.0 * (n - 1)))
        check = verify_trajectory(traj, robot, path.layout, human, dt=dt, checks=dense_checks(human))
        dense_ok = not any(imposed(name, settings) for name in check.violated)
        if dense_ok or 2 * n - 1 > settings.max_gridpoints:
            status = RetimeStatus.OK if dense_ok else RetimeStatus.DENSE_CHECK_FAILED
            if not dense_ok:
                msg = f"dense re-check failed with {n} gridpoints: {check.message}"
            elif check.success:
                msg = f"retimed in {traj.duration:.3f} s with {n} gridpoints"
            else:  # timed within the imposed limits; limits left out (quasi-static, torque/head off) are violated
                what = "quasi-static limits" if not settings.dynamic else "limits without " + " and ".join(
                    n for n, on in (("torque", settings.torque), ("head acceleration", settings.head_acceleration)) if not on)
                msg = f"retimed ({what}) in {traj.duration:.3f} s with {n} gridpoints; dense check: {check.message}"
            return RetimeResult(status is RetimeStatus.OK and check.success, status, msg, traj,
                                traj.duration, n, tuple(attempts), check, (), elapsed)
        n = 2 * n - 1  # keeps the old gridpoints


