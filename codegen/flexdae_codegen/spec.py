"""Robot spec, as the Python stage reads it.

A spec describes the *structure* of a serial-link elastic robot (bodies, the
ordered DOFs of each joint, the tool and its outputs) and the nominal *values*
of its parameters. Specs have one validator: the Rust loader ``flexdae-spec``,
the one the command line and the libraries use at run time. :func:`load` runs
it (``flexdae-emit --spec``) and reads back what it accepted as canonical JSON,
with the parameter list and the structure text; a spec it refuses raises one
:class:`SpecError` with every problem, each naming the field path. So this
stage neither parses YAML nor repeats a rule, and the generated code and the
runtime agree on every spec by construction.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROTATION_AXES = ("rx", "ry", "rz")
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
XYZ = ("x", "y", "z")
REPO = Path(__file__).resolve().parents[2]


class SpecError(Exception):
    """A spec that cannot be used; ``problems`` holds one line per problem."""

    def __init__(self, path: str, problems: list[str]):
        self.path = path
        self.problems = problems
        super().__init__("\n".join(f"{path}: {p}" for p in problems))


@dataclass(frozen=True)
class Spring:
    """A spring law: linear ``k d``, cubic ``k1 d + k3 d^3``, or soft then
    stiff ``high d - (high - low) w tanh(d / w)`` (a strain-wave or cycloid
    gearbox: slope ``low`` at zero torque, ``high`` beyond the transition
    ``w``; analytic, so every derivative the DAE takes is continuous)."""

    law: str  # "linear" | "cubic" | "soft_stiff"
    coefficients: tuple[tuple[str, float], ...]  # parameter suffix -> value


@dataclass(frozen=True)
class Dof:
    """One degree of freedom of a joint."""

    body: str
    axis: str
    kind: str  # "actuated" | "elastic"
    spring: Spring
    damping: float
    motor_inertia: float | None

    @property
    def name(self) -> str:
        return f"{self.body}.{self.axis}"

    @property
    def is_rotation(self) -> bool:
        return self.axis in ROTATION_AXES


@dataclass(frozen=True)
class Body:
    """A rigid body and the joint that connects it to its predecessor."""

    name: str
    mass: float
    com: tuple[float, float, float]
    inertia: dict[str, float]
    length: tuple[float, float, float]
    joint: tuple[Dof, ...]
    # fixed turn of the joint frame from the previous body's frame: roll,
    # pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll)); baked into generated code
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RobotSpec:
    """A validated robot spec."""

    name: str
    gravity: tuple[float, float, float]
    bodies: tuple[Body, ...]
    tool_body: str
    tool_offset: tuple[float, float, float]
    outputs: tuple[str, ...]
    parameter_list: tuple[tuple[str, float], ...] = ()
    structure_text: str = ""
    source: str = ""
    source_sha256: str = ""
    warnings: tuple[str, ...] = field(default_factory=tuple)

    @property
    def dofs(self) -> list[Dof]:
        return [d for b in self.bodies for d in b.joint]

    @property
    def motors(self) -> list[Dof]:
        return [d for d in self.dofs if d.kind == "actuated"]

    def parameters(self) -> list[tuple[str, float]]:
        """Runtime parameters in their canonical order, with nominal values."""
        return list(self.parameter_list)

    def structure(self) -> str:
        """Canonical text of everything that is baked into generated code."""
        return self.structure_text


def from_canonical(data: dict, source: str = "", sha256: str = "") -> RobotSpec:
    """A spec from the loader's canonical JSON (already validated)."""

    def body(b: dict) -> Body:
        joint = tuple(
            Dof(b["name"], d["axis"], d["kind"], Spring(d["law"], tuple((k, v) for k, v in d["coefficients"])),
                d["damping"], d["motor_inertia"])
            for d in b["joint"]
        )
        return Body(b["name"], b["mass"], tuple(b["com"]), dict(zip(INERTIA_KEYS, b["inertia"])), tuple(b["length"]),
                    joint, tuple(b["orientation"]))

    return RobotSpec(
        name=data["name"],
        gravity=tuple(data["gravity"]),
        bodies=tuple(body(b) for b in data["bodies"]),
        tool_body=data["tool_body"],
        tool_offset=tuple(data["tool_offset"]),
        outputs=tuple(data["outputs"]),
        parameter_list=tuple((n, v) for n, v in data["parameters"]),
        structure_text=data["structure"],
        source=source,
        source_sha256=sha256,
        warnings=tuple(data["warnings"]),
    )


def _validated(path: Path, source: str) -> dict:
    """The canonical JSON of the spec at ``path``, from the Rust loader."""
    command = ["cargo", "run", "--quiet", "--release", "--manifest-path", str(REPO / "Cargo.toml"), "-p", "flexdae-emit",
               "--", "--spec", str(path), "--display", source]
    done = subprocess.run(command, capture_output=True, text=True, errors="replace")
    if done.returncode == 2:
        prefix = f"{source}: "
        raise SpecError(source, [line.removeprefix(prefix) for line in done.stderr.splitlines() if line.startswith(prefix)])
    if done.returncode != 0:
        raise SpecError(source, [f"the spec loader (flexdae-emit --spec) failed: {done.stderr.strip()[-2000:]}"])
    return json.loads(done.stdout)


def load(path: str | Path, display: str | None = None) -> RobotSpec:
    """Read and validate a spec file.  ``display`` is the name used in messages."""
    path = Path(path)
    source = display or str(path)
    data = _validated(path, source)
    return from_canonical(data, source, hashlib.sha256(path.read_bytes()).hexdigest())


def loads(text: str, display: str = "<spec>") -> RobotSpec:
    """Validate spec text (through a temporary file)."""
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        return load(f.name, display)
