"""Nominal pressure with an uncertainty band from the low/high tissue and pad parameters.

The band is the range of the fast model over every corner of the parameter box (each uncertain
parameter at its low or high value: at most 2^5 = 32 evaluations), so it does not assume which
way a parameter moves the pressure. Per-region parameters come from ``data/tissue/`` through
:mod:`.tissue` (tissue modulus and thickness scaled with BMI and sex; pad radius, cover
thickness and cover modulus).

Context values reported beside a pressure (not limits): capillary closing pressure ~32 mmHg
(Landis 1930, via data/tissue), ISO/TS 15066 quasi-static pain-onset pressures (back/shoulders
1.6–2.1 MPa, thigh muscle 2.5 MPa; recalled values, not verified against the standard).
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from transfer_planner.conventions import MMHG_PER_PA
from transfer_planner.errors import InputError
from transfer_planner.pressure.model import (
    ContactParams,
    ContactPressure,
    FastPressureModel,
    PressureStatus,
    contact_pressure,
    effective_cover_modulus,
)

CAPILLARY_CLOSING_MMHG = 32.0
"""Capillary closing pressure (Landis 1930), context only."""
ISO_TS_15066_CONTEXT = {
    "back": "ISO/TS 15066 back/shoulders quasi-static: 210 N; shoulder joint 160 N/cm² (1.6 MPa), 5th lumbar vertebra 210 N/cm² (2.1 MPa) (recalled, not verified)",
    "thigh": "ISO/TS 15066 thighs/knees quasi-static: 220 N; thigh muscle 250 N/cm² (2.5 MPa) (recalled, not verified)",
}

_VARIED = ("pad_radius_m", "cover_thickness_m", "cover_modulus_Pa", "tissue_modulus_Pa", "tissue_thickness_m")


@dataclass(frozen=True, slots=True)
class ContactParamsBand:
    """Nominal contact parameters with a (low, high) range per parameter (SI)."""

    nominal: ContactParams
    ranges: tuple[tuple[str, float, float], ...]  # (field, low, high)

    def __post_init__(self) -> None:
        for name, lo, hi in self.ranges:
            if name not in _VARIED:
                raise InputError("band.field", name, f"one of {', '.join(_VARIED)}")
            nom = getattr(self.nominal, name)
            if not (lo <= nom <= hi):
                raise InputError(f"band.{name}", (lo, nom, hi), "need low <= nominal <= high")

    def corners(self) -> list[ContactParams]:
        """Every combination of low/high values (the nominal for parameters without a range)."""
        names = [n for n, lo, hi in self.ranges if hi > lo]
        vals = {n: (lo, hi) for n, lo, hi in self.ranges}
        out = []
        for combo in itertools.product((0, 1), repeat=len(names)):
            kw = {n: vals[n][c] for n, c in zip(names, combo)}
            t = kw.get("cover_thickness_m", self.nominal.cover_thickness_m)
            R = kw.get("pad_radius_m", self.nominal.pad_radius_m)
            if t > 0.5 * R:
                continue
            out.append(replace(self.nominal, **kw))
        return out


@dataclass(frozen=True, slots=True)
class PressureBand:
    """Nominal result and the band (min/max over the nominal and the corners), batch arrays.

    ``complete`` is False where a corner is past a limit state: its values are NaN (the model
    does not extrapolate) and the band is over the remaining corners, so it understates the
    uncertainty there (typically soft tissue that has bottomed out at this load).
    """

    nominal: ContactPressure
    peak_low_Pa: Any
    peak_high_Pa: Any
    mean_low_Pa: Any
    mean_high_Pa: Any
    half_width_low_m: Any
    half_width_high_m: Any
    complete: Any

    def summary(self, index: Any = ()) -> dict:
        """Report entry (kPa and mmHg, with the context values) for one sample of the batch.

        A value past a limit state (NaN or infinite: the model does not extrapolate) is ``None``
        (JSON ``null``); ``status`` and ``limit_state`` name the state.
        """
        def at(x, scale=1.0):
            v = float(np.asarray(x)[index] if np.ndim(x) else x) * scale
            return v if math.isfinite(v) else None

        nom = self.nominal
        return {
            "peak_kPa": {"nominal": at(nom.peak_kPa), "low": at(self.peak_low_Pa, 1e-3), "high": at(self.peak_high_Pa, 1e-3)},
            "peak_mmHg": {"nominal": at(nom.peak_mmHg), "low": at(self.peak_low_Pa, MMHG_PER_PA), "high": at(self.peak_high_Pa, MMHG_PER_PA)},
            "mean_kPa": {"nominal": at(nom.mean_kPa), "low": at(self.mean_low_Pa, 1e-3), "high": at(self.mean_high_Pa, 1e-3)},
            "half_width_mm": {"nominal": at(nom.half_width_m, 1e3), "low": at(self.half_width_low_m, 1e3), "high": at(self.half_width_high_m, 1e3)},
            "indentation_mm": at(nom.indentation_m, 1e3),
            "status": PressureStatus(int(np.asarray(nom.status)[index])).name,
            "band_complete": bool(np.asarray(self.complete)[index]),
            "limit_force_N": at(nom.limit_force_N),
            "limit_state": nom.limit_state.name,
            "context": {"capillary_closing_mmHg": CAPILLARY_CLOSING_MMHG},
        }


def pressure_band(N_N, contact_length_m: float, band: ContactParamsBand, model: FastPressureModel | None = None) -> PressureBand:
    """Nominal pressure and its band for normal force(s) ``N_N`` (numpy)."""
    nominal = contact_pressure(N_N, contact_length_m, band.nominal, model)
    res = [nominal] + [contact_pressure(N_N, contact_length_m, p, model) for p in band.corners()]
    stack = lambda name: np.stack([np.asarray(getattr(r, name), dtype=float) for r in res])  # noqa: E731
    pk, mn, bw = stack("peak_Pa"), stack("mean_Pa"), stack("half_width_m")
    complete = ~np.any(np.isnan(pk), axis=0)
    with warnings.catch_warnings():  # all-NaN columns (every corner past a limit) stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        vals = [np.nanmin(pk, 0), np.nanmax(pk, 0), np.nanmin(mn, 0), np.nanmax(mn, 0), np.nanmin(bw, 0), np.nanmax(bw, 0)]
    vals = [float(v) if v.ndim == 0 else v for v in vals]
    return PressureBand(nominal, *vals, complete=bool(complete) if complete.ndim == 0 else complete)


def region_band(region: str, bmi: float, sex: str, height_m: float = 1.70, params=None) -> ContactParamsBand:
    """Contact parameters of ``region`` (back, thigh) for a subject, from ``data/tissue/``.

    Tissue modulus and thickness follow the subject (BMI, sex, height); pad radius, cover
    thickness and cover modulus are the pad's bands. The cover is a bonded silicone at nominal
    (Poisson 0.49): its compressive (Winkler) modulus is the thin-layer estimate of
    :func:`.model.effective_cover_modulus` at a half-width of R/2; the low end is a foam of the
    low modulus (Poisson 0, Winkler modulus = E), the high end a silicone of the high modulus.
    """
    from transfer_planner.pressure.tissue import load_tissue_parameters, tissue_modulus_Pa, tissue_thickness_m

    p = params or load_tissue_parameters()
    E = tissue_modulus_Pa(region, bmi, sex, height_m, p)
    h = tissue_thickness_m(region, bmi, sex, height_m, p)
    R, t, Ec, nuc = (p.pad[k] for k in ("outer_radius", "cover_thickness", "cover_modulus", "cover_poisson_ratio"))
    ec = lambda e, nu: effective_cover_modulus(e, nu, t.nominal, 0.5 * R.nominal)  # noqa: E731
    ec_lo, ec_nom, ec_hi = ec(Ec.low, nuc.low), ec(Ec.nominal, nuc.nominal), ec(Ec.high, nuc.high)
    nominal = ContactParams(
        pad_radius_m=R.nominal, cover_thickness_m=t.nominal, cover_modulus_Pa=ec_nom,
        tissue_modulus_Pa=float(E.nominal), tissue_thickness_m=float(h.nominal), name=region,
    )
    ranges = (
        ("pad_radius_m", R.low, R.high),
        ("cover_thickness_m", t.low, t.high),
        ("cover_modulus_Pa", min(ec_lo, ec_nom), max(ec_hi, ec_nom)),
        ("tissue_modulus_Pa", float(E.low), float(E.high)),
        ("tissue_thickness_m", float(h.low), float(h.high)),
    )
    return ContactParamsBand(nominal, ranges)


def hertz_region(params: ContactParams, tissue_poisson: float = 0.49, cover_poisson: float = 0.0):
    """The named Hertz comparison for the same contact: ``1/E* = (1-nu_c²)/E_c + (1-nu_t²)/E_t``
    (cover and tissue in series as one half-space; only the comparison, not the model)."""
    from transfer_planner.pressure.hertz import PressureRegion

    inv = (1.0 - tissue_poisson**2) / params.tissue_modulus_Pa
    if params.cover_thickness_m > 0:
        inv += (1.0 - cover_poisson**2) / params.cover_modulus_Pa
    return PressureRegion(cover_radius_m=params.pad_radius_m, effective_modulus_Pa=1.0 / inv)


def fixed_pad_band(band: ContactParamsBand) -> ContactParamsBand:
    """The same band with the pad (radius, cover) fixed at nominal: the patient's uncertainty only."""
    keep = tuple(r for r in band.ranges if r[0] in ("tissue_modulus_Pa", "tissue_thickness_m"))
    return ContactParamsBand(band.nominal, keep)

