"""``transfer-planner pressure-fe``: generate the FE contact-pressure case table (offline).

Runs the finite-element reference (:mod:`transfer_planner.pressure.fe`) over the design of
:mod:`transfer_planner.pressure.cases` and writes ``cases.parquet``, ``cases.csv`` and
``manifest.json`` into ``--out`` (atomically: a failed run leaves nothing half-written). The
shipped fast model (``data/pressure/``) is fitted from this table by ``--fit``.
"""

from __future__ import annotations

import argparse
import sys

from transfer_planner.errors import InputError

_FLAGS = {"n_heldout": "--heldout", "n_contact": "--n-contact", "seed": "--seed", "grid_H": "--grid-h", "grid_Lambda": "--grid-lambda",
          "heldout_points.H": "--heldout-point", "heldout_points.Lambda": "--heldout-point"}


def register(subparsers) -> None:
    p = subparsers.add_parser("pressure-fe", help="generate the FE contact-pressure cases (and fit the fast model)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder for cases.parquet, cases.csv, manifest.json")
    p.add_argument("--grid", choices=("full", "small", "none"), default="full", help="training grid: full (8 x 6 runs), small (2 x 2, a smoke test) or none")
    p.add_argument("--grid-h", default=None, metavar="H1,H2,...", help="custom training grid of h/R values (with --grid-lambda; overrides --grid)")
    p.add_argument("--grid-lambda", default=None, metavar="L1,L2,...", help="custom training grid of cover-group values")
    p.add_argument("--heldout-point", action="append", default=[], metavar="H,LAMBDA", help="an extra held-out run at h/R = H and cover group LAMBDA (repeatable)")
    p.add_argument("--heldout", type=int, default=10, help="random held-out runs (default 10)")
    p.add_argument("--seed", type=int, default=0, help="seed of the held-out points (default 0)")
    p.add_argument("--n-contact", type=int, default=24, help="Q2 elements across the pad width (default 24)")
    p.add_argument("--fit", metavar="FILE", default=None, help="also fit the fast model and write it to FILE (.json)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from transfer_planner.pressure.cases import CaseDesign, generate_cases

    if args.seed < 0:  # numpy's generators take non-negative seeds only
        raise InputError("--seed", args.seed, "must be an integer >= 0")
    try:
        kw = {}
        if args.grid == "small":
            kw = dict(grid_H=(0.2, 1.0), grid_Lambda=(0.0, 0.2))
        elif args.grid == "none":
            kw = dict(grid_H=(), grid_Lambda=())
        if (args.grid_h is None) != (args.grid_lambda is None):
            raise InputError("--grid-h/--grid-lambda", (args.grid_h, args.grid_lambda), "give both or neither")
        if args.grid_h is not None:
            try:
                kw = dict(grid_H=tuple(float(x) for x in args.grid_h.split(",")), grid_Lambda=tuple(float(x) for x in args.grid_lambda.split(",")))
            except ValueError:
                raise InputError("--grid-h/--grid-lambda", (args.grid_h, args.grid_lambda), "comma-separated numbers") from None
        pts = []
        for text in args.heldout_point:
            try:
                H, L = (float(x) for x in text.split(","))
            except ValueError:
                raise InputError("--heldout-point", text, "two numbers H,LAMBDA") from None
            pts.append((H, L))
        kw["heldout_points"] = tuple(pts)
        design = CaseDesign(n_heldout=args.heldout, seed=args.seed, n_contact=args.n_contact, **kw)
    except InputError as exc:
        if exc.field in _FLAGS:
            raise InputError(_FLAGS[exc.field], exc.value, exc.allowed) from None
        raise

    def progress(i, n, meta):
        print(f"[{i}/{n}] H={meta['H']:.4g} Lambda={meta['Lambda']:.4g}: {meta['status']}, {meta['n_steps']} steps, {meta['wall_time_s']:.1f} s", flush=True)

    result = generate_cases(args.out, design, progress=progress)
    print(f"{result.message} in {result.wall_time_s:.1f} s")
    for path in (result.cases_path, result.csv_path, result.manifest_path):
        print(f"wrote {path}")
    if args.fit:
        from transfer_planner.pressure.fit import fit_and_write

        fit = fit_and_write(result.cases_path, args.fit)
        print(fit.message)
        print(f"wrote {args.fit}")
    sys.stdout.flush()
    return 0 if result.success else 1
