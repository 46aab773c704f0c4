"""The world limits' measures (``world.end_state``, issue 15 §5/§6): the load steps, the pad inset, the
seat footprint, the lean and the knee angle against answers worked by hand; the scenario's limit keys.

The default transfer's entries are tested in ``test_world_check.py`` (its planned fixture)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from transfer_planner.scenario import Scenario
from transfer_planner.world.end_state import (WorldLimit, lean_back_deg, largest_load_step, pad_inset,
                                              seat_footprint_excess, wrap_deg)


def test_load_step_of_a_sudden_lift_and_release_is_the_whole_load():
    carried = np.array([False, False, True, True, True, False])
    load = np.array([np.nan, np.nan, 600.0, 610.0, 650.0, np.nan])  # nan off the pads, as contact_series gives
    s = largest_load_step(load, carried)
    assert s["lift_off_step_N"] == 600.0 and s["release_step_N"] == 650.0
    assert s["step_N"] == 650.0 and s["index"] == 5  # the release: the load is gone at sample 5


def test_load_step_of_a_linear_ramp_is_the_ramp_rate():
    # 700 N over 50 samples and back: every step 14 N, the first and the last included
    up = np.linspace(14.0, 700.0, 50)
    load = np.concatenate([[0.0], up, up[::-1], [0.0]])
    carried = load > 0
    s = largest_load_step(load, carried)
    assert s["step_N"] == pytest.approx(14.0, abs=1e-9)
    assert s["lift_off_step_N"] == pytest.approx(14.0) and s["release_step_N"] == pytest.approx(14.0)
    assert largest_load_step(load, np.zeros_like(carried))["step_N"] == 0.0  # nobody carried: no load


def test_a_trajectory_that_ends_carried_releases_after_its_end():
    s = largest_load_step(np.array([0.0, 300.0, 400.0]), np.array([False, True, True]))
    assert s["lift_off_step_N"] == 300.0 and s["release_step_N"] == 400.0 and s["index"] == 2  # clipped to the last sample


def test_pad_inset_by_hand():
    # a 0.30 m body on a 0.50 m pad: centred, each edge 0.10 m inside; 0.12 m off-centre, it overhangs 0.02 m
    np.testing.assert_allclose(pad_inset(np.array([0.0, 0.12, -0.12]), 0.30, 0.50), [0.10, -0.02, -0.02], atol=1e-15)


def test_seat_footprint_excess_by_hand():
    # the seat: x in [-0.45, 0] (origin under the front edge), |y| <= 0.22
    assert seat_footprint_excess((-0.2, 0.1), 0.45, 0.44) == 0.0
    assert seat_footprint_excess((0.03, 0.0), 0.45, 0.44) == pytest.approx(0.03)  # in front of the seat
    assert seat_footprint_excess((-0.5, 0.26), 0.45, 0.44) == pytest.approx(math.hypot(0.05, 0.04))  # behind and aside


def test_lean_and_knee_angles_by_hand():
    assert lean_back_deg([0.0, 0.0, 1.0]) == pytest.approx(0.0)
    assert lean_back_deg([-math.sin(math.radians(8)), 0.0, math.cos(math.radians(8))]) == pytest.approx(8.0)  # towards the backrest
    assert lean_back_deg([0.5, 0.0, 0.5]) == pytest.approx(-45.0)  # forwards
    # seated: thigh forward (phi1 = 0), shank down (phi2 = -90°): 90° knee flexion, whichever way it wraps
    assert wrap_deg(math.radians(-90.0) - 0.0) == pytest.approx(90.0)
    assert wrap_deg(math.radians(270.0)) == pytest.approx(90.0)


def test_limit_sense_and_description():
    high = WorldLimit("world/release_height", 0.138, 0.01, "m", "max", 20.88, "retreat")
    assert not high.ok and high.status == "violated"
    assert high.describe() == "world/release_height 0.138 m > 0.01 m at 20.88 s (retreat)"
    inset = WorldLimit("world/pad_coverage/thigh", 0.03, 0.02, "m", "min", 4.0, "lift_off", note="overhang 0.000 m")
    assert inset.ok and inset.to_dict()["status"] == "ok" and inset.describe().endswith("(lift_off); overhang 0.000 m")


@pytest.mark.parametrize("key, default, bad", [("release_height_m", 0.01, 0.2), ("load_ramp_s", 0.5, 0.0),
                                              ("pad_margin_m", 0.02, -0.01), ("contact_slide_m", 0.02, 0.6)])
def test_scenario_limit_keys_and_their_ranges(key, default, bad):
    from transfer_planner.errors import InputError

    assert getattr(Scenario.from_mapping({}).limits, key) == default
    with pytest.raises(InputError, match=f"limits.{key}"):
        Scenario.from_mapping({"limits": {key: bad}})
