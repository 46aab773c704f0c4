"""``transfer-planner forces``: contact, reaction and joint loads of one posture.

Reads an optional strict YAML scenario (see ``scenarios/forces_default.yaml``), applies flag
overrides, prints a table (or JSON with ``--json``) and, with ``--out DIR``, writes
``DIR/forces.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

from transfer_planner.errors import InputError
from transfer_planner.forces import ForcesResult, ForcesScenario, evaluate_forces, prepare_forces
from transfer_planner.human.mechanics import LOAD_NAMES, LOAD_UNITS, WELL_CONDITIONED_SUPPORT

# flag dest -> (section, key) in the scenario mapping
_OVERRIDES = {
    "sex": ("subject", "sex"),
    "height_m": ("subject", "height_m"),
    "mass_kg": ("subject", "mass_kg"),
    "age_group": ("subject", "age_group"),
    "table": ("subject", "table"),
    "d_back_m": ("contacts_m", "d_back"),
    "d_thigh_m": ("contacts_m", "d_thigh"),
}


def register(subparsers) -> None:
    p = subparsers.add_parser("forces", help="contact forces, joint reactions and moments for one posture")
    p.add_argument("scenario", nargs="?", help="YAML scenario file (defaults are used for missing sections)")
    p.add_argument("--sex", choices=("male", "female"))
    p.add_argument("--height-m", type=float)
    p.add_argument("--mass-kg", type=float)
    p.add_argument("--age-group", choices=("young", "middle", "senior"))
    p.add_argument("--table", help="anthropometric table name or path (default de_leva)")
    p.add_argument("--posture-deg", metavar="ALPHA,HIP,KNEE,NECK", help="trunk inclination, hip, knee, neck flexion in degrees")
    p.add_argument("--d-back-m", type=float, help="back contact distance from the hip along the upper body, m")
    p.add_argument("--d-thigh-m", type=float, help="thigh contact distance from the hip along the thigh, m")
    closure = p.add_mutually_exclusive_group()
    closure.add_argument("--hip-moment-Nm", type=float, help="close the system with this hip moment (flexion +)")
    closure.add_argument("--friction-ratio", type=float, help="close the system with f/N = RATIO at the back contact")
    closure.add_argument(
        "--closure", choices=("surrogate", "reference"), help="hip moment from the MLP surrogate or the reference recruitment model"
    )
    p.add_argument("--weights", help="surrogate weights .npz (default: the shipped pretrained weights)")
    p.add_argument("--mu", type=float, help="friction coefficient for the utilization report")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--out", help="directory to write forces.json into")
    p.set_defaults(func=run)


def scenario_from_args(args: argparse.Namespace) -> ForcesScenario:
    """Merge the YAML scenario (if any) with the command-line overrides and validate."""
    data = ForcesScenario.from_yaml(args.scenario).model_dump() if args.scenario else ForcesScenario().model_dump()
    for dest, (section, key) in _OVERRIDES.items():
        value = getattr(args, dest)
        if value is not None:
            data[section][key] = value
    if args.posture_deg is not None:
        parts = args.posture_deg.split(",")
        try:
            values = [float(v) for v in parts]
        except ValueError:
            values = []
        if len(values) != 4:
            raise InputError("--posture-deg", args.posture_deg, "expected four numbers ALPHA,HIP,KNEE,NECK in degrees")
        data["posture_deg"] = dict(zip(("alpha", "theta_h", "theta_k", "theta_n"), values))
    if args.hip_moment_Nm is not None:
        data["closure"] = {"kind": "hip_moment", "hip_moment_Nm": args.hip_moment_Nm}
    if args.friction_ratio is not None:
        data["closure"] = {"kind": "friction_ratio", "ratio": args.friction_ratio, "contact": "back"}
    if args.closure is not None:
        data["closure"] = {"kind": args.closure}
    if args.weights is not None:
        if args.hip_moment_Nm is not None or args.friction_ratio is not None or args.closure == "reference":
            raise InputError("--weights", args.weights, "only goes with the surrogate closure (no --hip-moment-Nm, --friction-ratio, --closure reference)")
        data["closure"] = {"kind": "surrogate", "weights": args.weights}
    if args.mu is not None:
        data["mu"] = args.mu
    return ForcesScenario.from_mapping(data)


def format_table(result: ForcesResult) -> str:
    """Human-readable report of a forces result."""
    s = result.case.scenario
    m = result.case.model
    closure_text = {
        "hip_moment": f"given hip moment {s.closure.hip_moment_Nm:g} N*m",
        "friction_ratio": f"f/N = {s.closure.ratio:g} at the {s.closure.contact}",
        "surrogate": f"MLP surrogate ({s.closure.weights or 'shipped weights'})",
        "reference": "reference recruitment model",
    }[s.closure.kind]
    well_posed = result.support_conditioning >= WELL_CONDITIONED_SUPPORT
    lines = [
        f"subject   {s.subject.sex}, {s.subject.height_m:.2f} m, {s.subject.mass_kg:.1f} kg, {s.subject.age_group} "
        f"(table {m.table}; weight {m.total_mass_kg * 9.81:.1f} N)",
        f"posture   alpha {s.posture_deg.alpha:g}, hip {s.posture_deg.theta_h:g}, knee {s.posture_deg.theta_k:g}, "
        f"neck {s.posture_deg.theta_n:g} deg",
        f"contacts  back {s.contacts_m.d_back:.3f} m, thigh {s.contacts_m.d_thigh:.3f} m from the hip; mu {s.mu:g}",
        f"closure   {closure_text}",
        f"support   conditioning {result.support_conditioning:.3f}"
        + ("" if well_posed else f" < {WELL_CONDITIONED_SUPPORT:g}: ill-posed, the forces react strongly to the hip moment"),
        "",
        f"{'load':<10}{'value':>12}  unit",
    ]
    for name in LOAD_NAMES:
        lines.append(f"{name:<10}{float(getattr(result.loads, name)):>12.2f}  {LOAD_UNITS[name]}")
    lines.append("")
    for region, util, p in (
        ("back", result.friction_utilization_back, result.pressure_back),
        ("thigh", result.friction_utilization_thigh, result.pressure_thigh),
    ):
        util_text = f"{util:.3f}" if util != float("inf") else "contact lost (N <= 0)"
        lines.append(
            f"{region:<6} friction utilization |f|/(mu N) = {util_text}; pressure peak {p.peak_kPa:.2f} kPa "
            f"({p.peak_mmHg:.0f} mmHg), mean {p.mean_kPa:.2f} kPa, half-width {1e3 * p.half_width_m:.1f} mm"
        )
    if result.robot is not None:
        r = result.robot
        lines += ["", f"robot     {r.robot.name}: {r.ik.message} (IK {1e3 * r.ik.solve_time_s:.0f} ms)"]
        if r.joint_loads is None:
            lines.append(f"          support pose not found (IK status {r.ik.status.name}); no joint loads")
            return "\n".join(lines)
        for side, label in r.ik.arm_support.items():
            lines.append(f"          {side} forearm under the {label}")
        ranked = sorted(r.joint_loads.utilization.items(), key=lambda kv: -kv[1])
        lines.append(f"{'joint load (|tau| / limit)':<44}{'ratio':>7}")
        for name, ratio in ranked[:6]:
            lines.append(f"{name:<44}{ratio:>7.3f}")
        verdict = "within limits" if r.joint_loads.within_limits else "OVERLOADED"
        lines.append(f"worst: {r.joint_loads.worst} = {r.joint_loads.max_utilization:.3f} ({verdict})")
    return "\n".join(lines)


def check_out_dir(path: str) -> Path:
    """Fail early and cleanly on a ``--out`` that cannot become a writable directory.

    Nothing is created here: on a later error no empty output directory is left behind.
    """
    out = Path(path)
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not existing.is_dir():
        raise InputError("--out", path, f"{existing} exists and is not a directory")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError("--out", path, f"{existing} is not writable")
    return out


def write_json_atomic(payload: dict, target: Path) -> None:
    """Write JSON so that a reader never sees a half-written file (temp file + rename)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem}-", suffix=".json")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(payload, fh, indent=2)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    out = check_out_dir(args.out) if args.out else None
    result = evaluate_forces(prepare_forces(scenario))
    payload = result.to_dict()
    print(json.dumps(payload, indent=2) if args.json else format_table(result))
    if out is not None:
        target = out / "forces.json"
        write_json_atomic(payload, target)
        print(f"results written to {target}", file=sys.stderr if args.json else sys.stdout)
    robot_failed = result.robot is not None and result.robot.joint_loads is None
    return 1 if robot_failed else 0
