"""Anthropometry: tables, worked examples, parallel-axis merge, BMI classes, validation.

Known-answer numbers are typed in here from the publications (de Leva 1996 Tables 4/5,
Zatsiorsky 2002 Table A2.6, Shan & Bohn 2003), independently of the shipped CSV files.
Tolerances: de Leva values are reproduced to the digits the paper prints (1e-6 relative on
lengths, 1e-4 relative where mass rescaling by 100/99.99 % enters); worked examples to the
rounding of the published checks (0.01 kg, 0.1 cm, 1 kg·cm²).
"""

from __future__ import annotations

import math

import pytest

from transfer_planner.errors import InputError
from transfer_planner.human import anthropometry as anth
from transfer_planner.human.anthropometry import (
    ARMS_FOLDED,
    ARMS_OVERHEAD,
    ArmPlacement,
    bmi,
    bmi_class,
    from_subject,
    load_table,
    segment_parameters,
    shipped_tables,
    table_path,
)
from transfer_planner.human.model import ContactSurfaces

TABLE_SEXES = [
    ("de_leva", "male"),
    ("de_leva", "female"),
    ("zatsiorsky", "male"),
    ("shan_bohn_chinese", "male"),
    ("shan_bohn_chinese", "female"),
]
SUBJECTS = [(1.741, 73.0), (1.55, 45.0), (1.60, 80.0), (1.72, 70.0), (1.85, 110.0), (1.95, 68.0)]
LIMBS = ("upper_arm", "forearm", "hand", "thigh", "shank", "foot")


def raw_sum(params):
    return sum(p.mass_kg * (2 if name in LIMBS else 1) for name, p in params.items())


def test_shipped_tables():
    assert set(shipped_tables()) == {"de_leva", "zatsiorsky", "shan_bohn_chinese"}
    for name in shipped_tables():
        text = table_path(name).read_text(encoding="utf-8")
        assert text.startswith("#") and "Source" in text  # header cites the source


@pytest.mark.parametrize("table,sex", TABLE_SEXES)
@pytest.mark.parametrize("height_m,mass_kg", SUBJECTS)
def test_segment_masses_sum_to_body_mass(table, sex, height_m, mass_kg):
    model = from_subject(sex, height_m, mass_kg, table=table)
    assert model.total_mass_kg == pytest.approx(mass_kg, rel=1e-12)  # rescaled: exact
    raw = raw_sum(segment_parameters(sex, height_m, mass_kg, table=table, rescale_mass=False))
    assert raw == pytest.approx(mass_kg, rel=0.01)  # the tables themselves: within 1 %
    for link in model.links:
        assert 0 < link.com_m < link.length_m
    assert model.table == table


def test_de_leva_male_reference():
    h, m = 1.741, 73.0
    model = from_subject("male", h, m)
    assert model.thigh.length_m == pytest.approx(0.4222, rel=1e-6)
    assert model.shank.length_m == pytest.approx(0.4403, rel=1e-6)
    assert model.upper_body.length_m == pytest.approx(0.6033, rel=1e-6)
    assert model.head.length_m == pytest.approx(0.2429, rel=1e-6)
    assert model.head.mass_kg / m == pytest.approx(0.0694, rel=1e-9)
    assert model.thigh.mass_kg / m == pytest.approx(2 * 0.1416, rel=1e-9)
    assert model.shank.mass_kg / m == pytest.approx(2 * (0.0433 + 0.0137), rel=1e-9)
    assert model.upper_body.mass_kg / m == pytest.approx(0.5334, rel=1e-9)
    # COM from the proximal joint: thigh from the hip; head from the neck = (1 - 0.5002) l
    assert model.thigh.com_m == pytest.approx(0.4095 * 0.4222, rel=1e-6)
    assert model.head.com_m == pytest.approx((1 - 0.5002) * 0.2429, rel=1e-6)
    # r_Trans-based inertia: I = m (r l)^2, both thighs
    assert model.thigh.inertia_kgm2 == pytest.approx(2 * 0.1416 * m * (0.329 * 0.4222) ** 2, rel=1e-6)
    assert model.head.inertia_kgm2 == pytest.approx(0.0694 * m * (0.315 * 0.2429) ** 2, rel=1e-6)
    # proportional model scales with stature
    taller = from_subject("male", 1.90, 73.0)
    assert taller.thigh.length_m == pytest.approx(0.4222 * 1.90 / 1.741, rel=1e-6)


def test_de_leva_female_reference():
    h, m = 1.735, 61.9
    model = from_subject("female", h, m)
    scale = 100 / 99.99  # female mass fractions sum to 99.99 %
    assert model.thigh.length_m == pytest.approx(0.3685, rel=1e-6)
    assert model.shank.length_m == pytest.approx(0.4386, rel=1e-6)
    assert model.head.mass_kg == pytest.approx(0.0668 * m * scale, rel=1e-4)
    assert model.head.com_m == pytest.approx((1 - 0.4841) * 0.2437, rel=1e-6)
    assert model.thigh.inertia_kgm2 == pytest.approx(2 * 0.1478 * m * scale * (0.364 * 0.3685) ** 2, rel=1e-4)


def test_zatsiorsky_worked_example():
    """73 kg / 174.1 cm reproduces Zatsiorsky's mean table (biomechanics-facts 1.1)."""
    p = segment_parameters("male", 1.741, 73.0, table="zatsiorsky", rescale_mass=False)
    assert p["thigh"].mass_kg == pytest.approx(10.42, abs=0.005)
    assert p["head"].mass_kg == pytest.approx(5.03, abs=0.005)
    assert p["thigh"].inertia_kgm2 * 1e4 == pytest.approx(1997, abs=1.0)  # kg·cm², moi-ml
    assert raw_sum(p) == pytest.approx(73.13, abs=0.01)
    # hand computation of the thigh regression rows
    assert p["thigh"].mass_kg == pytest.approx(-2.649 + 0.1463 * 73 + 0.0137 * 174.1, rel=1e-12)
    assert p["thigh"].inertia_kgm2 == pytest.approx((-3690 + 32.02 * 73 + 19.24 * 174.1) * 1e-4, rel=1e-12)
    # lengths from de Leva
    assert p["thigh"].length_m == pytest.approx(0.4222, rel=1e-6)
    model = from_subject("male", 1.741, 73.0, table="zatsiorsky")
    assert model.thigh.inertia_kgm2 == pytest.approx(2 * 0.19971 * 73 / 73.134, rel=1e-3)


def test_zatsiorsky_female_is_refused():
    with pytest.raises(InputError) as info:
        from_subject("female", 1.65, 60.0, table="zatsiorsky")
    msg = str(info.value)
    assert info.value.field == "sex" and "zatsiorsky" in msg and "unreliable" in msg and "\n" not in msg


def test_shan_bohn_worked_examples():
    mc = segment_parameters("male", 1.72, 70.0, table="shan_bohn_chinese", rescale_mass=False)
    assert mc["thigh"].mass_kg == pytest.approx(8.73, abs=0.005)
    assert mc["thigh"].length_m == pytest.approx(0.420, abs=0.0005)
    assert mc["shank"].mass_kg == pytest.approx(3.44, abs=0.005)
    assert mc["shank"].length_m == pytest.approx(0.402, abs=0.0005)
    assert mc["head"].mass_kg == pytest.approx(6.43, abs=0.005)
    assert raw_sum(mc) == pytest.approx(69.8, abs=0.05)
    fc = segment_parameters("female", 1.60, 58.0, table="shan_bohn_chinese", rescale_mass=False)
    assert fc["thigh"].mass_kg == pytest.approx(6.99, abs=0.005)
    assert fc["thigh"].length_m == pytest.approx(0.385, abs=0.0005)
    assert raw_sum(fc) == pytest.approx(58.0, abs=0.05)


def test_upper_body_parallel_axis_independent():
    """Trunk + two arms hanging from the suprasternale, about the hip then shifted to the COM."""
    h, m = 1.741, 73.0
    model = from_subject("male", h, m)
    # (mass fraction, length m, COM fraction from proximal end, r_Trans) — de Leva male
    trunk = (0.4346, 0.6033, 1 - 0.5138, 0.306)
    arm = [(0.0271, 0.2817, 0.5772, 0.269), (0.0162, 0.2689, 0.4574, 0.265), (0.0061, 0.0862, 0.79, 0.513)]
    shoulder = 0.5319  # Trunk SUPR->MIDH
    masses, positions, own = [trunk[0] * m], [trunk[2] * trunk[1]], [trunk[0] * m * (trunk[3] * trunk[1]) ** 2]
    joint = shoulder
    for frac, length, com, r in arm:
        masses.append(2 * frac * m)
        positions.append(joint - com * length)
        own.append(2 * frac * m * (r * length) ** 2)
        joint -= length
    total = sum(masses)
    first = sum(mi * xi for mi, xi in zip(masses, positions))
    i_hip = sum(ii + mi * xi**2 for mi, xi, ii in zip(masses, positions, own))
    com = first / total
    i_com = i_hip - total * com**2
    assert model.upper_body.mass_kg == pytest.approx(total, rel=1e-9)
    assert model.upper_body.com_m == pytest.approx(com, rel=1e-6)
    assert model.upper_body.inertia_kgm2 == pytest.approx(i_com, rel=1e-6)
    # the arms pull the COM below the trunk's own COM (they hang towards the hip)
    assert model.upper_body.com_m < trunk[2] * trunk[1]


def test_shank_foot_parallel_axis_independent():
    """Foot COM at the ankle: I = I_s + I_f + (m_s m_f / (m_s + m_f)) (l - c_s)^2 per leg (reduced mass)."""
    m = 73.0
    model = from_subject("male", 1.741, m)
    ms, mf, length = 0.0433 * m, 0.0137 * m, 0.4403
    cs = 0.4395 * length
    i_s, i_f = ms * (0.246 * length) ** 2, mf * (0.245 * 0.2581) ** 2
    i_leg = i_s + i_f + ms * mf / (ms + mf) * (length - cs) ** 2
    assert model.shank.inertia_kgm2 == pytest.approx(2 * i_leg, rel=1e-6)
    assert model.shank.com_m == pytest.approx((ms * cs + mf * length) / (ms + mf), rel=1e-6)


def test_arm_placement_options():
    base = from_subject("male", 1.741, 73.0)
    folded = from_subject("male", 1.741, 73.0, arms=ARMS_FOLDED)
    overhead = from_subject("male", 1.741, 73.0, arms=ARMS_OVERHEAD)
    assert base.upper_body.com_m < folded.upper_body.com_m < overhead.upper_body.com_m
    assert base.upper_body.mass_kg == pytest.approx(overhead.upper_body.mass_kg)
    # explicit shoulder equal to the table's default gives the same link
    same = from_subject("male", 1.741, 73.0, arms=ArmPlacement(shoulder_from_hip_m=0.5319))
    assert same.upper_body.com_m == pytest.approx(base.upper_body.com_m, rel=1e-6)
    with pytest.raises(InputError, match="arms.directions"):
        ArmPlacement(directions=(-1, 0, 1))


def test_surfaces_default_and_override():
    model = from_subject("female", 1.60, 55.0)
    s = model.surfaces
    assert s.back_width_m == pytest.approx(0.191 * 1.60)
    assert s.thigh_width_m == pytest.approx(0.191 * 1.60)
    assert s.e_thigh_m == pytest.approx(0.048 * 1.60)
    assert s.e_back_m == pytest.approx(0.030 * 1.60)
    mine = ContactSurfaces(e_back_m=0.06, e_thigh_m=0.07, back_width_m=0.3, thigh_width_m=0.28)
    assert from_subject("female", 1.60, 55.0, surfaces=mine).surfaces is mine


@pytest.mark.parametrize(
    "bmi_value,expected",
    [(18.49, "underweight"), (18.5, "normal"), (23.99, "normal"), (24.0, "overweight"),
     (27.99, "overweight"), (28.0, "obese"), (45.0, "obese")],
)
def test_bmi_classes_at_boundaries(bmi_value, expected):
    h = 1.7
    mass = bmi_value * h * h  # floating-point noise around the boundary must not flip the class
    assert bmi(h, mass) == pytest.approx(bmi_value, rel=1e-12)
    assert bmi_class(h, mass) == expected


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(sex="other", height_m=1.7, mass_kg=70), "sex"),
        (dict(sex="male", height_m=1.1, mass_kg=30), "height_m"),
        (dict(sex="male", height_m=2.3, mass_kg=90), "height_m"),
        (dict(sex="male", height_m=float("nan"), mass_kg=70), "height_m"),
        (dict(sex="male", height_m=1.7, mass_kg=float("nan")), "mass_kg"),
        (dict(sex="male", height_m=1.7, mass_kg=-70), "mass_kg"),
        (dict(sex="male", height_m=1.7, mass_kg=30), "mass_kg"),  # BMI 10.4
        (dict(sex="male", height_m=1.7, mass_kg=180), "mass_kg"),  # BMI 62.3
        (dict(sex="male", height_m=1.7, mass_kg=70, table="gbt_17245"), "table"),
        (dict(sex="male", height_m=1.7, mass_kg=70, table="/nonexistent/t.csv"), "table"),
        (dict(sex="male", height_m=1.2, mass_kg=20, table="zatsiorsky"), "table"),  # extrapolation
    ],
)
def test_validation_errors_are_one_line_and_name_the_field(kwargs, field):
    with pytest.raises(InputError) as info:
        from_subject(**kwargs)
    assert info.value.field == field
    assert str(info.value).startswith(field) and "\n" not in str(info.value)


def test_unknown_table_lists_shipped():
    with pytest.raises(InputError) as info:
        from_subject("male", 1.7, 70, table="gbt_17245")
    for name in shipped_tables():
        assert name in str(info.value)


@pytest.mark.parametrize("table,sex", TABLE_SEXES)
def test_user_table_round_trip(tmp_path, table, sex):
    path = tmp_path / "my_table.csv"
    path.write_text(table_path(table).read_text(encoding="utf-8"), encoding="utf-8")
    mine = from_subject(sex, 1.68, 64.0, table=path)
    ref = from_subject(sex, 1.68, 64.0, table=table)
    assert mine.links == ref.links and mine.surfaces == ref.surfaces
    assert mine.table == str(path)
    assert from_subject(sex, 1.68, 64.0, table=str(path)).links == ref.links


def _write(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_malformed_user_tables(tmp_path):
    full = table_path("de_leva").read_text(encoding="utf-8")
    lines = full.splitlines()
    header_idx = next(i for i, ln in enumerate(lines) if ln.startswith("sex,"))

    # missing column
    no_b2 = "\n".join(",".join(c for j, c in enumerate(ln.split(",")) if j != 6) if i >= header_idx else ln
                      for i, ln in enumerate(lines))
    with pytest.raises(InputError, match=r"missing columns: b2") as info:
        load_table(_write(tmp_path, no_b2))
    assert info.value.field == "table" and "\n" not in str(info.value)

    # missing segment rows are named
    no_thigh = "\n".join(ln for ln in lines if not ln.startswith("male,thigh,"))
    with pytest.raises(InputError) as info:
        load_table(_write(tmp_path, no_thigh))
    msg = str(info.value)
    assert "male" in msg and "thigh mass" in msg and "thigh length" in msg and "thigh com" in msg

    # non-numeric coefficient, unknown segment, duplicate row
    bad_num = full.replace("male,head,mass,kg,0,0.0694,0", "male,head,mass,kg,0,abc,0")
    with pytest.raises(InputError, match=r"b1 = 'abc' is not a finite number"):
        load_table(_write(tmp_path, bad_num))
    bad_seg = full.replace("male,head,mass,", "male,neck,mass,", 1)
    with pytest.raises(InputError, match=r"segment 'neck'"):
        load_table(_write(tmp_path, bad_seg))
    dup = full + "male,head,mass,kg,0,0.07,0,m,dup\n"
    with pytest.raises(InputError, match=r"duplicate row for male head mass"):
        load_table(_write(tmp_path, dup))
    with pytest.raises(InputError, match=r"no header row"):
        load_table(_write(tmp_path, "# only a comment\n"))


def test_trunk_parts_are_summed():
    p = segment_parameters("male", 1.72, 70.0, table="shan_bohn_chinese", rescale_mass=False)
    thorax = -2.95 + 0.224 * 70 + 0.0055 * 172
    abdomen = 2.09 + 0.128 * 70 - 0.0125 * 172
    pelvis = 13.1 + 0.185 * 70 - 0.105 * 172
    assert p["trunk"].mass_kg == pytest.approx(thorax + abdomen + pelvis, rel=1e-12)


def test_model_is_frozen_and_finite():
    model = from_subject("male", 1.80, 85.0, table="zatsiorsky")
    with pytest.raises(AttributeError):
        model.thigh.mass_kg = 1.0  # type: ignore[misc]
    for link in model.links:
        assert all(math.isfinite(v) for v in (link.mass_kg, link.length_m, link.com_m, link.inertia_kgm2))
    assert anth.bmi_class(1.80, 85.0) == "overweight"
