"""Per-patient tables of an expensive pressure model: the peak as a function of the normal force.

For one patient and region the peak pressure depends on the normal force ``N`` only (the contact
parameters and the contact length are the patient's), so the batch tabulates it once: ``K``
points uniform in ``sqrt(N)`` from ``N_MIN`` to ``top`` (the peak of a cylinder on a layer grows
like ``sqrt(N)`` at small loads, smooth in ``sqrt(N)``), a cubic spline through them
(``scipy.interpolate.CubicSpline``, not-a-knot; its error falls like the fourth power of the
spacing, so 513 points reach what linear interpolation needed 4097 for). The table is checked
when it is built: the model is evaluated at every midpoint (where the interpolation of a smooth
function errs most) and the largest relative error must stay within ``REL_TOL``; otherwise the
top is lowered (the error concentrates where the layer bottoms out) and, failing that, the model
is evaluated exactly. Forces outside the table (``N < N_MIN``, ``N > top``) are evaluated
exactly; at and beyond the model's limit state (``inf``: bottomed out, wrapped) the peak is
``inf`` as the model says, with the limit force located to 1e-9 relative by a vectorized
bracket search (``LIMIT_POINTS`` forces per model call).

Used for models whose numpy evaluation costs microseconds per row (the layered model: about
4–8 µs, its band 32 times that); the Hertz comparison model is evaluated directly. Cost per
table: about 1 300 model evaluations in about 10 calls (``benchmarks/bench_batch_population.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

__all__ = ["PressureTable", "REL_TOL", "build_table"]

REL_TOL = 1e-6
"""Largest relative interpolation error accepted (measured at every midpoint of the table)."""
K_POINTS = 513
LIMIT_POINTS = 64
"""Forces evaluated per call of the limit-force search (the bracket shrinks 65-fold per call)."""
N_MIN = 1.0
"""Smallest tabulated force, N: below it (a forearm barely touching) the model is evaluated
exactly — the layered model's peak does not go to 0 continuously there (0.24 kPa at 1e-6 N)."""


@dataclass(frozen=True, slots=True)
class PressureTable:
    """Peak pressure (kPa) of one region at one level, tabulated in ``sqrt(N)``; ``exact`` evaluates the model."""

    u: np.ndarray | None
    """``sqrt(N)`` grid, sqrt(N); ``None``: no usable table (exact evaluation only)."""
    peak_kPa: np.ndarray | None
    spline: object
    """``CubicSpline`` of ``peak_kPa`` over ``u`` (``None`` without a table)."""
    top_N: float
    """Largest force in the table, N."""
    limit_N: float
    """Force from which the model is past its limit state (peak ``inf``), N; ``inf`` if none found."""
    rel_error: float
    """Largest relative error measured at the midpoints."""
    exact: object
    """``N (array) -> peak kPa (array)``: the model itself."""

    def __call__(self, N) -> np.ndarray:
        N = np.asarray(N, dtype=float)
        if self.u is None:
            return np.asarray(self.exact(N), dtype=float)
        out = np.empty(N.shape)
        inside = (N >= N_MIN) & (N <= self.top_N)
        out[inside] = self.spline(np.sqrt(N[inside]))
        rest = ~inside
        if np.any(rest):
            beyond = rest & (N >= self.limit_N)
            out[beyond] = np.inf
            other = rest & ~beyond
            if np.any(other):
                out[other] = np.asarray(self.exact(N[other]), dtype=float)
        return out


def _limit_force(exact, lo: float, hi: float) -> float:
    """Smallest force with an infinite peak between a finite ``lo`` and an infinite ``hi``
    (``LIMIT_POINTS`` forces per call; the peak is finite below the limit and infinite from it on)."""
    while hi - lo > 1e-9 * hi:
        N = np.linspace(lo, hi, LIMIT_POINTS + 2)[1:-1]
        finite = np.isfinite(np.asarray(exact(N), dtype=float))
        first = int(np.argmax(~finite)) if not finite.all() else LIMIT_POINTS
        lo = float(N[first - 1]) if first > 0 else lo
        hi = float(N[first]) if first < LIMIT_POINTS else hi
    return hi


def _located_limit(exact, N_cap: float, limit_hint_N: float | None) -> float | None:
    """The smallest force with an infinite peak in ``[N_MIN, N_cap]`` (``inf`` if none); ``None``
    when the peak is infinite already at ``N_MIN``. A hint (the model's own ``limit_force_N``) is
    used when the model confirms it: finite just below, infinite just above (one call of 2 forces)."""
    if limit_hint_N is not None and np.isfinite(limit_hint_N) and N_MIN < limit_hint_N:
        lo, hi = limit_hint_N * (1.0 - 1e-9), limit_hint_N * (1.0 + 1e-9)
        if hi > N_cap:
            ends = np.isfinite(np.asarray(exact(np.array([N_MIN, N_cap])), dtype=float))
            if ends.all():
                return np.inf
        else:
            below, above = np.isfinite(np.asarray(exact(np.array([lo, hi])), dtype=float))
            if below and not above:
                return hi
    probe = np.linspace(N_MIN, N_cap, 257)
    finite = np.isfinite(np.asarray(exact(probe), dtype=float))
    if finite.all():
        return np.inf
    first = int(np.argmax(~finite))
    return None if first == 0 else _limit_force(exact, probe[first - 1], probe[first])


def build_table(exact, N_cap: float, *, k: int = K_POINTS, rel_tol: float = REL_TOL, limit_hint_N: float | None = None) -> PressureTable:
    """Tabulate ``exact`` (N → peak kPa, numpy) on ``[N_MIN, N_cap]`` (see the module docstring).

    ``limit_hint_N``: the model's own limit force, if it reports one (checked, not trusted).
    """
    limit = _located_limit(exact, N_cap, limit_hint_N)
    if limit is None:
        return PressureTable(None, None, None, 0.0, np.inf, np.inf, exact)
    top = min(N_cap, limit * (1.0 - 1e-6))
    for _ in range(6):
        u = np.linspace(np.sqrt(N_MIN), np.sqrt(top), k)
        mid = 0.5 * (u[1:] + u[:-1])
        both = np.asarray(exact(np.concatenate([u, mid]) ** 2), dtype=float)  # one model call: knots, then midpoints
        p, want = both[:k], both[k:]
        if np.all(np.isfinite(both)):
            spline = CubicSpline(u, p)
            err = float(np.max(np.abs(spline(mid) - want) / np.maximum(np.abs(want), 1e-9)))
            if err <= rel_tol:
                return PressureTable(u, p, spline, float(top), float(limit), err, exact)
        top *= 0.9  # the error concentrates near the limit state: keep the top of the range exact
    return PressureTable(None, None, None, 0.0, float(limit), np.inf, exact)
