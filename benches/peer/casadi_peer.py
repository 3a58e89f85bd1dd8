"""The peer a skilled user would build: the same model and residual in CasADi,
the backward-Euler step solved by CasADi's ``fast_newton`` rootfinder,
code-generated to C and compiled with ``gcc -O3 -march=native``.

It runs the trajectory that ``flexdae bench --export DIR`` wrote (reference,
start state, parameters), checks its torques against flexdae's, and times
both in alternating rounds (flexdae, peer, flexdae, peer, ...) so that a
shared machine's drifting load falls on both alike; it prints both medians,
each round's ratio and their median as JSON. Usage:

    python casadi_peer.py --spec SPEC.yaml --dir DIR --h H --flexdae BIN
        [--tolerance TOL] [--repeats R] [--rounds K]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "codegen"))

from flexdae_codegen import kane, spec  # noqa: E402


def step_function(robot: spec.RobotSpec, h: float) -> ca.Function:
    """``(x_n, z_next, p) -> (x_next, u_next)`` for the state
    ``x = (q_a, q_m, v_a, v_m)``: backward Euler on the index-3 DAE (8a-8d)."""
    d = kane.derive(robot)
    n, m = d.q_a.numel(), d.q_m.numel()
    p = d.p.vector
    residual_of = ca.Function("r", [p, d.q_a, d.q_m, d.v_a, d.v_m, d.a_a], [d.arm_residual])
    output_of = ca.Function("z", [p, d.q_a], [d.output])
    torque_of = ca.Function("u", [p, d.q_a, d.q_m, d.v_a, d.v_m, d.a_m], [d.motor_torque])
    x = ca.SX.sym("x", 2 * (n + m))
    x_n = ca.SX.sym("x_n", 2 * (n + m))
    z = ca.SX.sym("z", m)

    def split(v):
        return v[:n], v[n : n + m], v[n + m : 2 * n + m], v[2 * n + m :]

    q_a, q_m, v_a, v_m = split(x)
    q_a0, q_m0, v_a0, v_m0 = split(x_n)
    g = ca.vertcat(
        residual_of(p, q_a, q_m, v_a, v_m, (v_a - v_a0) / h),
        (q_a - q_a0) / h - v_a,
        (q_m - q_m0) / h - v_m,
        output_of(p, q_a) - z,
    )
    params = ca.vertcat(x_n, z, p)
    rootfinder = ca.rootfinder(
        "solve", "fast_newton", ca.Function("g", [x, params], [g]), {"abstol": 1e-10, "max_iter": 20}
    )
    x_next = rootfinder(x_n, params)
    q_a1, q_m1, v_a1, v_m1 = split(x_next)
    u = torque_of(p, q_a1, q_m1, v_a1, v_m1, (v_m1 - v_m0) / h)
    return ca.Function("peer_step", [x_n, z, p], [x_next, u])


HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "peer_step.h"

static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec * 1e9 + t.tv_nsec; }
static int cmp(const void *a, const void *b) { double d = *(const double *)a - *(const double *)b; return (d > 0) - (d < 0); }

int main(int argc, char **argv) {
    int nx = atoi(argv[1]), m = atoi(argv[2]), np = atoi(argv[3]), steps = atoi(argv[4]), repeats = atoi(argv[5]);
    FILE *in = fopen(argv[6], "r");
    double *x0 = malloc(nx * sizeof(double)), *p = malloc(np * sizeof(double));
    double *z = malloc((size_t)(steps + 1) * m * sizeof(double)), *u = malloc((size_t)steps * m * sizeof(double));
    for (int i = 0; i < nx; i++) if (fscanf(in, "%lf", &x0[i]) != 1) return 2;
    for (int i = 0; i < np; i++) if (fscanf(in, "%lf", &p[i]) != 1) return 2;
    for (int i = 0; i < (steps + 1) * m; i++) if (fscanf(in, "%lf", &z[i]) != 1) return 2;
    fclose(in);
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    peer_step_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    const double **arg = malloc(sz_arg * sizeof(double *));
    double **res = malloc(sz_res * sizeof(double *));
    casadi_int *iw = malloc(sz_iw * sizeof(casadi_int));
    double *w = malloc(sz_w * sizeof(double));
    double *x = malloc(nx * sizeof(double)), *x_next = malloc(nx * sizeof(double));
    double *per_run = malloc(repeats * sizeof(double));
    for (int r = -1; r < repeats; r++) {  /* r = -1: warm-up */
        for (int i = 0; i < nx; i++) x[i] = x0[i];
        double start = now();
        for (int k = 1; k <= steps; k++) {
            arg[0] = x; arg[1] = z + (size_t)k * m; arg[2] = p;
            res[0] = x_next; res[1] = u + (size_t)(k - 1) * m;
            if (peer_step(arg, res, iw, w, 0)) return 3;
            double *t = x; x = x_next; x_next = t;
        }
        if (r >= 0) per_run[r] = (now() - start) / steps;
    }
    qsort(per_run, repeats, sizeof(double), cmp);
    FILE *out = fopen(argv[7], "w");
    for (int k = 0; k < steps; k++) { for (int j = 0; j < m; j++) fprintf(out, j ? ",%.17g" : "%.17g", u[(size_t)k * m + j]); fprintf(out, "\n"); }
    fclose(out);
    printf("%.3f %.3f %.3f\n", per_run[repeats / 2], per_run[0], per_run[repeats - 1]);
    return 0;
}
"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--spec", type=Path, required=True)
    parser.add_argument("--dir", type=Path, required=True, help="what flexdae bench --export wrote")
    parser.add_argument("--h", type=float, required=True)
    parser.add_argument("--flexdae", type=Path, required=True, help="the flexdae program")
    parser.add_argument("--tolerance", type=float, default=1e-12, help="flexdae's Newton tolerance")
    parser.add_argument("--repeats", type=int, default=50, help="trajectories per timing")
    parser.add_argument("--rounds", type=int, default=5, help="alternating timing rounds")
    args = parser.parse_args()
    robot = spec.load(args.spec)
    n, m = len(robot.dofs), len(robot.motors)
    reference = np.loadtxt(args.dir / "reference.csv", delimiter=",", ndmin=2)
    x0 = np.loadtxt(args.dir / "initial_state.csv", delimiter=",", ndmin=1)
    names = [line.split(",")[0] for line in (args.dir / "parameters.csv").read_text().splitlines()]
    values = [float(line.split(",")[1]) for line in (args.dir / "parameters.csv").read_text().splitlines()]
    if names != [n_ for n_, _ in robot.parameters()]:
        raise SystemExit("parameters.csv does not list this spec's parameters")
    flexdae_u = np.loadtxt(args.dir / "flexdae_u.csv", delimiter=",", ndmin=2)[:, 1:]
    steps = reference.shape[0] - 1

    build = args.dir / "casadi"
    build.mkdir(exist_ok=True)
    step = step_function(robot, args.h)
    step.generate("peer_step.c", {"with_header": True})
    for name in ("peer_step.c", "peer_step.h"):
        Path(name).replace(build / name)
    (build / "harness.c").write_text(HARNESS)
    subprocess.run(
        ["gcc", "-O3", "-march=native", "-o", str(build / "peer"), str(build / "peer_step.c"), str(build / "harness.c"), "-lm"],
        check=True,
    )
    data = build / "input.txt"
    data.write_text("\n".join(f"{v:.17g}" for v in [*x0, *values, *reference[:, 1:].ravel()]) + "\n")
    out = build / "peer_u.csv"
    peer_cmd = [str(build / "peer"), str(2 * (n + m)), str(m), str(len(values)), str(steps), str(args.repeats), str(data), str(out)]
    flexdae_cmd = [str(args.flexdae), "bench", "--spec", str(args.spec), "--h", str(args.h), "--order", "1",
                   "--steps", str(steps), "--repeats", str(args.repeats), "--tolerance", str(args.tolerance)]
    rounds = []
    for _ in range(args.rounds):
        ours = json.loads(subprocess.run(flexdae_cmd, check=True, capture_output=True, text=True).stdout)
        theirs = float(subprocess.run(peer_cmd, check=True, capture_output=True, text=True).stdout.split()[0])
        rounds.append((ours["ns_per_step_median"], theirs))
    peer_u = np.loadtxt(out, delimiter=",", ndmin=2)
    difference = float(np.abs(peer_u - flexdae_u).max() / np.abs(flexdae_u).max())
    ratios = [theirs / ours for ours, theirs in rounds]
    print(json.dumps({
        "robot": robot.name,
        "h": args.h,
        "steps": steps,
        "flexdae_tolerance": args.tolerance,
        "casadi_fast_newton_c_ns_per_step_median": float(np.median([t for _, t in rounds])),
        "flexdae_ns_per_step_median": float(np.median([o for o, _ in rounds])),
        "speedup_per_round": [round(r, 2) for r in ratios],
        "speedup_median": float(np.median(ratios)),
        "u_max_relative_difference": difference,
    }, indent=2))
    if difference >= 1e-6:
        print(f"torques differ by {difference:.2e} relative (> 1e-6): tighten TOL", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
