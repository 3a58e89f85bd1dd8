"""Write the spec of a synthetic elastic chain: ``python chain_spec.py R OUT.yaml``.

R bodies of 0.5 m; each turns about one main axis, in the pattern of an
industrial arm (z, y, y, x, y, x, then y and z alternately), and has elastic
DOFs about the other two axes, so N = 3 R. The first six bodies' main DOFs
are actuated (a spec has at most six outputs), the rest elastic: M = min(R, 6),
with the outputs x y z rx ry rz in that order (the roll before the yaw: a
roll about the last link is what the fourth motor, about x, can change). Gravity is off, so that the
rest state is the undeflected start configuration (the cost of a step does not
depend on it).
"""

from __future__ import annotations

import sys
from pathlib import Path

OUTPUTS = ["x", "y", "z", "rx", "ry", "rz"]
MAIN_AXES = ["rz", "ry", "ry", "rx", "ry", "rx"]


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
        main = MAIN_AXES[i] if i < len(MAIN_AXES) else ("ry" if i % 2 == 0 else "rz")
        others = [a for a in ("rx", "ry", "rz") if a != main]
        mass = 40.0 / (1 + 0.3 * i)
        lines += [
            f"  - name: b{i + 1}",
            f"    mass: {mass:.3f}",
            "    com: [0.25, 0.01, 0.02]",
            f"    inertia: {{xx: {0.05 * mass:.4f}, yy: {0.9 * mass / 12:.4f}, zz: {0.9 * mass / 12:.4f}, xy: 0.001}}",
            "    length: [0.5, 0.0, 0.0]",
            "    joint:",
        ]
        if i < motors:
            lines.append(f"      - {{axis: {main}, kind: actuated, stiffness: 2.0e5, damping: 60.0, motor: {{inertia: 20.0}}}}")
        else:
            lines.append(f"      - {{axis: {main}, kind: elastic, stiffness: 2.0e5, damping: 60.0}}")
        for axis in others:
            lines.append(f"      - {{axis: {axis}, kind: elastic, stiffness: 5.0e5, damping: 80.0}}")
    lines += ["tool:", f"  body: b{bodies}", f"  outputs: [{', '.join(OUTPUTS[:motors])}]", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) != 3 or not sys.argv[1].isdigit() or int(sys.argv[1]) < 1:
        sys.exit("usage: chain_spec.py BODIES OUT.yaml")
    Path(sys.argv[2]).write_text(chain(int(sys.argv[1])))
