"""Scaling study: synthetic chains of R bodies (codegen/chain_spec.py) through
the whole pipeline, in a scratch copy of the repository so that the project's
own generated/ stays as it is.

    python benches/scaling.py --out out/scaling [--bodies 2 4 6 8 10]

For each R: derivation time (Python stage), emission time, emitted source size,
release build time of the robot's crate, and the feedforward step time
(`flexdae bench`, BDF 1, h = 0.5 ms) over the whole circle (800 steps), or,
for a chain that is not minimum phase (its internal motion diverges with the
tool on the path, so Newton gives up), over its first 10 steps; the table says
which (none: it fails within 10 steps), and the zero-dynamics pole with the
largest real part at the start (`flexdae zeros`: positive means not minimum
phase). The table goes to stdout and OUT/scaling.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def run(cmd: list[str], cwd: Path, env: dict | None = None, check: bool = True) -> tuple[float, str | None]:
    """Wall time and standard output of ``cmd``; None for the output of a
    failed command when not ``check``."""
    start = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        if not check:
            return elapsed, None
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stdout}\n{done.stderr}")
    return elapsed, done.stdout


def zeros_cell(row: dict) -> str:
    """The start's slowest zero-dynamics pole, or why there is none."""
    worst = row["zero_dynamics_worst_per_s"]
    return "singular" if worst is None else f"{worst:+.3g}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=REPO / "out" / "scaling")
    parser.add_argument("--bodies", type=int, nargs="+", default=[2, 4, 6, 8, 10])
    args = parser.parse_args()
    out = args.out.resolve()
    work = out / "workspace"
    if work.exists():
        shutil.rmtree(work)
    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        (work / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / f, work / f)
    (work / ".venv").symlink_to(REPO / ".venv")
    env = {**os.environ, "CARGO_TARGET_DIR": str(out / "target")}
    python = str(REPO / ".venv" / "bin" / "python")
    run(["cargo", "build", "--release", "-q", "-p", "flexdae-emit"], work, env)
    emitter = out / "target" / "release" / "flexdae-emit"
    rows = []
    for r in args.bodies:
        spec = work / "robot-specs" / f"chain{r}.yaml"
        run([python, str(work / "codegen" / "chain_spec.py"), str(r), str(spec)], work)
        ir = out / f"chain{r}.json"
        derive, _ = run([python, "-m", "flexdae_codegen", str(spec), "--ir", str(ir)], work / "codegen")
        emit, _ = run([str(emitter), str(ir), "--out", str(work / "generated")], work)
        source = sum(p.stat().st_size for p in (work / "generated" / f"chain{r}" / "src").glob("*.rs"))
        model = json.loads(ir.read_text())
        instructions = {f["name"]: len(f["instructions"]) for f in model["functions"]}
        rows.append({
            "bodies": r, "n": len(model["robot"]["dofs"]), "m": len(model["robot"]["motors"]),
            "derive_s": derive, "emit_s": emit,
            "source_bytes": source,
            "newton_residual_instructions": instructions["newton_residual"],
            "newton_system_instructions": instructions["newton_system"],
        })
        print(f"chain{r}: derived in {derive:.1f} s, emitted in {emit:.1f} s, {source / 1e6:.2f} MB", file=sys.stderr)
    run(["cargo", "build", "--release", "-q", "-p", "flexdae"], work, env)
    for row in rows:
        # the crate's release build: touch it and rebuild the program (that
        # crate, the registry and the link)
        (work / "generated" / f"chain{row['bodies']}" / "src" / "lib.rs").touch()
        row["crate_build_release_s"], _ = run(["cargo", "build", "--release", "-q", "-p", "flexdae"], work, env)
        print(f"chain{row['bodies']}: crate rebuilt in {row['crate_build_release_s']:.1f} s", file=sys.stderr)
    flexdae = out / "target" / "release" / "flexdae"
    for row in rows:
        spec = work / "robot-specs" / f"chain{row['bodies']}.yaml"
        for steps, repeats in ((800, 20), (10, 400)):
            _, text = run([str(flexdae), "bench", "--spec", str(spec), "--order", "1", "--steps", str(steps),
                           "--repeats", str(repeats)], work, check=False)
            if text is not None:
                break
        _, zeros = run([str(flexdae), "zeros", "--spec", str(spec), "--steps", "1"], work)
        start = json.loads(zeros)["samples"][0]
        row["zero_dynamics_worst_per_s"] = start["worst"]["real_per_s"] if "worst" in start else None
        bench = json.loads(text) if text is not None else {}
        row["steps"] = steps if text is not None else 0
        for key in ("ns_per_step_median", "newton_iterations_mean", "newton_matrix_refreshes_mean"):
            row[key] = bench.get(key)
    (out / "scaling.json").write_text(json.dumps(rows, indent=2) + "\n")
    print("| R | N | M | derive [s] | emit [s] | source [MB] | build [s] | residual ops | system ops "
          "| zero dynamics [1/s] | steps | step [ns] | evaluations | refreshes |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        timing = ("| fails in 10 steps | | |" if row["steps"] == 0 else
                  f"| {row['ns_per_step_median']:.0f} | {row['newton_iterations_mean']:.2f} | {row['newton_matrix_refreshes_mean']:.3f} |")
        print(f"| {row['bodies']} | {row['n']} | {row['m']} | {row['derive_s']:.1f} | {row['emit_s']:.1f} | "
              f"{row['source_bytes'] / 1e6:.2f} | {row['crate_build_release_s']:.1f} | {row['newton_residual_instructions']} | "
              f"{row['newton_system_instructions']} | {zeros_cell(row)} | {row['steps']} " + timing)
    return 0


if __name__ == "__main__":
    sys.exit(main())
