"""``transfer-planner forces``: contact, reaction and joint loads of one posture.

Reads an optional strict YAML scenario (see ``scenarios/README.md``), applies flag overrides,
validates once, checks ``--out`` before any work, prints a table (or JSON with ``--json``) and, with
``--out DIR``, writes ``DIR/forces.json`` (the folder appears only if the command succeeds).

Exit codes: 0 evaluated (limit violations are reported, not an error), 1 the robot's support IK
did not converge, 2 bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from transfer_planner.case import prepare_case
from transfer_planner.errors import InputError
from transfer_planner.forces import ForcesResult, ForcesStatus, SupportStatus, evaluate_forces, forces_query
from transfer_planner.human.mechanics import LOAD_NAMES, LOAD_UNITS, WELL_CONDITIONED_SUPPORT
from transfer_planner.io import OutputDir, json_text, write_json_atomic
from transfer_planner.scenario import Scenario, load_scenario_data

# flag dest -> path in the scenario mapping
_OVERRIDES: dict[str, tuple[str, ...]] = {
    "sex": ("patient", "sex"),
    "height_m": ("patient", "height_m"),
    "mass_kg": ("patient", "mass_kg"),
    "age_group": ("patient", "age_group"),
    "table": ("patient", "table"),
    "d_back_m": ("forces", "contacts_m", "d_back"),
    "d_thigh_m": ("forces", "contacts_m", "d_thigh"),
    "mu": ("friction", "mu"),
    "patient_mode": ("patient", "mode"),
}
_POSTURE_KEYS = ("alpha", "theta_h", "theta_k", "theta_n")
OUTPUT_FILES = ("forces.json", "pressure_back.png", "pressure_thigh.png")
"""Every file ``forces --out`` may write: swapped in as one set (``io.OutputDir``)."""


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
        "--closure",
        choices=("surrogate", "reference", "friction_ratio", "passive"),
        help="MLP surrogate, reference recruitment model, friction-ratio baseline (default ratio) or passive hip moment only",
    )
    p.add_argument("--weights", help="surrogate weights .npz (default: the shipped pretrained weights)")
    p.add_argument(
        "--mu", type=float,
        help="friction coefficient in [0.1, 1] (friction.mu); it changes a cooperative patient's hip moment, so every load, not only the friction report",
    )
    p.add_argument("--patient-mode", choices=("cooperative", "passive", "interval"), help="patient.mode (how the person takes part)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--out", help="directory to write forces.json into (created only if the command succeeds)")
    p.set_defaults(func=run)


def _set(data: dict, path: tuple[str, ...], value: Any) -> None:
    node = data
    for i, key in enumerate(path[:-1]):
        child = node.setdefault(key, {})
        if not isinstance(child, dict):
            raise InputError(".".join(path[: i + 1]), child, f"expected a mapping (to set {'.'.join(path)} from the command line)")
        node = child
    node[path[-1]] = value


def _posture(text: str) -> dict[str, float]:
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) != 4:
        raise InputError("--posture-deg", text, "expected four numbers ALPHA,HIP,KNEE,NECK in degrees (e.g. 30,90,90,10)")
    return dict(zip(_POSTURE_KEYS, values))


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """Merge the YAML scenario (if any) with the command-line overrides and validate once."""
    data: dict[str, Any] = load_scenario_data(args.scenario) if args.scenario else {}
    source = args.scenario or "scenario"
    for dest, path in _OVERRIDES.items():
        value = getattr(args, dest)
        if value is not None:
            _set(data, path, value)
    if args.posture_deg is not None:
        _set(data, ("forces", "posture_deg"), _posture(args.posture_deg))
    closure = None
    if args.hip_moment_Nm is not None:
        closure = {"kind": "hip_moment", "hip_moment_Nm": args.hip_moment_Nm}
    elif args.friction_ratio is not None:
        closure = {"kind": "friction_ratio", "ratio": args.friction_ratio, "contact": "back"}
    elif args.closure is not None:
        closure = {"kind": args.closure}
    if args.weights is not None:
        if closure is not None and closure["kind"] != "surrogate":
            raise InputError("--weights", args.weights, "only goes with the surrogate closure (not with --hip-moment-Nm, --friction-ratio, --closure reference/friction_ratio/passive)")
        closure = {"kind": "surrogate", "weights": args.weights}
    if closure is None and args.patient_mode is not None:
        closure = {"kind": None}  # the mode's default closure (passive: the passive hip moment)
    if closure is not None:
        _set(data, ("forces", "closure"), closure)
    return Scenario.from_mapping(data, source=source)


def _closure_text(result: ForcesResult) -> str:
    c = result.case.scenario.forces.closure
    return {
        "hip_moment": lambda: f"given hip moment {c.hip_moment_Nm:g} N*m",
        "friction_ratio": lambda: f"f/N = {c.friction_ratio:g} at the {c.friction_contact}",
        "surrogate": lambda: f"MLP surrogate ({c.weights or 'shipped weights'})",
        "reference": lambda: "reference recruitment model",
        "passive": lambda: "passive hip moment only (Riener & Edrich 1999)",
    }[c.kind]()


def _num(value: float | None, spec: str) -> str:
    """``value`` formatted with ``spec``, or ``n/a`` for a value past a limit state (``None``, NaN, infinite)."""
    return format(value, spec) if value is not None and math.isfinite(value) else "n/a"


def format_table(result: ForcesResult) -> str:
    """Human-readable report of a forces result."""
    s = result.case.scenario
    m = result.case.human
    pat, post, con = s.patient, s.forces.posture_deg, s.forces.contacts_m
    well_posed = result.support_conditioning >= WELL_CONDITIONED_SUPPORT
    lines = [
        f"patient   {pat.sex}, {pat.height_m:.2f} m, {pat.mass_kg:.1f} kg, {pat.age_group}, {pat.mode} "
        f"(table {m.table}; weight {m.total_mass_kg * 9.81:.1f} N)",
        f"posture   alpha {post.alpha:g}, hip {post.theta_h:g}, knee {post.theta_k:g}, neck {post.theta_n:g} deg",
        f"contacts  back {con.d_back:.3f} m, thigh {con.d_thigh:.3f} m from the hip; mu {s.friction.mu:g}",
        f"closure   {_closure_text(result)}",
        f"support   conditioning {result.support_conditioning:.3f}"
        + ("" if well_posed else f" < {WELL_CONDITIONED_SUPPORT:g}: hip and contacts nearly collinear; a given hip moment barely "
           "determines the forces here (the squeeze-based closures are not affected)"),
        "",
        f"{'load':<10}{'value':>12}  unit",
    ]
    for name in LOAD_NAMES:
        lines.append(f"{name:<10}{float(getattr(result.loads, name)):>12.2f}  {LOAD_UNITS[name]}")
    lines.append("")
    for r in (result.back, result.thigh):
        p = r.pressure
        util_text = f"{r.friction_utilization:.3f}" if r.status.name != "LOST" else "contact lost (N <= 0)"
        if math.isfinite(float(p.peak_kPa)):
            pressure_text = (f"pressure peak {p.peak_kPa:.2f} kPa ({p.peak_mmHg:.0f} mmHg), mean {p.mean_kPa:.2f} kPa, "
                             f"half-width {1e3 * p.half_width_m:.1f} mm")
        else:  # past the model's limit state: no value, the state is named on the band line
            pressure_text = "pressure: no value (past the pressure model's limit state)"
        lines.append(f"{r.region:<6} friction utilization |f|/(mu N) = {util_text}; {pressure_text}")
        if r.band is not None:
            b = r.band.summary()
            pk, mm = b["peak_kPa"], b["peak_mmHg"]
            lines.append(
                f"       band {_num(pk['low'], '.1f')}-{_num(pk['high'], '.1f')} kPa ({_num(mm['low'], '.0f')}-{_num(mm['high'], '.0f')} mmHg)"
                + ("" if b["band_complete"] else " (incomplete: some tissue/pad corners are past a limit state)")
                + f"; model {b['status']}, {b['limit_state'].lower().replace('_', ' ')} from {_num(b['limit_force_N'], '.0f')} N; "
                f"Hertz comparison {_num(r.hertz_peak_kPa, '.1f')} kPa"
            )
    if result.back.band is not None:
        lines.append("       context, not limits: capillary closing ~32 mmHg (4.3 kPa); ISO/TS 15066 body-region pressures")
    lines.append(f"hip       activation {result.hip_activation:+.3f} of the person's strength")
    for end in result.interval:
        lines.append(
            f"interval  {end.label:<12} M_hip {end.loads.M_hip:8.2f} N*m, N_back {end.loads.N_back:7.1f} N, N_thigh {end.loads.N_thigh:7.1f} N, "
            f"friction back/thigh {end.back.friction_utilization:.3f}/{end.thigh.friction_utilization:.3f}, "
            f"peak back {_num(float(end.back.pressure.peak_kPa), '.2f')} kPa"
        )
    if result.interval:
        lines.append("          the limit checks below are the worst case over the interval; the loads above are its cooperative end")
    for text in result.domain_warnings:
        lines.append(f"warning   outside the surrogate's training domain: {text}")
    if result.robot is not None:
        r = result.robot
        lines += ["", f"robot     {r.robot.name}: {r.ik.message} (IK {1e3 * r.ik.solve_time_s:.0f} ms)"]
        if r.status is SupportStatus.NOT_CONVERGED:
            lines.append(f"          support pose not found (IK status {r.ik.status.name}); no joint loads")
        else:
            for side, label in r.ik.arm_support.items():
                lines.append(f"          {side} forearm under the {label}")
            ranked = sorted(r.joint_loads.utilization.items(), key=lambda kv: -kv[1])
            lines.append(f"{'joint load (|tau| / limit)':<44}{'ratio':>7}")
            for name, ratio in ranked[:6]:
                lines.append(f"{name:<44}{ratio:>7.3f}")
            verdict = "within limits" if r.joint_loads.within_limits else "OVERLOADED"
            lines.append(f"worst: {r.joint_loads.worst} = {r.joint_loads.max_utilization:.3f} ({verdict})")
    lines += ["", f"{'limit check':<28}{'value':>10}{'limit':>10}{'margin':>10}  status"]
    for c in result.checks:
        op = "<=" if c.sense == "max" else ">="
        lines.append(f"{c.name:<28}{c.value:>10.3f}{op:>4}{c.limit:>6.3g}{c.margin:>10.3f}  {c.status.value}{'  ' + c.unit if c.unit else ''}")
    verdict = {ForcesStatus.WITHIN_LIMITS: "WITHIN LIMITS", ForcesStatus.LIMITS_VIOLATED: "LIMITS VIOLATED", ForcesStatus.ROBOT_NOT_SUPPORTED: "ROBOT NOT SUPPORTED"}
    lines.append(f"status    {verdict[result.status]}: {result.message}")
    return "\n".join(lines)


def write_pressure_figures(result: ForcesResult, folder) -> list[str]:
    """``pressure_back.png`` and ``pressure_thigh.png``: pressure across each contact, nominal and band,
    with the forearm and tissue outline (layered model only). Returns the file names."""
    if result.back.band is None:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from transfer_planner.pressure.plotting import plot_pressure_profile

    names = []
    for r in (result.back, result.thigh):
        fig = plot_pressure_profile(r.band, result.case.pressure.region(r.region), title=f"{r.region}: N = {r.N_N:.0f} N")
        name = f"pressure_{r.region}.png"
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        names.append(name)
    return names


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    out = OutputDir.check(args.out, files=OUTPUT_FILES) if args.out is not None else None  # before any expensive work
    case = prepare_case(scenario)
    result = evaluate_forces(case, forces_query(case))
    payload = result.to_dict()
    if out is not None:
        with out.staged() as stage:
            write_json_atomic(stage / "forces.json", payload)
            figures = write_pressure_figures(result, stage)
    print(json_text(payload) if args.json else format_table(result))
    if out is not None:
        stream = sys.stderr if args.json else sys.stdout
        for name in figures:
            print(f"figure {out.path / name}", file=stream)
        print(f"results written to {out.path / 'forces.json'}", file=stream)
    return 1 if result.status is ForcesStatus.ROBOT_NOT_SUPPORTED else 0
