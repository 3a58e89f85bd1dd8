"""Command line: ``python -m flexdae_codegen SPEC --ir OUT.json``.

Validates the spec, derives the model and writes its IR.  Problems go to
stderr, one per line, and the exit code is 2; nothing is written then.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from . import functions, ir, kane, spec


def display_name(path: Path) -> str:
    """The spec's name as recorded in generated files: relative to the repository
    when inside it, else the bare file name, so that output does not depend on
    where the checkout lives."""
    repo = Path(__file__).resolve().parents[2]
    try:
        return path.resolve().relative_to(repo).as_posix()
    except ValueError:
        return path.name


class Progress:
    """Stage lines with the time so far on stderr, when it is a terminal
    (deriving a large robot takes a minute)."""

    def __init__(self, shown: str):
        self.shown, self.started, self.on = shown, time.monotonic(), sys.stderr.isatty()

    def __call__(self, what: str) -> None:
        if self.on:
            print(f"{self.shown}: {what} ({time.monotonic() - self.started:.1f} s)", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="flexdae-codegen", description=__doc__)
    parser.add_argument("spec", type=Path, help="robot spec (YAML)")
    parser.add_argument("--ir", type=Path, help="where to write the model IR (JSON)")
    parser.add_argument("--check", action="store_true", help="validate only")
    args = parser.parse_args(argv)

    shown = display_name(args.spec)
    try:
        robot = spec.load(args.spec, display=shown)
    except spec.SpecError as e:
        print(e, file=sys.stderr)
        return 2
    for warning in robot.warnings:
        print(f"{shown}: warning: {warning}", file=sys.stderr)
    if args.check or args.ir is None:
        print(f"{shown}: ok ({robot.name}: N={len(robot.dofs)}, M={len(robot.motors)})")
        return 0
    progress = Progress(shown)
    progress("deriving the equations of motion")
    derivation = kane.derive(robot)
    progress("building the model functions")
    built = functions.build(derivation)
    progress(f"writing the IR of {len(built)} functions")
    document = ir.robot_ir(robot, built, shown)
    args.ir.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=args.ir.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as out:
        json.dump(document, out)
    os.replace(tmp, args.ir)
    print(f"{shown}: {robot.name} (N={len(robot.dofs)}, M={len(robot.motors)}) -> {args.ir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
