"""Write the spec of a synthetic elastic chain: ``python chain_spec.py R OUT.yaml``.

R bodies of 0.5 m; each turns about one main axis and has elastic DOFs about
the other two (the joint lists rx, ry, rz in that order, the main one among
them), so N = 3 R. The first six bodies' main DOFs are actuated (a spec has at
most six outputs), the rest elastic: M = min(R, 6), with the outputs
x y z rx ry rz in that order. Gravity is off, so that the rest state is the
undeflected start configuration (the cost of a step does not depend on it).

The main axes are z, z, y, z, y, x, then y and z alternately. With the
masses and stiffnesses below, R = 6 (N = 18) is minimum phase near the
benchmark's start configuration (all motors at 0.3 rad): the zero dynamics,
linearised there (tool pose held, motor torques free), have their slowest
eigenvalue at -0.63 1/s. That was the best of all 729 choices of main axes;
an industrial-arm order (z, y, y, x, y, x) puts the elastic base pitch and
the sideways bending of the upper arm and forearm beside actuated axes of
their own plane, and its zero dynamics grow like e^(9000 t): no causal
feedforward exists for it. R = 2 is minimum phase too (-1.45 1/s); R = 4 is
not (+1400 1/s), nor, likely, R = 8 and 10.
"""

from __future__ import annotations

import sys
from pathlib import Path

OUTPUTS = ["x", "y", "z", "rx", "ry", "rz"]
MAIN_AXES = ["rz", "rz", "ry", "rz", "ry", "rx"]


def main_axis(body: int) -> str:
    if body < len(MAIN_AXES):
        return MAIN_AXES[body]
    return "ry" if body % 2 == 0 else "rz"


def chain(bodies: int) -> str:
    motors = min(bodies, 6)
    lines = [
        f"# A synthetic chain of {bodies} elastic bodies (codegen/chain_spec.py): "
        f"N = {3 * bodies}, M = {motors}.",
        f"name: chain{bodies}",
        "gravity: [0.0, 0.0, 0.0]",
        "bodies:",
    ]
    for i in range(bodies):
        mass = 40.0 / (1 + 0.3 * i)
        lines += [
            f"  - name: b{i + 1}",
            f"    mass: {mass:.3f}",
            "    com: [0.25, 0.01, 0.02]",
            f"    inertia: {{xx: {0.05 * mass:.4f}, yy: {0.9 * mass / 12:.4f}, zz: {0.9 * mass / 12:.4f}, xy: 0.001}}",
            "    length: [0.5, 0.0, 0.0]",
            "    joint:",
        ]
        for axis in ("rx", "ry", "rz"):
            if axis != main_axis(i):
                lines.append(f"      - {{axis: {axis}, kind: elastic, stiffness: 5.0e5, damping: 80.0}}")
            elif i < motors:
                lines.append(f"      - {{axis: {axis}, kind: actuated, stiffness: 2.0e5, damping: 60.0, motor: {{inertia: 20.0}}}}")
            else:
                lines.append(f"      - {{axis: {axis}, kind: elastic, stiffness: 2.0e5, damping: 60.0}}")
    lines += ["tool:", f"  body: b{bodies}", f"  outputs: [{', '.join(OUTPUTS[:motors])}]", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) != 3 or not sys.argv[1].isdigit() or int(sys.argv[1]) < 1:
        sys.exit("usage: chain_spec.py BODIES OUT.yaml")
    Path(sys.argv[2]).write_text(chain(int(sys.argv[1])))
