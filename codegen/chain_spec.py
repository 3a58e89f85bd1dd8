"""Write the spec of a synthetic elastic chain: ``python chain_spec.py R OUT.yaml``.

Two layouts of R bodies, gravity off (the rest state is then the undeflected
start configuration; the cost of a step does not depend on it):

- R <= 4: every body turns about one main axis (z, z, y, z), actuated, and
  has elastic DOFs about the other two; N = 3 R, M = R, outputs x, y, z, rx
  (the first R). R = 2 is minimum phase at the benchmark start (slowest
  zero-dynamics pole -1.46 1/s); R = 4 is not (+1400 1/s).
- R >= 6: an elastic arm of R - 3 bodies and a wrist of three. Arm bodies 1,
  2 and ceil((R - 3) / 2) + 1 turn about z, actuated, with elastic bends
  about x and y; the other arm bodies are elastic segments (x, y and z).
  The wrist bodies carry only their actuated axis (y, x, y) and are
  disc-like (roll inertia large, as a flange or tool plate). N = 3 R - 6,
  M = 6, outputs the full tool pose. R = 8 (N = 18) is minimum phase at the
  start (-0.15 1/s at 7 Hz, `flexdae zeros`) and its feedforward runs the
  whole benchmark circle.

Why the wrist is rigid: behind a joint with d rotational DOFs the tool pose's
acceleration spans at most 3 + (motors from that joint on) + (3 - d)
directions (the joint point's acceleration, the motors, the joint's
constraint moments). With six outputs, a joint with three rotational DOFs
needs three motors from it to the tool, so the last three bodies cannot be
elastic in all directions: the issue-style chain with R >= 5 and elastic
DOFs in every body has a rank-deficient decoupling matrix and its
feedforward DAE is of higher index (`ZeroDynamicsError::RelativeDegree`).
R = 5 has no layout here.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

OUTPUTS = ["x", "y", "z", "rx", "ry", "rz"]
SHORT_CHAIN_AXES = ["rz", "rz", "ry", "rz"]
WRIST_AXES = ["ry", "rx", "ry"]
ARM_LENGTH, WRIST_LENGTH = 0.5, 0.1


def layout(bodies: int) -> list[tuple[str | None, list[str]]]:
    """Per body: the actuated axis (or None) and the elastic axes."""
    if 1 <= bodies <= len(SHORT_CHAIN_AXES):
        return [(a, [e for e in ("rx", "ry", "rz") if e != a]) for a in SHORT_CHAIN_AXES[:bodies]]
    if bodies < 6:
        raise ValueError(f"R = {bodies}: choose R <= 4 or R >= 6")
    arm = bodies - 3
    actuated = {0, 1, math.ceil(arm / 2)}
    rows: list[tuple[str | None, list[str]]] = [
        ("rz", ["rx", "ry"]) if i in actuated else (None, ["rx", "ry", "rz"]) for i in range(arm)
    ]
    return rows + [(a, []) for a in WRIST_AXES]


def body_lines(i: int, actuated: str | None, elastic: list[str], wrist: int | None) -> list[str]:
    """Body ``i``; ``wrist`` its place in the wrist (0, 1, 2), or None in the arm."""
    length = ARM_LENGTH if wrist is None else WRIST_LENGTH
    mass = 40.0 / (1 + 0.3 * i) if wrist is None else 3.0 - wrist
    roll = 0.05 * mass
    # a slender link; a disc for the wrist (xx = yy + zz less its length term)
    across = 0.9 * mass / 12 if wrist is None else roll / 2 + mass * length**2 / 12
    lines = [
        f"  - name: b{i + 1}",
        f"    mass: {mass:.3f}",
        f"    com: [{length / 2}, 0.01, 0.02]",
        f"    inertia: {{xx: {roll:.4f}, yy: {across:.4f}, zz: {across:.4f}, xy: 0.001}}",
        f"    length: [{length}, 0.0, 0.0]",
        "    joint:",
    ]
    for axis in ("rx", "ry", "rz"):
        if axis == actuated:
            lines.append(f"      - {{axis: {axis}, kind: actuated, stiffness: 2.0e5, damping: 60.0, motor: {{inertia: 20.0}}}}")
        elif axis in elastic:
            lines.append(f"      - {{axis: {axis}, kind: elastic, stiffness: 5.0e5, damping: 80.0}}")
    return lines


def chain(bodies: int) -> str:
    rows = layout(bodies)
    n = sum(len(e) + (a is not None) for a, e in rows)
    motors = sum(a is not None for a, _ in rows)
    lines = [
        f"# A synthetic elastic chain of {bodies} bodies (codegen/chain_spec.py): N = {n}, M = {motors}.",
        f"name: chain{bodies}",
        "gravity: [0.0, 0.0, 0.0]",
        "bodies:",
    ]
    for i, (actuated, elastic) in enumerate(rows):
        lines += body_lines(i, actuated, elastic, wrist=i - (bodies - 3) if bodies >= 6 and i >= bodies - 3 else None)
    lines += ["tool:", f"  body: b{bodies}", f"  outputs: [{', '.join(OUTPUTS[:motors])}]", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) != 3 or not sys.argv[1].isdigit():
        sys.exit("usage: chain_spec.py BODIES OUT.yaml")
    try:
        text = chain(int(sys.argv[1]))
    except ValueError as e:
        sys.exit(str(e))
    Path(sys.argv[2]).write_text(text)
