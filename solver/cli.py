"""Solver commands of the `woundsim` program: verify, bench, bullets (and, as they land, run,
report, compare, study). `woundsim/cli.py` puts these beside the service commands."""
from __future__ import annotations

import argparse
import json
import sys


def add_solver_commands(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("verify", help="run the verification cases and print measured vs target")
    p.add_argument("--case", action="append", help="case name (repeatable); default: all")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of a table")
    p.add_argument("--slow", action="store_true", help="include the long validation cases")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: all cores)")
    p.set_defaults(func=_verify)

    p = sub.add_parser("bench", help="benchmarks")
    bench_sub = p.add_subparsers(dest="bench_what", required=True)
    k = bench_sub.add_parser("kernel", help="ns per element-cycle of the full explicit cycle")
    k.add_argument("--elements", type=int, default=100_000)
    k.add_argument("--threads", type=int, default=1)
    k.add_argument("--runs", type=int, default=5)
    k.add_argument("--json", action="store_true")
    k.set_defaults(func=_bench_kernel)

    p = sub.add_parser("bullets", help="list the projectile library with masses")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_bullets)


def _verify(args) -> int:
    from solver.verify.cases import CASES, SLOW_CASES, run_case
    if args.threads:
        import numba
        numba.set_num_threads(args.threads)
    names = args.case or [n for n in CASES if args.slow or n not in SLOW_CASES]
    unknown = [n for n in names if n not in CASES]
    if unknown:
        print(f"unknown case(s): {', '.join(unknown)}; known: {', '.join(CASES)}", file=sys.stderr)
        return 2
    results = []
    if not args.json:
        print(f"{'case':30s} {'measured':>14s} {'target':>12s} {'tolerance':>12s} {'unit':26s} {'':4s} {'wall':>7s}")
    for name in names:
        for r in run_case(name):
            results.append(r)
            if not args.json:
                tol = f"<= {r.tolerance:.3g}" if r.absolute else f"±{r.tolerance * 100:.3g} %"
                target = "" if r.absolute else f"{r.target:.6g}"
                print(f"{r.name:30s} {r.measured:14.6g} {target:>12s} {tol:>12s} {r.unit:26s} "
                      f"{'PASS' if r.passed else 'FAIL':4s} {r.wall_s:6.1f}s", flush=True)
    if args.json:
        keys = ("name", "measured", "target", "tolerance", "unit", "pass", "wall_s")
        print(json.dumps([{k: r.as_dict()[k] for k in keys} | {"detail": r.detail} for r in results], indent=2))
    else:
        failed = [r.name for r in results if not r.passed]
        print(f"\n{len(results) - len(failed)} passed, {len(failed)} failed" + (f": {', '.join(failed)}" if failed else ""))
    return 0 if all(r.passed for r in results) else 1


def _bench_kernel(args) -> int:
    from solver.bench import bench_kernel, format_kernel
    result = bench_kernel(args.elements, args.threads, runs=args.runs)
    print(json.dumps(result, indent=2) if args.json else format_kernel(result))
    return 0


def _bullets(args) -> int:
    from solver.reference.projectiles import CATALOGUE
    entries = [p.public() for p in CATALOGUE.values()]
    if args.json:
        print(json.dumps(entries, indent=2))
        return 0
    print(f"{'id':12s} {'name':44s} {'mass [g]':>9s} {'Ø [mm]':>7s} {'length [mm]':>11s}")
    for e in entries:
        print(f"{e['id']:12s} {e['name']:44s} {e['mass_g']:9.3f} {e['diameter_mm']:7.2f} {e['length_mm']:11.2f}")
    print("\nany steel sphere: a scene with projectile {type: sphere, diameter_mm: D}")
    return 0
