"""Student commands of Lab 07-01.

    python -m grasplab export NOTEBOOK --out DIR
        write grasp_planner.py, gripper_controller.py and grasp_evaluation.py from the
        solution cells (each tagged module:<name>), for the next lab to import
    python -m grasplab validate NOTEBOOK [--timeout S]
        run the notebook in a fresh kernel; list the cells that fail and why; exit 1 if any fails
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def run_export(notebook: Path, out: Path) -> int:
    """Export the modules; 0 when written, 1 (with every problem on stderr) when not."""
    from grasplab.export import ExportError, export

    try:
        exported = export(notebook, out)
    except ExportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    for warning in exported.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    for path in exported.paths.values():
        print(path)
    return 0


def run_validate(notebook: Path, timeout: float) -> int:
    """Validate the notebook; 0 when every cell ran, 1 when one failed, 2 when it could not run."""
    from grasplab.validate import ValidateError, validate

    print(f"running {notebook} in a fresh kernel ...", file=sys.stderr, flush=True)
    try:
        result = validate(notebook, timeout=timeout)
    except ValidateError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(result.report())
    return 0 if result.passed else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m grasplab", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p_export = sub.add_parser("export", help="write the solution cells as importable modules")
    p_export.add_argument("notebook", type=Path)
    p_export.add_argument("--out", type=Path, required=True, help="folder for the .py files (made if missing)")
    p_validate = sub.add_parser("validate", help="run the notebook and list the cells that fail")
    p_validate.add_argument("notebook", type=Path)
    p_validate.add_argument("--timeout", type=float, default=600, metavar="S",
                            help="seconds one cell may run (default: %(default)g)")
    args = parser.parse_args(argv)
    if args.command == "export":
        return run_export(args.notebook, args.out)
    return run_validate(args.notebook, args.timeout)


if __name__ == "__main__":
    sys.exit(main())
