"""Contact loads over time for the report: peak pressure (with the model's band) and friction utilization.

Evaluated at every sample of the trajectory where the patient is carried (``carried``), with the
loads of the moving patient (``timing.limits.HumanLimits.loads``: exact inertia, quasi-static
closure) and the plan's pressure model; NaN elsewhere (the person lies on the bed or sits on the
chair, and the pads carry nothing the model describes).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from transfer_planner.planning.paths import pressure_band
from transfer_planner.timing.limits import REGIONS

__all__ = ["LoadCurves", "PeakPressure", "load_curves"]


@dataclass(frozen=True, slots=True)
class PeakPressure:
    """The highest peak pressure of one region over the carried samples.

    Attributes
    ----------
    region : str
    peak_kPa : float
        NaN when nothing is carried.
    band_low_kPa, band_high_kPa : float
        The pressure model's band at that sample (NaN without a band).
    time_s : float
    limit_kPa : float
    """

    region: str
    peak_kPa: float
    band_low_kPa: float
    band_high_kPa: float
    time_s: float
    limit_kPa: float


@dataclass(frozen=True, slots=True, eq=False)
class LoadCurves:
    """Time series at the trajectory's samples (each ``(n,)``; NaN where not carried).

    Attributes
    ----------
    t_s : ndarray
    carried : ndarray of bool
    normal_N : Mapping[str, ndarray]
        Region → normal force, N.
    peak_kPa : Mapping[str, ndarray]
        Region → peak contact pressure, kPa.
    band_kPa : Mapping[str, tuple of ndarray]
        Region → ``(low, high)`` peak pressure, kPa (absent for a model without a band).
    limit_kPa : Mapping[str, float]
    friction_utilization : Mapping[str, ndarray]
        Region → ``|f| / (mu N)``.
    friction_limit : float
        ``1 - friction_safety_margin``: the bound on the utilization.
    N_min_N : float
    """

    t_s: np.ndarray
    carried: np.ndarray
    normal_N: Mapping[str, np.ndarray]
    peak_kPa: Mapping[str, np.ndarray]
    band_kPa: Mapping[str, tuple[np.ndarray, np.ndarray]]
    limit_kPa: Mapping[str, float]
    friction_utilization: Mapping[str, np.ndarray]
    friction_limit: float
    N_min_N: float

    def peak(self, region: str) -> PeakPressure:
        """The worst carried sample of ``region`` (its band, time and limit)."""
        p = self.peak_kPa[region]
        lim = self.limit_kPa[region]
        if not np.any(np.isfinite(p)):
            return PeakPressure(region, float("nan"), float("nan"), float("nan"), float("nan"), lim)
        k = int(np.nanargmax(p))
        lo, hi = self.band_kPa.get(region, (np.full_like(p, np.nan), np.full_like(p, np.nan)))
        return PeakPressure(region, float(p[k]), float(lo[k]), float(hi[k]), float(self.t_s[k]), lim)


def load_curves(trajectory, human_limits) -> LoadCurves:
    """Loads, pressures and friction utilization of ``trajectory`` (module docstring).

    ``trajectory``: ``t_s`` (n,), ``q``/``qd``/``qdd`` (n, dof) laid out as ``trajectory.layout``,
    ``carried`` (n,) bool. ``human_limits``: ``HumanLimits`` of the plan.
    """
    t = np.asarray(trajectory.t_s, float)
    carried = np.asarray(trajectory.carried, bool)
    n, hb = t.size, trajectory.layout.human
    nan = np.full(n, np.nan)
    normal, peak, band, util = {}, {}, {}, {}
    if np.any(carried):
        q, qd, qdd = (np.asarray(a, float)[carried][:, hb] for a in (trajectory.q, trajectory.qd, trajectory.qdd))
        L = human_limits.loads(q, qd, qdd)
    for r in REGIONS:
        normal[r], peak[r], util[r] = nan.copy(), nan.copy(), nan.copy()
        if not np.any(carried):
            continue
        N, f = L.normal(r), L.friction(r)
        width = human_limits.contact_length_m(r)
        Np = np.maximum(N, 0.0)
        normal[r][carried] = N
        peak[r][carried] = 1e-3 * np.broadcast_to(np.asarray(human_limits.pressure.evaluate(r, Np, width).peak_Pa, float), N.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            util[r][carried] = np.abs(f) / (human_limits.mu * N)
        b = pressure_band(human_limits.pressure, r, Np, width)
        if b is not None:
            lo, hi = nan.copy(), nan.copy()
            lo[carried], hi[carried] = 1e-3 * np.broadcast_to(b[0], N.shape), 1e-3 * np.broadcast_to(b[1], N.shape)
            band[r] = (lo, hi)
    frozen = MappingProxyType
    return LoadCurves(t_s=t, carried=carried, normal_N=frozen(normal), peak_kPa=frozen(peak), band_kPa=frozen(band),
                      limit_kPa=frozen({r: 1e-3 * float(human_limits.pressure_limit_Pa[r]) for r in REGIONS}),
                      friction_utilization=frozen(util), friction_limit=1.0 - float(human_limits.friction_safety_margin),
                      N_min_N=float(human_limits.N_min_N))
