"""Timing: the geometric plan turned into what the robot executes.

* ``retime``: toppra retiming of the posture adjustment (robot velocity/acceleration limits and the
  human-side second-order constraint with D'Alembert inertial terms, quasi-static closure);
* ``segments``: ruckig jerk-limited state-to-state motions and safe stops;
* ``verify``: dense re-check of any time-parameterized trajectory against every robot and
  human-side limit, by name, with the time of the worst violation;
* ``dynamics``: the robot's link dynamics with the patient on the pads (pinocchio RNEA with the pad
  wrenches; ``tau = A s̈ + B ṡ² + C`` along a path, exact);
* ``base_travel``: the largest base acceleration of the carry (friction, pressure, ``N_min``, head
  acceleration; closed form from the mechanics) and the comfort jerk bound;
* ``limits`` (``HumanLimits``, ``PathLayout``) and ``trajectory`` (the ``TimeParameterized``
  protocol, ``TimeScaled``, ``SampledTrajectory``) are shared by the three.
"""

from transfer_planner.timing.base_travel import COMFORT_JERK_M_S3, BaseTravelLimits, BaseTravelStatus, base_travel_limits
from transfer_planner.timing.dynamics import PadWrench, inverse_dynamics, pad_wrenches_from_loads, torque_coefficients
from transfer_planner.timing.limits import ContactLoads, HumanLimits, PathLayout, verification_limits
from transfer_planner.timing.retime import (
    ConstAccelTrajectory,
    GeometricPath,
    RetimeResult,
    RetimeSettings,
    RetimeStatus,
    geometric_path,
    human_load_coefficients,
    plan_path,
    retime,
)
from transfer_planner.timing.segments import JerkLimits, clip_to_limits, SegmentPlanner, SegmentResult, SegmentStatus
from transfer_planner.timing.trajectory import SampledTrajectory, TimeParameterized, TimeScaled, sample
from transfer_planner.timing.verify import LimitCheck, VerificationReport, VerifyStatus, verify_samples, verify_trajectory

__all__ = [
    "COMFORT_JERK_M_S3", "BaseTravelLimits", "BaseTravelStatus", "base_travel_limits", "verification_limits",
    "PadWrench", "inverse_dynamics", "pad_wrenches_from_loads", "torque_coefficients",
    "ConstAccelTrajectory", "ContactLoads", "GeometricPath", "HumanLimits", "JerkLimits", "LimitCheck", "PathLayout",
    "RetimeResult", "RetimeSettings", "RetimeStatus", "SampledTrajectory", "SegmentPlanner", "SegmentResult",
    "SegmentStatus", "TimeParameterized", "TimeScaled", "VerificationReport", "VerifyStatus", "clip_to_limits", "geometric_path",
    "human_load_coefficients", "plan_path", "retime", "sample", "verify_samples", "verify_trajectory",
]
