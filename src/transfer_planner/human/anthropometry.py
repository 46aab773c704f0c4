"""Anthropometry: build the four-link ``HumanModel`` from sex, height and body mass.

Segment parameters come from coefficient tables in the regression form of GB/T 17245-2004,
``Y = b0 + b1·mass_kg + b2·height`` (height in the row's ``height_unit``), shipped as CSV files in
``transfer_planner/data/anthropometry/`` (schema, sources and assumptions in the README there):

* ``de_leva`` (default) — de Leva (1996) proportional model, male and female;
* ``zatsiorsky`` — Zatsiorsky (2002) male regressions of mass and ``moi-ml`` (male only);
* ``shan_bohn_chinese`` — Shan & Bohn (2003) Chinese adults, mass and length, male and female.

A user table of the same schema (e.g. GB/T 17245-2004 coefficients) loads from a path.

Merging into the links of DESIGN.md (all positions measured along the link line from the link's
proximal joint; inertias about the link COM, medio-lateral axis):

* thigh (link 1): both thighs — 2 × mass and 2 × inertia;
* shank (link 2): shank + foot per leg, the foot's COM placed **at the ankle on the link line**
  (its ~5–8 cm anterior offset is neglected), then 2 ×;
* upper body (link 3): trunk (Trunk-2, CERV→MIDH) + both arms; by default each arm lies along the
  trunk with the shoulder at suprasternale level and upper arm, forearm and hand hanging towards
  the hip on the trunk line (see ``ArmPlacement``). The arms' lateral offset from the sagittal
  plane lies along the rotation axis and adds no sagittal inertia; antero-posterior offsets are
  neglected;
* head (link 4): head-neck (Head-2, VERT→CERV), COM from the neck joint.

Segment masses are rescaled so that they sum to the body mass exactly (``rescale_mass``); the
inertias are scaled by the same factor (same geometry, scaled density).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType

from transfer_planner.errors import InputError, check_range
from transfer_planner.human.model import SEXES, ContactSurfaces, HumanModel, Link

__all__ = [
    "ARMS_ALONG_TRUNK",
    "ARMS_FOLDED",
    "ARMS_OVERHEAD",
    "BMI_CLASSES",
    "ArmPlacement",
    "CoefficientTable",
    "Regression",
    "SegmentParameters",
    "bmi",
    "bmi_class",
    "classify_bmi",
    "default_surfaces",
    "from_subject",
    "load_table",
    "segment_parameters",
    "shipped_tables",
    "table_path",
]

# --------------------------------------------------------------------------------------------
# Schema
# --------------------------------------------------------------------------------------------

HEIGHT_RANGE_M = (1.2, 2.2)
"""Allowed stature, m."""
BMI_RANGE = (12.0, 60.0)
"""Allowed body-mass index for ``from_subject``, kg/m²."""
MASS_SUM_TOLERANCE = 0.05
"""Largest relative gap between the table's segment-mass sum and the body mass before the table
is judged to be extrapolating (raised as an InputError instead of being rescaled)."""

COLUMNS = ("sex", "segment", "quantity", "unit", "b0", "b1", "b2", "height_unit")
"""Required CSV columns; ``note`` is the only optional one."""
OPTIONAL_COLUMNS = ("note",)

SEGMENTS = (
    "head", "trunk", "upper_trunk", "middle_trunk", "lower_trunk",
    "upper_arm", "forearm", "hand", "thigh", "shank", "foot",
)
"""Segment names a table may use (one leg / one arm for the limbs)."""
TRUNK_PARTS = ("upper_trunk", "middle_trunk", "lower_trunk")
"""Trunk parts whose masses are summed when a table has no ``trunk`` mass row."""
LIMB_SEGMENTS = ("upper_arm", "forearm", "hand", "thigh", "shank", "foot")
"""Segments that occur twice in the body (both sides)."""
MODEL_SEGMENTS = ("head", "trunk", "upper_arm", "forearm", "hand", "thigh", "shank", "foot")
"""Segments the four-link merge uses."""

LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
QUANTITY_UNITS: Mapping[str, Mapping[str, float | None]] = MappingProxyType({
    # quantity -> unit -> SI factor (None: dimensionless fraction, handled by the quantity)
    "mass": {"kg": 1.0},
    "length": dict(LENGTH_UNITS),
    "com": {"frac": None, **LENGTH_UNITS},
    "r_trans": {"frac": None},
    "moi_ml": {"kg*m2": 1.0, "kg*cm2": 1e-4, "kg*mm2": 1e-6},
    "shoulder": {"frac": None, **LENGTH_UNITS},
})
"""Quantities, their allowed units and the factor to SI. ``com`` is the COM distance from the
segment's proximal joint (fraction of the segment length, or a length); ``r_trans`` the radius of
gyration about the COM, medio-lateral axis, as a fraction of the segment length; ``moi_ml`` the
moment of inertia about that axis; ``shoulder`` (trunk only) the hip-to-shoulder distance along the
trunk (fraction of the trunk length, or a length)."""

_DATA = ("transfer_planner", "data/anthropometry")


@dataclass(frozen=True, slots=True, kw_only=True)
class Regression:
    """One table row: ``Y[unit] = b0 + b1·mass_kg + b2·height[height_unit]``.

    Parameters
    ----------
    unit : str
        Unit of ``Y`` (see ``QUANTITY_UNITS``).
    b0, b1, b2 : float
        Intercept (unit), coefficient per kg body mass (unit/kg), per height unit (unit/height_unit).
    height_unit : str
        ``"m"``, ``"cm"`` or ``"mm"``.
    """

    unit: str
    b0: float
    b1: float
    b2: float
    height_unit: str

    def __post_init__(self) -> None:
        for name in ("b0", "b1", "b2"):
            if not math.isfinite(getattr(self, name)):
                raise InputError(name, getattr(self, name), "must be a finite number")
        if self.height_unit not in LENGTH_UNITS:
            raise InputError("height_unit", self.height_unit, f"allowed values are {', '.join(LENGTH_UNITS)}")

    def evaluate(self, height_m: float, mass_kg: float) -> float:
        """Evaluate the row in its own unit.

        Parameters
        ----------
        height_m : float
            Stature, m (converted to ``height_unit``).
        mass_kg : float
            Body mass, kg.

        Returns
        -------
        float
            ``Y`` in ``unit``.
        """
        height = height_m / LENGTH_UNITS[self.height_unit]
        return self.b0 + self.b1 * mass_kg + self.b2 * height


@dataclass(frozen=True, slots=True, kw_only=True)
class CoefficientTable:
    """A parsed coefficient table.

    Parameters
    ----------
    name : str
        Shipped table name, or the path of a user table.
    rows : Mapping[tuple[str, str, str], Regression]
        ``(sex, segment, quantity) -> Regression``; read-only.
    """

    name: str
    rows: Mapping[tuple[str, str, str], Regression]

    def __post_init__(self) -> None:
        object.__setattr__(self, "rows", MappingProxyType(dict(self.rows)))

    @property
    def sexes(self) -> tuple[str, ...]:
        """Sexes the table has rows for, in ``SEXES`` order."""
        present = {key[0] for key in self.rows}
        return tuple(s for s in SEXES if s in present)

    def get(self, sex: str, segment: str, quantity: str) -> Regression | None:
        """The row for ``(sex, segment, quantity)`` or ``None``."""
        return self.rows.get((sex, segment, quantity))


@dataclass(frozen=True, slots=True, kw_only=True)
class SegmentParameters:
    """Inertial parameters of ONE body segment (one leg / one arm), SI, before merging.

    Parameters
    ----------
    mass_kg : float
        Segment mass, kg (after rescaling when requested).
    length_m : float or None
        Segment length, m (``None`` where the table has none, e.g. a foot with ``moi_ml``).
    com_m : float or None
        COM distance from the segment's proximal joint, m (``None`` if not given; the foot's
        COM is not used by the merge).
    inertia_kgm2 : float
        Moment of inertia about the COM, medio-lateral axis, kg·m².
    """

    mass_kg: float
    length_m: float | None
    com_m: float | None
    inertia_kgm2: float


@dataclass(frozen=True, slots=True, kw_only=True)
class ArmPlacement:
    """Where the arms lie on the upper-body link (hip→neck line).

    Parameters
    ----------
    directions : tuple[int, int, int]
        Direction of upper arm, forearm and hand along the trunk line, each ``-1`` (from its
        proximal joint towards the hip) or ``+1`` (towards the head). ``(-1, -1, -1)``: arms
        hanging along the trunk (default); ``(-1, +1, +1)``: elbows flexed, forearms folded back
        up over the chest; ``(+1, +1, +1)``: arms raised overhead along the trunk line.
    shoulder_from_hip_m : float or None
        Hip-to-shoulder distance along the trunk line, m. ``None``: the table's ``shoulder`` row
        (de Leva suprasternale level, 0.3055 H male).
    """

    directions: tuple[int, int, int] = (-1, -1, -1)
    shoulder_from_hip_m: float | None = None

    def __post_init__(self) -> None:
        d = tuple(self.directions)
        if len(d) != 3 or any(x not in (-1, 1) for x in d):
            raise InputError("arms.directions", self.directions, "three entries, each -1 or +1")
        object.__setattr__(self, "directions", d)
        s = self.shoulder_from_hip_m
        if s is not None and not (isinstance(s, (int, float)) and math.isfinite(s) and s > 0):
            raise InputError("arms.shoulder_from_hip_m", s, "must be a finite number > 0 or None")


ARMS_ALONG_TRUNK = ArmPlacement()
"""Arms hanging along the trunk from the shoulder towards the hip (default)."""
ARMS_FOLDED = ArmPlacement(directions=(-1, 1, 1))
"""Upper arms along the trunk, forearms and hands folded back up over the chest."""
ARMS_OVERHEAD = ArmPlacement(directions=(1, 1, 1))
"""Arms raised along the trunk line beyond the shoulders."""

# --------------------------------------------------------------------------------------------
# Contact surfaces (stature fractions; see data/anthropometry/README.md "Contact surfaces")
# --------------------------------------------------------------------------------------------

BACK_WIDTH_PER_H = 0.191
"""Back contact length / stature: trunk breadth below the shoulders taken as the hip width 0.191 H
(Drillis & Contini); the 0.259 H shoulder width includes the deltoids, which the forearm under the
back does not load. Assumption."""
THIGH_WIDTH_PER_H = 0.191
"""Contact length across both thighs / stature: two thighs side by side span about the hip width
0.191 H (Drillis & Contini). Assumption."""
E_THIGH_PER_H = 0.048
"""Posterior thigh surface offset from the hip–knee line / stature: a thigh radius, a quarter of
the hip width (two round thighs side by side = 0.191 H); cross-check: a 1050 kg/m³ cylinder of the
de Leva male thigh mass and length has radius 0.0495 H. Assumption."""
E_BACK_PER_H = 0.030
"""Posterior back surface offset from the hip–C7 line / stature: the line runs ~0.055 H in front
of the back surface at the hip joint centres (half the pelvis depth) and at the skin at C7
(cervicale is a surface landmark); 0.03 H is the value over the mid-back where the forearm goes.
Assumption."""


def default_surfaces(height_m: float) -> ContactSurfaces:
    """Contact surfaces from stature fractions.

    Parameters
    ----------
    height_m : float
        Stature, m (1.2–2.2).

    Returns
    -------
    ContactSurfaces
        ``e_back_m = 0.030 H``, ``e_thigh_m = 0.048 H``, ``back_width_m = 0.191 H``,
        ``thigh_width_m = 0.191 H`` (assumptions documented on the module constants and in
        ``data/anthropometry/README.md``).
    """
    h = check_range("height_m", height_m, *HEIGHT_RANGE_M, "m")
    return ContactSurfaces(
        e_back_m=E_BACK_PER_H * h,
        e_thigh_m=E_THIGH_PER_H * h,
        back_width_m=BACK_WIDTH_PER_H * h,
        thigh_width_m=THIGH_WIDTH_PER_H * h,
    )


# --------------------------------------------------------------------------------------------
# BMI (WS/T 428-2013)
# --------------------------------------------------------------------------------------------

BMI_CLASSES = ("underweight", "normal", "overweight", "obese")
"""WS/T 428-2013 classes: < 18.5, [18.5, 24), [24, 28), ≥ 28 kg/m²."""
_BMI_BOUNDS = (18.5, 24.0, 28.0)


def _check_mass(mass_kg: float) -> float:
    try:
        m = float(mass_kg)
    except (TypeError, ValueError):
        raise InputError("mass_kg", mass_kg, "must be a finite number > 0 kg") from None
    if not (math.isfinite(m) and m > 0):
        raise InputError("mass_kg", m, "must be a finite number > 0 kg")
    return m


def bmi(height_m: float, mass_kg: float) -> float:
    """Body-mass index.

    Parameters
    ----------
    height_m : float
        Stature, m (1.2–2.2).
    mass_kg : float
        Body mass, kg (finite, > 0).

    Returns
    -------
    float
        ``mass_kg / height_m**2``, kg/m².
    """
    h = check_range("height_m", height_m, *HEIGHT_RANGE_M, "m")
    return _check_mass(mass_kg) / (h * h)


def classify_bmi(bmi_kg_m2: float) -> str:
    """WS/T 428-2013 class of a BMI value.

    Parameters
    ----------
    bmi_kg_m2 : float
        Body-mass index, kg/m² (finite, > 0). Rounded to 9 decimals first, so that a BMI computed
        as ``24 * h**2 / h**2`` is not pushed below a boundary by floating-point noise.

    Returns
    -------
    str
        One of ``BMI_CLASSES``.
    """
    try:
        b = float(bmi_kg_m2)
    except (TypeError, ValueError):
        raise InputError("bmi", bmi_kg_m2, "must be a finite number > 0 kg/m^2") from None
    if not (math.isfinite(b) and b > 0):
        raise InputError("bmi", bmi_kg_m2, "must be a finite number > 0 kg/m^2")
    b = round(b, 9)
    for bound, name in zip(_BMI_BOUNDS, BMI_CLASSES):
        if b < bound:
            return name
    return BMI_CLASSES[-1]


def bmi_class(height_m: float, mass_kg: float) -> str:
    """WS/T 428-2013 weight class of an adult.

    Parameters
    ----------
    height_m : float
        Stature, m (1.2–2.2).
    mass_kg : float
        Body mass, kg.

    Returns
    -------
    str
        ``"underweight"`` (< 18.5), ``"normal"`` ([18.5, 24)), ``"overweight"`` ([24, 28)) or
        ``"obese"`` (≥ 28 kg/m²).
    """
    return classify_bmi(bmi(height_m, mass_kg))


# --------------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------------


def shipped_tables() -> tuple[str, ...]:
    """Names of the tables shipped with the package (sorted)."""
    folder = resources.files(_DATA[0]).joinpath(_DATA[1])
    return tuple(sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".csv")))


def table_path(name: str) -> Path:
    """Path of a shipped table file.

    Parameters
    ----------
    name : str
        Shipped table name (see ``shipped_tables``).

    Returns
    -------
    pathlib.Path
        The CSV file.
    """
    if name not in shipped_tables():
        raise InputError("table", name, f"shipped tables are {', '.join(shipped_tables())}, or give a path to a .csv file")
    return Path(str(resources.files(_DATA[0]).joinpath(_DATA[1], f"{name}.csv")))


def _parse(text: str, name: str) -> CoefficientTable:
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError("table", name, "file has no header row and no data")
    reader = csv.DictReader(lines)
    header = [c.strip() for c in (reader.fieldnames or [])]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError("table", name, f"missing columns: {', '.join(missing)} (required: {','.join(COLUMNS)})")
    extra = [c for c in header if c not in COLUMNS + OPTIONAL_COLUMNS]
    if extra:
        raise InputError("table", name, f"unknown columns: {', '.join(extra)} (allowed: {','.join(COLUMNS + OPTIONAL_COLUMNS)})")
    rows: dict[tuple[str, str, str], Regression] = {}
    for lineno, raw in enumerate(reader, start=2):
        rec = {k.strip(): (v or "").strip() for k, v in raw.items() if k is not None}
        where = f"data row {lineno - 1}"
        sex, seg, qty, unit = rec["sex"], rec["segment"], rec["quantity"], rec["unit"]
        if sex not in SEXES:
            raise InputError("table", name, f"{where}: sex {sex!r} not in {', '.join(SEXES)}")
        if seg not in SEGMENTS:
            raise InputError("table", name, f"{where}: segment {seg!r} not in {', '.join(SEGMENTS)}")
        if qty not in QUANTITY_UNITS:
            raise InputError("table", name, f"{where}: quantity {qty!r} not in {', '.join(QUANTITY_UNITS)}")
        if unit not in QUANTITY_UNITS[qty]:
            raise InputError("table", name, f"{where}: unit {unit!r} for {qty} not in {', '.join(QUANTITY_UNITS[qty])}")
        if qty == "shoulder" and seg != "trunk":
            raise InputError("table", name, f"{where}: quantity shoulder is only defined for segment trunk")
        if rec["height_unit"] not in LENGTH_UNITS:
            raise InputError("table", name, f"{where}: height_unit {rec['height_unit']!r} not in {', '.join(LENGTH_UNITS)}")
        coef = []
        for col in ("b0", "b1", "b2"):
            try:
                x = float(rec[col])
            except ValueError:
                x = math.nan
            if not math.isfinite(x):
                raise InputError("table", name, f"{where}: {col} = {rec[col]!r} is not a finite number")
            coef.append(x)
        key = (sex, seg, qty)
        if key in rows:
            raise InputError("table", name, f"{where}: duplicate row for {sex} {seg} {qty}")
        rows[key] = Regression(unit=unit, b0=coef[0], b1=coef[1], b2=coef[2], height_unit=rec["height_unit"])
    if not rows:
        raise InputError("table", name, "file has a header but no data rows")
    table = CoefficientTable(name=name, rows=rows)
    for sex in table.sexes:
        _check_complete(table, sex)
    return table


def _check_complete(table: CoefficientTable, sex: str) -> None:
    """Raise an InputError naming every row the merge needs and the table lacks."""
    missing: list[str] = []

    def has(seg: str, q: str) -> bool:
        return table.get(sex, seg, q) is not None

    for seg in MODEL_SEGMENTS:
        if seg == "trunk":
            parts = [p for p in TRUNK_PARTS if has(p, "mass")]
            if has("trunk", "mass") and parts:
                raise InputError("table", table.name, f"{sex}: give either a trunk mass row or trunk-part mass rows, not both")
            if not has("trunk", "mass") and not parts:
                missing.append("trunk mass (or upper/middle/lower_trunk mass)")
        elif not has(seg, "mass"):
            missing.append(f"{seg} mass")
        inertia = [q for q in ("r_trans", "moi_ml") if has(seg, q)]
        if len(inertia) == 2:
            raise InputError("table", table.name, f"{sex}: {seg} has both r_trans and moi_ml rows; give one")
        if not inertia:
            missing.append(f"{seg} r_trans or moi_ml")
        needs_length = seg != "foot" or inertia == ["r_trans"]
        if needs_length and not has(seg, "length"):
            missing.append(f"{seg} length")
        if seg != "foot" and not has(seg, "com"):
            missing.append(f"{seg} com")
    if not has("trunk", "shoulder"):
        missing.append("trunk shoulder")
    if missing:
        raise InputError("table", table.name, f"missing rows for {sex}: {'; '.join(missing)}")


@lru_cache(maxsize=None)
def _load_shipped(name: str) -> CoefficientTable:
    return _parse(table_path(name).read_text(encoding="utf-8"), name)


def load_table(table: str | os.PathLike[str]) -> CoefficientTable:
    """Load a shipped table by name or a user table by path.

    Parameters
    ----------
    table : str or os.PathLike
        A name from ``shipped_tables()`` or the path of a CSV file of the same schema (a string is
        taken as a path when it contains a path separator or ends in ``.csv``).

    Returns
    -------
    CoefficientTable
        The parsed, completeness-checked table.

    Raises
    ------
    InputError
        Unknown name, missing file, malformed file or missing rows (one line, naming them).
    """
    if isinstance(table, str) and table in shipped_tables():
        return _load_shipped(table)
    is_path = isinstance(table, os.PathLike) or (
        isinstance(table, str) and (table.endswith(".csv") or os.sep in table or "/" in table)
    )
    if not is_path:
        raise InputError("table", table, f"shipped tables are {', '.join(shipped_tables())}, or give a path to a .csv file")
    path = Path(table)
    if not path.is_file():
        raise InputError("table", str(path), "file not found")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("table", str(path), f"cannot read file: {exc}") from None
    return _parse(text, str(path))


# --------------------------------------------------------------------------------------------
# Evaluation and merge
# --------------------------------------------------------------------------------------------


def _check_subject(sex: str, height_m: float, mass_kg: float) -> tuple[float, float]:
    if sex not in SEXES:
        raise InputError("sex", sex, f"allowed values are {', '.join(SEXES)}")
    h = check_range("height_m", height_m, *HEIGHT_RANGE_M, "m")
    m = _check_mass(mass_kg)
    b = round(m / (h * h), 9)  # 9 decimals: a BMI of exactly 12 or 60 is not lost to rounding noise
    if not (BMI_RANGE[0] <= b <= BMI_RANGE[1]):
        raise InputError("mass_kg", m, f"BMI {b:.1f} kg/m^2 at {h:g} m; allowed BMI range is [{BMI_RANGE[0]:g}, {BMI_RANGE[1]:g}]")
    return h, m


def segment_parameters(
    sex: str,
    height_m: float,
    mass_kg: float,
    *,
    table: str | os.PathLike[str] = "de_leva",
    rescale_mass: bool = True,
) -> dict[str, SegmentParameters]:
    """Per-segment inertial parameters (one leg / one arm), SI, before the four-link merge.

    Parameters
    ----------
    sex : str
        ``"male"`` or ``"female"``.
    height_m : float
        Stature, m (1.2–2.2).
    mass_kg : float
        Body mass, kg (BMI 12–60).
    table : str or os.PathLike
        Shipped table name or path of a user table.
    rescale_mass : bool
        Scale all segment masses (and inertias) by ``mass_kg / Σ segment masses`` so that they sum
        to the body mass. ``False`` returns the table's raw values (e.g. to compare with a
        published worked example).

    Returns
    -------
    dict[str, SegmentParameters]
        Keyed by ``MODEL_SEGMENTS`` (``trunk`` is the sum of the trunk parts where the table has
        them).

    Raises
    ------
    InputError
        Bad subject, unknown table, sex not in the table, or a regression that gives a
        non-positive value or a mass sum more than 5 % off the body mass (extrapolation).
    """
    h, m = _check_subject(sex, height_m, mass_kg)
    tab = load_table(table)
    if sex not in tab.sexes:
        hint = ""
        if tab.name == "zatsiorsky" and sex == "female":
            hint = " (Zatsiorsky's female regression is unreliable and not shipped; use de_leva or shan_bohn_chinese)"
        raise InputError("sex", sex, f"table {tab.name!r} has rows only for {', '.join(tab.sexes)}{hint}")

    def value(seg: str, qty: str) -> tuple[float, str] | None:
        row = tab.get(sex, seg, qty)
        return None if row is None else (row.evaluate(h, m), row.unit)

    def positive(seg: str, qty: str, y: float, unit: str) -> float:
        if not (math.isfinite(y) and y > 0):
            raise InputError(
                "table", tab.name,
                f"{sex} {seg} {qty} = {y:.4g} {unit} at {h:g} m / {m:g} kg is not positive (subject outside the table's range)",
            )
        return y

    raw_mass: dict[str, float] = {}
    for seg in MODEL_SEGMENTS:
        if seg == "trunk" and tab.get(sex, "trunk", "mass") is None:
            raw_mass[seg] = 0.0
            for part in TRUNK_PARTS:
                v = value(part, "mass")
                if v is not None:
                    raw_mass[seg] += positive(part, "mass", *v)
        else:
            raw_mass[seg] = positive(seg, "mass", *value(seg, "mass"))  # type: ignore[misc]
    total = sum(raw_mass[s] * (2 if s in LIMB_SEGMENTS else 1) for s in MODEL_SEGMENTS)
    if abs(total / m - 1.0) > MASS_SUM_TOLERANCE:
        raise InputError(
            "table", tab.name,
            f"{sex} segment masses sum to {total:.2f} kg for {h:g} m / {m:g} kg ({100 * (total / m - 1):+.1f} %, limit "
            f"{100 * MASS_SUM_TOLERANCE:g} %): subject outside the table's range",
        )
    scale = m / total if rescale_mass else 1.0

    out: dict[str, SegmentParameters] = {}
    for seg in MODEL_SEGMENTS:
        mass = raw_mass[seg] * scale
        length = None
        v = value(seg, "length")
        if v is not None:
            length = positive(seg, "length", *v) * LENGTH_UNITS[v[1]]
        com = None
        v = value(seg, "com")
        if v is not None:
            com = v[0] * length if v[1] == "frac" else v[0] * LENGTH_UNITS[v[1]]  # type: ignore[operator]
        v = value(seg, "r_trans")
        if v is not None:
            r = positive(seg, "r_trans", *v) * length  # type: ignore[operator]
            inertia = mass * r * r
        else:
            v = value(seg, "moi_ml")
            inertia = positive(seg, "moi_ml", *v) * QUANTITY_UNITS["moi_ml"][v[1]] * scale  # type: ignore[misc, operator]
        out[seg] = SegmentParameters(mass_kg=mass, length_m=length, com_m=com, inertia_kgm2=inertia)
    return out


def _shoulder_m(tab_name: str | os.PathLike[str], sex: str, h: float, m: float, trunk_length_m: float) -> float:
    row = load_table(tab_name).get(sex, "trunk", "shoulder")
    y = row.evaluate(h, m)  # type: ignore[union-attr]
    return y * trunk_length_m if row.unit == "frac" else y * LENGTH_UNITS[row.unit]  # type: ignore[union-attr]


def _merge(parts: list[tuple[float, float, float]]) -> tuple[float, float, float]:
    """Merge ``(mass, position along the line, inertia about own COM)`` with the parallel-axis theorem."""
    mass = sum(p[0] for p in parts)
    com = sum(p[0] * p[1] for p in parts) / mass
    inertia = sum(p[2] + p[0] * (p[1] - com) ** 2 for p in parts)
    return mass, com, inertia


def from_subject(
    sex: str,
    height_m: float,
    mass_kg: float,
    *,
    table: str | os.PathLike[str] = "de_leva",
    surfaces: ContactSurfaces | None = None,
    arms: ArmPlacement | None = None,
    rescale_mass: bool = True,
    age_group: str = "young",
) -> HumanModel:
    """Build the four-link sagittal ``HumanModel`` of a person.

    Parameters
    ----------
    sex : str
        ``"male"`` or ``"female"``.
    height_m : float
        Stature, m (1.2–2.2).
    mass_kg : float
        Body mass, kg (finite, > 0, BMI 12–60 kg/m²).
    table : str or os.PathLike
        ``"de_leva"`` (default), ``"zatsiorsky"`` (male only), ``"shan_bohn_chinese"``, or the
        path of a user CSV table of the same schema.
    surfaces : ContactSurfaces or None
        Contact surfaces; ``None`` uses ``default_surfaces(height_m)``.
    arms : ArmPlacement or None
        Arm placement on the upper-body link; ``None`` = ``ARMS_ALONG_TRUNK``.
    rescale_mass : bool
        Rescale the segment masses (and inertias) to sum to ``mass_kg`` (default ``True``).
    age_group : str
        One of ``model.AGE_GROUPS`` (strength data); not used by the segment parameters.

    Returns
    -------
    HumanModel
        Links thigh (both legs), shank + foot (both legs), upper body (trunk + both arms),
        head-neck; ``com_m`` from each link's proximal joint (hip, knee, hip, neck), inertias
        about the link COM for sagittal rotation, kg·m².

    Raises
    ------
    InputError
        Bad sex, height, mass or BMI; unknown or malformed table; sex not covered by the table.

    Examples
    --------
    >>> model = from_subject("male", 1.741, 73.0)
    >>> round(model.thigh.length_m, 4), round(model.head.mass_kg / 73.0, 4)
    (0.4222, 0.0694)
    """
    h, m = _check_subject(sex, height_m, mass_kg)
    arms = ARMS_ALONG_TRUNK if arms is None else arms
    if not isinstance(arms, ArmPlacement):
        raise InputError("arms", arms, "must be an ArmPlacement or None")
    if surfaces is None:
        surfaces = default_surfaces(h)
    elif not isinstance(surfaces, ContactSurfaces):
        raise InputError("surfaces", surfaces, "must be a ContactSurfaces or None")
    seg = segment_parameters(sex, h, m, table=table, rescale_mass=rescale_mass)

    th = seg["thigh"]
    thigh = Link(mass_kg=2 * th.mass_kg, length_m=th.length_m, com_m=th.com_m, inertia_kgm2=2 * th.inertia_kgm2)

    sh, ft = seg["shank"], seg["foot"]
    ms, cs, js = _merge([(sh.mass_kg, sh.com_m, sh.inertia_kgm2), (ft.mass_kg, sh.length_m, ft.inertia_kgm2)])
    shank = Link(mass_kg=2 * ms, length_m=sh.length_m, com_m=cs, inertia_kgm2=2 * js)

    tr = seg["trunk"]
    shoulder = arms.shoulder_from_hip_m
    if shoulder is None:
        shoulder = _shoulder_m(table, sex, h, m, tr.length_m)
    parts = [(tr.mass_kg, tr.com_m, tr.inertia_kgm2)]
    joint = shoulder
    for name, direction in zip(("upper_arm", "forearm", "hand"), arms.directions):
        s = seg[name]
        parts.append((2 * s.mass_kg, joint + direction * s.com_m, 2 * s.inertia_kgm2))
        joint += direction * s.length_m
    mu, cu, ju = _merge(parts)
    upper_body = Link(mass_kg=mu, length_m=tr.length_m, com_m=cu, inertia_kgm2=ju)

    hd = seg["head"]
    head = Link(mass_kg=hd.mass_kg, length_m=hd.length_m, com_m=hd.com_m, inertia_kgm2=hd.inertia_kgm2)

    name = table if isinstance(table, str) and table in shipped_tables() else str(table)
    return HumanModel(
        thigh=thigh, shank=shank, upper_body=upper_body, head=head, surfaces=surfaces,
        sex=sex, height_m=h, mass_kg=m, table=name, age_group=age_group,
    )
