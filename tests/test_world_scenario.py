"""The world in the scenario: bed, mattress and chair keys, chair presets, and the refusals of a
world that cannot exist (one line, exit 2, nothing written)."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from transfer_planner.cli import main
from transfer_planner.errors import InputError
from transfer_planner.scenario import CHAIR_PRESETS, Scenario, chair_preset
from transfer_planner.world import furniture
from transfer_planner.world.furniture import Footprint, base_box, overlap_depth_m

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_planner_fields_keep_their_meaning_and_defaults():
    # What the planner reads is unchanged: surface = mattress top, seat = seat top, the two hips.
    s = Scenario().check()
    assert s.bed.surface_height_m == 0.60 and s.bed.hip_robot_m == (0.55, 0.0)
    assert s.chair.seat_height_m == 0.48 and s.chair.hip_robot_m == (0.55, -1.6)
    # the default world: a hospital bed and the standard wheelchair
    assert s.chair.preset == "wheelchair_standard"
    assert s.bed.deck_height_m == pytest.approx(0.60 - 0.14) and s.bed.clearance_m == pytest.approx(0.60 - 0.14 - 0.11)
    # files written before the world existed load with their own values
    old = Scenario.from_mapping({"bed": {"surface_height_m": 0.7, "hip_robot_m": [0.5, 0.1]},
                                 "chair": {"seat_height_m": 0.5, "hip_robot_m": [0.5, -1.7]}})
    assert old.bed.surface_height_m == 0.7 and old.chair.seat_height_m == 0.5 and old.chair.hip_robot_m == (0.5, -1.7)


@pytest.mark.parametrize("name", CHAIR_PRESETS)
def test_chair_presets_are_selectable_and_overridable(name):
    values = chair_preset(name)
    s = Scenario.from_mapping({"chair": {"preset": name}})
    for key in ("seat_height_m", "seat_depth_m", "seat_width_m", "seat_thickness_m"):
        assert getattr(s.chair, key) == values[key]
    assert s.chair.backrest.model_dump() == values["backrest"]
    # an override changes one key and keeps the preset's others (nested sections key by key)
    o = Scenario.from_mapping({"chair": {"preset": name, "seat_height_m": 0.52, "backrest": {"recline_deg": 22.0}}})
    assert o.chair.seat_height_m == 0.52 and o.chair.backrest.recline_deg == 22.0
    assert o.chair.backrest.height_m == values["backrest"]["height_m"] and o.chair.seat_depth_m == values["seat_depth_m"]
    # removing an optional part
    assert Scenario.from_mapping({"chair": {"preset": name, "armrests": None}}).chair.armrests is None
    # the resolved scenario loads back to the same one
    assert Scenario.from_mapping(o.to_dict()) == o


def test_schema_defaults_are_the_wheelchair_preset():
    # One source: the chair keys' defaults (scenarios/README.md) are the shipped wheelchair file.
    w = chair_preset("wheelchair_standard")
    c = Scenario().check().chair
    dumped = c.model_dump()
    for key, value in w.items():
        assert dumped[key] == value, key


def test_wheelchair_preset_matches_its_sources():
    # ADA Fig. A3 (adult-sized wheelchair): seat 19 in (485 mm), armrest 30 in (760 mm) above the
    # floor, 26 in wide outside the wheels, 42 in long; usual fitting sizes 16 in deep, 18 in wide.
    w = chair_preset("wheelchair_standard")
    inch = 0.0254
    assert abs(w["seat_height_m"] - 19 * inch) < 0.006  # rounded to 0.48 m (documented)
    assert w["seat_height_m"] + w["armrests"]["height_m"] == pytest.approx(0.76, abs=1e-9)
    assert w["footprint"]["width_m"] == pytest.approx(0.660) and w["footprint"]["length_m"] == pytest.approx(1.065)  # ADA: 660, 1065 mm
    assert w["seat_depth_m"] == pytest.approx(16 * inch, abs=0.005) and w["seat_width_m"] == pytest.approx(18 * inch, abs=0.005)


def test_unknown_preset_is_refused_naming_the_field():
    with pytest.raises(InputError) as info:
        Scenario.from_mapping({"chair": {"preset": "sofa"}})
    assert "chair.preset" in str(info.value) and "wheelchair_standard" in str(info.value)
    with pytest.raises(InputError) as info:
        Scenario.from_mapping({"chair": {"preset": "armchair", "backrest": {"height_mm": 3}}})
    assert "chair.backrest.height_mm" in str(info.value)


def test_overlap_depth_is_the_separating_axis_penetration():
    # Two axis-aligned unit squares shifted by 0.7 overlap by 0.3; rotated 45 deg about its centre,
    # a square reaches sqrt(2)/2 from its centre along x.
    a = Footprint("a", (0.0, 0.0), (0.5, 0.5), 0.0)
    assert overlap_depth_m(a, Footprint("b", (0.7, 0.2), (0.5, 0.5), 0.0)) == pytest.approx(0.3)
    assert overlap_depth_m(a, Footprint("b", (1.5, 0.0), (0.5, 0.5), 0.0)) == pytest.approx(-0.5)
    diamond = Footprint("d", (1.1, 0.0), (0.5, 0.5), np.pi / 4)
    assert overlap_depth_m(a, diamond) == pytest.approx(0.5 + np.sqrt(0.5) - 1.1)


def test_base_box_is_read_from_the_urdf():
    # nursing_robot.urdf base_link collision: box 0.8 x 0.6 x 0.32 centred at z = 0.16.
    box = base_box(None)
    assert box.half_m == pytest.approx((0.4, 0.3, 0.16)) and box.top_m == pytest.approx(0.32)
    small = base_box("nursing_robot_small")
    assert small.half_m == pytest.approx((0.3, 0.23, 0.13))


def test_default_ward_placement():
    # The bed's head end the way the head points, the patient 0.25 m inside the near edge, the
    # wheelchair past the foot end facing the way the thighs point, clear of the bed.
    s = Scenario().check()
    bed, chair = furniture.bed_footprint(s), furniture.chair_footprint(s)
    assert furniture.bed_yaw_rad(s) == pytest.approx(np.pi / 2) and furniture.chair_yaw_rad(s) == pytest.approx(-np.pi / 2)
    near_edge_x = furniture.mattress_footprint(s).corners()[:, 0].min()
    assert 0.55 - near_edge_x == pytest.approx(furniture.PATIENT_FROM_EDGE_M)
    assert overlap_depth_m(bed, chair) < 0.0
    # the base's front (x = 0.40) reaches under the frame (edge at x = 0.25), below the clearance
    assert bed.corners()[:, 0].min() == pytest.approx(0.25) and s.bed.clearance_m >= base_box(None).top_m
    # head_side -1 mirrors both
    m = Scenario.from_mapping({"robot": {"head_side": -1}, "chair": {"hip_robot_m": [0.55, 1.6]}})
    assert furniture.bed_yaw_rad(m) == pytest.approx(-np.pi / 2) and furniture.chair_yaw_rad(m) == pytest.approx(np.pi / 2)
    # the head turned without moving the chair: the chair now stands past the head end, back to the bed
    h = Scenario.from_mapping({"robot": {"head_side": -1}})
    assert furniture.chair_yaw_rad(h) == pytest.approx(-np.pi / 2)
    assert overlap_depth_m(furniture.bed_footprint(h), furniture.chair_footprint(h)) < 0.0


# ---- refusals: one line, exit 2, nothing written --------------------------------------------

BAD_WORLDS = {
    "chair inside the bed": ({"chair": {"hip_robot_m": [0.55, -0.3]}}, "chair.position_robot_m", ("chair footprint", "bed footprint", "overlaps")),
    "chair placed onto the bed": ({"chair": {"position_robot_m": [0.9, 0.2], "yaw_deg": 0.0, "hip_robot_m": [0.7, 0.2]}},
                                  "chair.position_robot_m", ("overlaps",)),
    "base under a low bed": ({"bed": {"frame": {"thickness_m": 0.2}, "position_robot_m": [0.75, -0.05]}}, "bed.frame.thickness_m",
                             ("robot base", "clearance")),
    "base against a castor": ({"bed": {"position_robot_m": [0.75, -0.9], "hip_robot_m": [0.55, -0.2]},
                               "chair": {"hip_robot_m": [0.55, -2.8]}}, "bed.position_robot_m",
                              ("castor",)),
    "patient off the mattress": ({"bed": {"hip_robot_m": [0.55, 0.0], "position_robot_m": [1.6, 0.0]}}, "bed.hip_robot_m", ("mattress",)),
    "hip not over the seat": ({"chair": {"position_robot_m": [0.55, -2.4]}}, "chair.hip_robot_m", ("seat",)),
    "mattress larger than the frame": ({"bed": {"mattress": {"width_m": 1.2}}}, "bed.mattress", ("frame",)),
    "frame thicker than the deck": ({"bed": {"surface_height_m": 0.35, "frame": {"thickness_m": 0.3}}}, "bed.frame.thickness_m", ("deck",)),
}


def test_base_inside_the_chair_is_refused():
    # The chair set right in front of the robot: its footprint holds the base's front.
    data = {"bed": {"hip_robot_m": [1.3, 0.0], "position_robot_m": [1.5, 0.0]},
            "chair": {"position_robot_m": [0.3, -0.5], "yaw_deg": 0.0, "hip_robot_m": [0.1, -0.5]}}
    with pytest.raises(InputError) as info:
        Scenario.from_mapping(data)
    assert info.value.field == "chair.position_robot_m" and "robot base" in str(info.value) and "chair footprint" in str(info.value)


@pytest.mark.parametrize("case", sorted(BAD_WORLDS))
def test_impossible_world_exits_2_in_one_line_writing_nothing(case, tmp_path, capsys):
    data, field, words = BAD_WORLDS[case]
    path = tmp_path / "world.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    rc = main(["plan", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2, (case, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert field in lines[0] and all(w in lines[0] for w in words), lines[0]
    assert "Traceback" not in err
    assert not out.exists()


def test_every_shipped_scenario_has_a_consistent_world():
    for path in sorted(SCENARIOS.glob("*.yaml")):
        s = Scenario.from_yaml(path)
        assert furniture.mattress_footprint(s).contains(s.bed.hip_robot_m), path.name
        assert overlap_depth_m(furniture.bed_footprint(s), furniture.chair_footprint(s)) < 0.0, path.name


def test_a_low_bed_is_placed_beside_the_base():
    # Derived placement: where the base's box (0.32 m) cannot reach under the frame (0.45 m bed:
    # 0.20 m clearance), the frame's edge stands at the base's front (x = 0.40 m); the hip stays
    # on the mattress, 0.10 m inside its edge.
    s = Scenario.from_mapping({"bed": {"surface_height_m": 0.45}})
    assert s.bed.clearance_m < base_box(None).top_m
    bed = furniture.bed_footprint(s)
    assert bed.corners()[:, 0].min() == pytest.approx(0.40)
    assert overlap_depth_m(bed, base_box(None).footprint()) == pytest.approx(0.0, abs=1e-12)
    assert 0.55 - furniture.mattress_footprint(s).corners()[:, 0].min() == pytest.approx(0.10)
