"""The peer of the noncausal solver: the same whole-window system of BDF
equations in CasADi, solved by its ``newton`` rootfinder (sparse Jacobian,
sparse LU), with its boundary conditions derived here independently (the
eigenvectors of the BDF recurrence linearised at the two rest states, from
numpy, where flexdae takes the matrix sign function).

It runs ``flexdae ffw --noncausal`` on the reference, rebuilds that window
(the same pre-actuation, no post-actuation), times both in alternating rounds
(flexdae's own solve time, and the peer's rootfinder call), and compares the
arm positions. Usage:

    python casadi_horizon_peer.py --spec SPEC.yaml --reference Z.csv --h H
        --flexdae BIN [--order K] [--rounds R] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "codegen"))

from flexdae_codegen import kane, spec  # noqa: E402

BDF = {
    1: [1.0, -1.0],
    2: [3 / 2, -2.0, 1 / 2],
    3: [11 / 6, -3.0, 3 / 2, -1 / 3],
    4: [25 / 12, -4.0, 3.0, -4 / 3, 1 / 4],
    5: [137 / 60, -5.0, 5.0, -10 / 3, 5 / 4, -1 / 5],
    6: [147 / 60, -6.0, 15 / 2, -20 / 3, 15 / 4, -6 / 5, 1 / 6],
}


class Model:
    """The robot's arm residual and output as CasADi functions, with its parameter values."""

    def __init__(self, robot: spec.RobotSpec):
        d = kane.derive(robot)
        self.n, self.m = d.q_a.numel(), d.q_m.numel()
        p = ca.DM([value for _, value in robot.parameters()])  # the order of d.p.vector
        residual = ca.Function("r", [d.p.vector, d.q_a, d.q_m, d.v_a, d.v_m, d.a_a], [d.arm_residual])
        output = ca.Function("z", [d.p.vector, d.q_a], [d.output])
        q, v, a = (ca.SX.sym(s, self.n) for s in "qva")
        zero = ca.SX.zeros(self.m)
        # motor coordinates enter only the actuated rows: the elastic rows do not read them
        self.residual = ca.Function("residual", [q, v, a], [residual(p, q, zero, v, zero, a)])
        self.output = ca.Function("output", [q], [output(p, q)])
        self.elastic = [k for k, dof in enumerate(robot.dofs) if dof.kind != "actuated"]
        r = self.residual(q, v, a)
        self.slopes = ca.Function("slopes", [q, v, a], [ca.jacobian(r, a), ca.jacobian(r, v), ca.jacobian(r, q)])
        self.output_jacobian = ca.Function("dz", [q], [ca.jacobian(self.output(q), q)])
        # static equilibrium with the tool at z: the elastic rows (forces: stop on
        # the step, at the positions' rounding) and the outputs
        target, still = ca.SX.sym("z", self.m), ca.SX.zeros(self.n)
        g = ca.vertcat(self.residual(q, still, still)[self.elastic], self.output(q) - target)
        options = {"abstol": 1e-9, "abstolStep": 1e-14, "max_iter": 100}
        self.rest_solver = ca.rootfinder("rest", "newton", ca.Function("g", [q, target], [g]), options)

    def rest(self, z: np.ndarray, guess: np.ndarray) -> np.ndarray:
        """The rest positions with the tool at `z`, near `guess`."""
        return np.array(self.rest_solver(guess, z)).ravel()


def boundary_rows(model: Model, q_rest: np.ndarray, h: float, alpha: list[float], beta: list[float], unstable: bool) -> tuple[np.ndarray, int]:
    """Rows `W X = 0` on the stacked history `X = [eta_n; ..; eta_{n-2k+1}]`
    (`eta = T^T (q - q_rest)`): the left eigenvectors of the recurrence's
    stable roots (at the start) or unstable ones (at the end), as a real basis."""
    zero = np.zeros(model.n)
    mass, damping, stiffness = (np.array(x) for x in model.slopes(q_rest, zero, zero))
    c = np.array(model.output_jacobian(q_rest))
    free = model.n - model.m
    basis = np.linalg.svd(c)[2][model.m:].T  # null space of C, N x f
    depth = len(beta) - 1
    blocks = []
    for i in range(depth + 1):
        b = mass * beta[i] / h**2 + damping * (alpha[i] / h if i < len(alpha) else 0.0) + (stiffness if i == 0 else 0.0)
        blocks.append(b[model.elastic] @ basis)
    lead = np.linalg.inv(blocks[0])
    phi = np.zeros((depth * free, depth * free))
    for i in range(1, depth + 1):
        phi[:free, (i - 1) * free : i * free] = -lead @ blocks[i]
    phi[free:, :-free] = np.eye((depth - 1) * free)
    values, vectors = np.linalg.eig(phi)
    left = np.linalg.inv(vectors)  # rows: left eigenvectors
    chosen = left[np.abs(values) > 1.0] if unstable else left[np.abs(values) < 1.0]
    real = np.vstack([chosen.real, chosen.imag])
    u, s, _ = np.linalg.svd(real.T, full_matrices=False)
    rank = int((s > 1e-10 * s.max()).sum()) if s.size else 0
    return u[:, :rank].T @ np.kron(np.eye(depth), basis.T), int((np.abs(values) > 1.0).sum())


def row_scales(model: Model, q_rest: np.ndarray, h: float, alpha: list[float]) -> np.ndarray:
    """The largest entry of each elastic row of the rest iteration matrix (flexdae scales by the same)."""
    zero = np.zeros(model.n)
    mass, damping, stiffness = (np.array(x) for x in model.slopes(q_rest, zero, zero))
    lead = mass * (alpha[0] / h) ** 2 + damping * alpha[0] / h + stiffness
    return np.abs(lead[model.elastic]).max(axis=1)


def quasi_static_guess(model: Model, z: np.ndarray, q_start: np.ndarray, stride: int = 8) -> np.ndarray:
    """The rest state of every `stride`-th reference sample, linear in between (flexdae's start guess)."""
    length = z.shape[0]
    points = sorted(set(range(0, length, stride)) | {length - 1})
    rests, previous = [], q_start
    for k in points:
        previous = model.rest(z[k], previous)
        rests.append(previous)
    return np.array([np.interp(np.arange(length), points, [r[i] for r in rests]) for i in range(model.n)]).T


def window_system(model: Model, z: np.ndarray, h: float, order: int, start_rows, end_rows, q_start, q_end, scales):
    """The residual of every sample of the window in the unknowns `Q` (N x L)."""
    alpha = BDF[order]
    beta = list(np.convolve(alpha, alpha))
    depth = len(beta) - 1
    length = z.shape[0]
    n = model.n
    Q = ca.MX.sym("Q", n, length)
    V = sum(alpha[i] * Q[:, depth - i : length - i] for i in range(len(alpha))) / h
    A = sum(beta[i] * Q[:, depth - i : length - i] for i in range(depth + 1)) / h**2
    count = length - depth
    residual = model.residual.map(count)(Q[:, depth:], V, A)
    outputs = model.output.map(length)(Q) - ca.DM(z.T)
    start = start_rows @ ca.vec(ca.horzcat(*[Q[:, depth - 1 - i] - q_start for i in range(depth)]))
    end = end_rows @ ca.vec(ca.horzcat(*[Q[:, length - 1 - i] - q_end for i in range(depth)]))
    elastic = residual[model.elastic, :] / ca.repmat(ca.DM(scales), 1, count)
    g = ca.vertcat(ca.vec(elastic), ca.vec(outputs), start, end)
    return Q, g


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--spec", type=Path, required=True)
    parser.add_argument("--reference", type=Path, required=True)
    parser.add_argument("--h", type=float, required=True)
    parser.add_argument("--flexdae", type=Path, required=True)
    parser.add_argument("--order", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("out/horizon-peer"))
    args = parser.parse_args()
    robot = spec.load(args.spec)
    model = Model(robot)
    args.out.mkdir(parents=True, exist_ok=True)
    flexdae_csv = args.out / "flexdae.csv"
    command = [str(args.flexdae), "ffw", "--spec", str(args.spec), "--reference", str(args.reference), "--h", str(args.h),
               "--order", str(args.order), "--noncausal", "--post-actuation", "0", "--out", str(flexdae_csv)]

    def flexdae_seconds() -> float:
        message = subprocess.run(command, check=True, capture_output=True, text=True).stdout
        return float(re.search(r"over the window \(last step [^)]*\) in ([0-9.]+) s", message).group(1))

    first = flexdae_seconds()
    ours = np.loadtxt(flexdae_csv, delimiter=",", skiprows=1, ndmin=2)
    n, m = model.n, model.m
    q_flexdae = ours[:, 1 + m : 1 + m + n]
    t0 = ours[0, 0]
    reference = np.loadtxt(args.reference, delimiter=",", skiprows=1, ndmin=2)[:, 1:]
    alpha = BDF[args.order]
    beta = list(np.convolve(alpha, alpha))
    depth = len(beta) - 1
    n_pre = int(round(-t0 / args.h))
    z = np.vstack([np.repeat(reference[:1], depth - 1 + n_pre, axis=0), reference])
    q_start = q_flexdae[0]  # the rest state both start from
    q_end = model.rest(reference[-1], q_flexdae[-1])
    start_rows, n_u = boundary_rows(model, q_start, args.h, alpha, beta, unstable=False)
    end_rows, _ = boundary_rows(model, q_end, args.h, alpha, beta, unstable=True)
    scales = row_scales(model, q_start, args.h, alpha)
    Q, g = window_system(model, z, args.h, args.order, start_rows, end_rows, q_start, q_end, scales)
    # rows scaled to position units as flexdae's; the iteration stops on its step, near
    # the positions' rounding, like flexdae's
    options = {"abstol": 1e-13, "abstolStep": 1e-12, "max_iter": 30}
    rootfinder = ca.rootfinder("horizon", "newton", ca.Function("g", [ca.vec(Q)], [g]), options)
    guess = quasi_static_guess(model, z, q_start).ravel()
    rounds = []
    for r in range(args.rounds):
        ours_s = first if r == 0 else flexdae_seconds()
        clock = time.perf_counter()
        solution = np.array(rootfinder(guess)).reshape(z.shape[0], n)
        rounds.append((ours_s, time.perf_counter() - clock))
    q_peer = solution[depth - 1 :]
    difference = float(np.abs(q_peer - q_flexdae).max())
    print(json.dumps({
        "robot": robot.name,
        "h": args.h,
        "order": args.order,
        "samples": int(z.shape[0]),
        "unknowns": int(z.shape[0] * n),
        "unstable_roots": n_u,
        "flexdae_seconds": [round(o, 4) for o, _ in rounds],
        "casadi_newton_seconds": [round(t, 4) for _, t in rounds],
        "speedup_per_round": [round(t / o, 2) for o, t in rounds],
        "speedup_median": float(np.median([t / o for o, t in rounds])),
        "q_a_max_difference_rad": difference,
    }, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
