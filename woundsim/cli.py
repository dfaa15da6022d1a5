"""`woundsim`: one program for the solver commands and the service commands."""
from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="woundsim", description="Explicit FE simulation of bullets in ballistic gelatin")
    sub = parser.add_subparsers(dest="command", required=True)
    from solver.cli import add_solver_commands
    add_solver_commands(sub)
    try:
        from worker.cli import add_service_commands
    except ImportError:        # the service package is optional for a solver-only install
        pass
    else:
        add_service_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
