"""Contact loads over time for the report: peak pressure (with the model's band) and friction utilization.

The series are ``timing.transfer.contact_series``: at every sample where the patient is carried
(``carried``), the loads of the moving patient (``timing.limits.HumanLimits.loads``: exact inertia,
quasi-static closure) and the plan's pressure model; NaN elsewhere (the person lies on the bed or
sits on the chair, and the pads carry nothing the model describes). Added here: the pressure
model's low/high band at the same loads, and the peak of each region with its band and time.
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
    """Loads, pressures and friction utilization of ``trajectory`` (module docstring), with the pressure band.

    ``trajectory``: ``timing.transfer.TransferTrajectory``; the series are ``transfer.contact_series``'s
    (the same numbers as the timing plots), the band is the pressure model's (``planning.paths.pressure_band``).
    ``human_limits``: ``HumanLimits`` of the plan (pass the one the verification used).
    """
    from transfer_planner.timing.transfer import contact_series

    c = contact_series(trajectory, human_limits)
    carried = np.asarray(trajectory.carried, bool)
    band = {}
    for r in REGIONS:
        N = c[f"N_{r}_N"][carried]
        b = pressure_band(human_limits.pressure, r, np.maximum(N, 0.0), human_limits.contact_length_m(r)) if N.size else None
        if b is not None:
            lo, hi = np.full(carried.shape, np.nan), np.full(carried.shape, np.nan)
            lo[carried], hi[carried] = 1e-3 * np.broadcast_to(b[0], N.shape), 1e-3 * np.broadcast_to(b[1], N.shape)
            band[r] = (lo, hi)
    frozen = MappingProxyType
    return LoadCurves(t_s=np.asarray(c["t_s"], float), carried=carried,
                      normal_N=frozen({r: c[f"N_{r}_N"] for r in REGIONS}),
                      peak_kPa=frozen({r: c[f"pressure_{r}_kPa"] for r in REGIONS}), band_kPa=frozen(band),
                      limit_kPa=frozen({r: 1e-3 * float(human_limits.pressure_limit_Pa[r]) for r in REGIONS}),
                      friction_utilization=frozen({r: c[f"friction_{r}"] for r in REGIONS}),
                      friction_limit=1.0 - float(human_limits.friction_safety_margin), N_min_N=float(human_limits.N_min_N))
