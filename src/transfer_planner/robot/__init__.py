"""Robot model of the dual-arm nursing robot: URDF parsing, kinematics, support-pose IK, joint loads.

``load_robot`` parses a URDF (and its ``.limits.yaml`` side file) once into a frozen
``RobotModel``; everything else is a function of ``(model, q, ...)``. Kinematics are written once
and evaluated with numpy (batched over configurations) or built as named ``casadi.Function``s.
"""

from transfer_planner._lazy import lazy_exports

_EXPORTS = {
    "IKSettings": "ik",
    "IKStatus": "ik",
    "PatientPlacement": "ik",
    "SupportIKResult": "ik",
    "UnreachableError": "ik",
    "contact_normals": "ik",
    "solve_pad_ik": "ik",
    "solve_support_ik": "ik",
    "support_points_robot": "ik",
    "build_fk_function": "kinematics",
    "build_gravity_function": "kinematics",
    "build_jacobian_function": "kinematics",
    "build_joint_torque_function": "kinematics",
    "build_kinematics_function": "kinematics",
    "frame_jacobian": "kinematics",
    "frame_kinematics": "kinematics",
    "frame_pose": "kinematics",
    "frame_poses": "kinematics",
    "gravity_torques": "kinematics",
    "joint_torques": "kinematics",
    "JointLoadReport": "loads",
    "PadLoad": "loads",
    "joint_loads": "loads",
    "CoupledPair": "model",
    "PadSpec": "model",
    "RobotModel": "model",
    "load_robot": "model",
    "packaged_urdf": "model",
}
"""Public name -> the submodule that defines it (imported on first use: ``_lazy.lazy_exports``)."""


__all__ = [
    "CoupledPair",
    "IKSettings",
    "IKStatus",
    "JointLoadReport",
    "PadLoad",
    "PadSpec",
    "PatientPlacement",
    "RobotModel",
    "SupportIKResult",
    "UnreachableError",
    "build_fk_function",
    "contact_normals",
    "build_gravity_function",
    "build_jacobian_function",
    "build_joint_torque_function",
    "build_kinematics_function",
    "frame_jacobian",
    "frame_kinematics",
    "frame_pose",
    "frame_poses",
    "gravity_torques",
    "joint_loads",
    "joint_torques",
    "load_robot",
    "packaged_urdf",
    "solve_pad_ik",
    "solve_support_ik",
    "support_points_robot",
]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
