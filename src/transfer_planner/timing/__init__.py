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

from transfer_planner._lazy import lazy_exports

_EXPORTS = {
    "BaseTravelLimits": "base_travel",
    "BaseTravelStatus": "base_travel",
    "COMFORT_JERK_M_S3": "base_travel",
    "base_travel_limits": "base_travel",
    "PadWrench": "dynamics",
    "inverse_dynamics": "dynamics",
    "pad_wrenches_from_loads": "dynamics",
    "torque_coefficients": "dynamics",
    "ContactLoads": "limits",
    "HumanLimits": "limits",
    "PathLayout": "limits",
    "verification_limits": "limits",
    "ConstAccelTrajectory": "retime",
    "GeometricPath": "path",
    "RetimeResult": "retime",
    "RetimeSettings": "retime",
    "RetimeStatus": "retime",
    "geometric_path": "path",
    "human_load_coefficients": "retime",
    "plan_path": "path",
    "retime": "retime",
    "JerkLimits": "segments",
    "SegmentPlanner": "segments",
    "SegmentResult": "segments",
    "SegmentStatus": "segments",
    "clip_to_limits": "segments",
    "SampledTrajectory": "trajectory",
    "TimeParameterized": "trajectory",
    "TimeScaled": "trajectory",
    "sample": "trajectory",
    "LimitCheck": "verify",
    "VerificationReport": "verify",
    "VerifyStatus": "verify",
    "verify_samples": "verify",
    "verify_trajectory": "verify",
}
"""Public name -> the submodule that defines it (imported on first use: ``_lazy.lazy_exports``)."""


__all__ = [
    "COMFORT_JERK_M_S3", "BaseTravelLimits", "BaseTravelStatus", "base_travel_limits", "verification_limits",
    "PadWrench", "inverse_dynamics", "pad_wrenches_from_loads", "torque_coefficients",
    "ConstAccelTrajectory", "ContactLoads", "GeometricPath", "HumanLimits", "JerkLimits", "LimitCheck", "PathLayout",
    "RetimeResult", "RetimeSettings", "RetimeStatus", "SampledTrajectory", "SegmentPlanner", "SegmentResult",
    "SegmentStatus", "TimeParameterized", "TimeScaled", "VerificationReport", "VerifyStatus", "clip_to_limits", "geometric_path",
    "human_load_coefficients", "plan_path", "retime", "sample", "verify_samples", "verify_trajectory",
]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, keep_functions=True)
