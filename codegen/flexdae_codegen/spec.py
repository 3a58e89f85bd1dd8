"""Robot spec: YAML 1.2 loading and validation.

A spec describes the *structure* of a serial-link elastic robot (bodies, the
ordered DOFs of each joint, the tool and its outputs) and the nominal *values*
of its parameters.  Validation collects every problem it finds, each naming the
field path and what is allowed, and raises one :class:`SpecError` with all of
them.  The Rust crate ``flexdae-spec`` applies the same rules at run time; the
shared fixtures in ``tests/specs/invalid`` keep the two sides in step.
"""

from __future__ import annotations

import hashlib
import math
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

ROTATION_AXES = ("rx", "ry", "rz")
TRANSLATION_AXES = ("tx", "ty", "tz")
AXES = ROTATION_AXES + TRANSLATION_AXES
OUTPUT_NAMES = ("x", "y", "z", "rx", "ry", "rz")
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
XYZ = ("x", "y", "z")
NAME_PATTERN = re.compile(r"^[a-z][a-z0-9_]*$")
BODY_NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
STRUCTURE_HEADER = "flexdae-structure v1"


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


# Optional keys of a motor: the arm-side torque (N m) and speed (rad/s) the
# feedforward is checked against (runtime only; not model parameters).
MOTOR_LIMITS = ("torque_limit", "speed_limit")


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
        params: list[tuple[str, float]] = [
            (f"gravity.{a}", v) for a, v in zip(XYZ, self.gravity)
        ]
        for b in self.bodies:
            params.append((f"{b.name}.mass", b.mass))
            params += [(f"{b.name}.com.{a}", v) for a, v in zip(XYZ, b.com)]
            params += [(f"{b.name}.inertia.{k}", b.inertia[k]) for k in INERTIA_KEYS]
            params += [(f"{b.name}.length.{a}", v) for a, v in zip(XYZ, b.length)]
            for d in b.joint:
                prefix = f"{b.name}.joint.{d.axis}"
                params += [(f"{prefix}.{s}", v) for s, v in d.spring.coefficients]
                params.append((f"{prefix}.damping", d.damping))
                if d.kind == "actuated":
                    params.append((f"{prefix}.motor.inertia", d.motor_inertia))
        params += [(f"tool.offset.{a}", v) for a, v in zip(XYZ, self.tool_offset)]
        return params

    def structure(self) -> str:
        """Canonical text of everything that is baked into generated code."""
        lines = [STRUCTURE_HEADER]
        for b in self.bodies:
            lines.append(f"body {b.name}")
            if any(a != 0.0 for a in b.orientation):
                # the exact bits: the Rust loader writes the same text
                lines.append("orientation " + " ".join(_bits(a) for a in b.orientation))
            for d in b.joint:
                lines.append(f"dof {d.body} {d.axis} {d.kind} {d.spring.law}")
        lines.append(f"tool {self.tool_body}")
        lines.append("outputs " + " ".join(self.outputs))
        return "\n".join(lines) + "\n"



class _Checker:
    """Collects problems while walking the YAML tree."""

    def __init__(self) -> None:
        self.problems: list[str] = []
        self.warnings: list[str] = []

    def fail(self, where: str, what: str) -> None:
        self.problems.append(f"{where}: {what}")

    def mapping(self, node, where: str, required: tuple, optional: tuple) -> dict | None:
        if not isinstance(node, dict):
            self.fail(where, f"expected a mapping, got {_kind(node)}")
            return None
        allowed = required + optional
        for key in node:
            if key not in allowed:
                self.fail(_join(where, str(key)), f"unknown key (allowed: {', '.join(allowed)})")
        for key in required:
            if key not in node:
                self.fail(_join(where, key), "missing field")
        return node

    def number(self, node, where: str, minimum: float | None = None, strict: bool = False):
        if isinstance(node, bool) or not isinstance(node, (int, float)):
            self.fail(where, f"expected a number, got {_kind(node)}")
            return None
        value = float(node)
        if not math.isfinite(value):
            self.fail(where, f"must be a finite number (got {node})")
            return None
        if minimum is not None:
            if strict and not value > minimum:
                self.fail(where, f"must be > {_fmt(minimum)} (got {_fmt(value)})")
                return None
            if not strict and not value >= minimum:
                self.fail(where, f"must be >= {_fmt(minimum)} (got {_fmt(value)})")
                return None
        return value

    def vector3(self, node, where: str):
        if not isinstance(node, list) or len(node) != 3:
            self.fail(where, f"expected a list of 3 numbers, got {_kind(node)}")
            return None
        values = [self.number(v, f"{where}[{i}]") for i, v in enumerate(node)]
        return None if any(v is None for v in values) else tuple(values)

    def string(self, node, where: str, pattern: re.Pattern | None = None, choices=None):
        if not isinstance(node, str):
            self.fail(where, f"expected a string, got {_kind(node)}")
            return None
        if choices is not None and node not in choices:
            self.fail(where, f"unknown value '{node}' (allowed: {', '.join(choices)})")
            return None
        if pattern is not None and not pattern.match(node):
            self.fail(where, f"'{node}' does not match {pattern.pattern}")
            return None
        return node


def _bits(value: float) -> str:
    """The IEEE 754 bits of a double, 16 hex digits."""
    return f"{struct.unpack('<Q', struct.pack('<d', value))[0]:016x}"


def _kind(node) -> str:
    if node is None:
        return "nothing"
    if isinstance(node, bool):
        return "a boolean"
    if isinstance(node, (int, float)):
        return "a number"
    if isinstance(node, str):
        return f"the string '{node}'"
    if isinstance(node, list):
        return f"a list of {len(node)}"
    if isinstance(node, dict):
        return "a mapping"
    return type(node).__name__


def _fmt(value: float) -> str:
    return repr(float(value))


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _check_inertia(ck: _Checker, node, where: str) -> dict[str, float] | None:
    node = ck.mapping(node, where, (), INERTIA_KEYS)
    if node is None:
        return None
    values = {}
    for key in INERTIA_KEYS:
        value = ck.number(node[key], f"{where}.{key}") if key in node else 0.0
        if value is None:
            return None
        values[key] = value
    j = values
    tensor = np.array(
        [[j["xx"], j["xy"], j["xz"]], [j["xy"], j["yy"], j["yz"]], [j["xz"], j["yz"], j["zz"]]]
    )
    eigenvalues = np.linalg.eigvalsh(tensor)
    tol = 1e-12 * max(1.0, float(np.abs(eigenvalues).max()))
    if eigenvalues.min() < -tol:
        ck.fail(
            where,
            "inertia tensor is not positive semi-definite "
            f"(smallest eigenvalue {_fmt(eigenvalues.min())})",
        )
        return None
    a, b, c = j["xx"], j["yy"], j["zz"]
    if a + b < c - tol or a + c < b - tol or b + c < a - tol:
        ck.warnings.append(
            f"{where}: principal moments violate the triangle inequality "
            "(fine for a planar model that only uses one of them)"
        )
    return values


SOFT_STIFF_KEYS = ("low", "high", "transition")


def _check_soft_stiff(ck: _Checker, node, where: str) -> Spring | None:
    node = ck.mapping(node, where, SOFT_STIFF_KEYS, ())
    if node is None or any(k not in node for k in SOFT_STIFF_KEYS):
        return None
    low, high, transition = (ck.number(node[k], f"{where}.{k}", minimum=0.0, strict=True) for k in SOFT_STIFF_KEYS)
    if None in (low, high, transition):
        return None
    if high < low:
        ck.fail(f"{where}.high", f"must be at least low = {low!r} (got {high!r})")
        return None
    return Spring(
        "soft_stiff",
        (("stiffness.low", low), ("stiffness.high", high), ("stiffness.transition", transition)),
    )


def _check_spring(ck: _Checker, node, where: str) -> Spring | None:
    if isinstance(node, dict) and any(k in node for k in SOFT_STIFF_KEYS):
        return _check_soft_stiff(ck, node, where)
    if isinstance(node, dict):
        node = ck.mapping(node, where, ("k1", "k3"), ())
        if node is None or "k1" not in node or "k3" not in node:
            return None
        k1 = ck.number(node["k1"], f"{where}.k1", minimum=0.0, strict=True)
        k3 = ck.number(node["k3"], f"{where}.k3", minimum=0.0)
        if k1 is None or k3 is None:
            return None
        return Spring("cubic", (("stiffness.k1", k1), ("stiffness.k3", k3)))
    k = ck.number(node, where, minimum=0.0, strict=True)
    return None if k is None else Spring("linear", (("stiffness", k),))


def _check_dof(ck: _Checker, node, where: str, body: str) -> Dof | None:
    node = ck.mapping(node, where, ("axis", "kind", "stiffness", "damping"), ("motor",))
    if node is None:
        return None
    axis = ck.string(node.get("axis"), f"{where}.axis", choices=AXES) if "axis" in node else None
    kind = (
        ck.string(node.get("kind"), f"{where}.kind", choices=("actuated", "elastic"))
        if "kind" in node
        else None
    )
    spring = _check_spring(ck, node["stiffness"], f"{where}.stiffness") if "stiffness" in node else None
    damping = ck.number(node["damping"], f"{where}.damping", minimum=0.0) if "damping" in node else None
    motor_inertia = None
    if kind == "actuated":
        if "motor" not in node:
            ck.fail(f"{where}.motor", "missing field (an actuated DOF needs motor: {inertia: ...})")
        else:
            motor = ck.mapping(node["motor"], f"{where}.motor", ("inertia",), MOTOR_LIMITS)
            if motor is not None and "inertia" in motor:
                motor_inertia = ck.number(
                    motor["inertia"], f"{where}.motor.inertia", minimum=0.0, strict=True
                )
            # the limits do not enter the model: checked here, read by the feedforward
            for key in MOTOR_LIMITS:
                if motor is not None and key in motor:
                    ck.number(motor[key], f"{where}.motor.{key}", minimum=0.0, strict=True)
    elif kind == "elastic" and "motor" in node:
        ck.fail(f"{where}.motor", "only an actuated DOF has a motor")
    if None in (axis, kind, spring, damping) or (kind == "actuated" and motor_inertia is None):
        return None
    return Dof(body, axis, kind, spring, damping, motor_inertia)


def _check_body(ck: _Checker, node, where: str) -> Body | None:
    node = ck.mapping(node, where, ("name", "mass", "com", "inertia", "length", "joint"), ("orientation",))
    if node is None:
        return None
    name = ck.string(node.get("name"), f"{where}.name", pattern=BODY_NAME_PATTERN) if "name" in node else None
    mass = ck.number(node["mass"], f"{where}.mass", minimum=0.0) if "mass" in node else None
    com = ck.vector3(node["com"], f"{where}.com") if "com" in node else None
    inertia = _check_inertia(ck, node["inertia"], f"{where}.inertia") if "inertia" in node else None
    length = ck.vector3(node["length"], f"{where}.length") if "length" in node else None
    joint = None
    if "joint" in node:
        if not isinstance(node["joint"], list):
            ck.fail(f"{where}.joint", f"expected a list of DOFs, got {_kind(node['joint'])}")
        else:
            dofs = [
                _check_dof(ck, d, f"{where}.joint[{i}]", name or "?")
                for i, d in enumerate(node["joint"])
            ]
            axes = [d.axis for d in dofs if d is not None]
            for axis in sorted(set(axes)):
                if axes.count(axis) > 1:
                    ck.fail(f"{where}.joint", f"axis {axis} appears {axes.count(axis)} times in one joint")
            actuated = [d for d in dofs if d is not None and d.kind == "actuated"]
            if len(actuated) > 1:
                ck.fail(
                    f"{where}.joint",
                    f"{len(actuated)} actuated DOFs ({', '.join(d.axis for d in actuated)}); "
                    "at most one per body",
                )
            if all(d is not None for d in dofs):
                joint = tuple(dofs)
    orientation = (0.0, 0.0, 0.0)
    if "orientation" in node:
        orientation = ck.vector3(node["orientation"], f"{where}.orientation")
    if None in (name, mass, com, inertia, length, joint, orientation):
        return None
    return Body(name, mass, com, inertia, length, joint, orientation)


def validate(data, source: str = "<spec>") -> RobotSpec:
    """Validate a parsed YAML document; raise :class:`SpecError` listing every problem."""
    ck = _Checker()
    root = ck.mapping(data, "", ("name", "gravity", "bodies", "tool"), ())
    if root is None:
        raise SpecError(source, ck.problems)
    name = ck.string(root.get("name"), "name", pattern=NAME_PATTERN) if "name" in root else None
    gravity = ck.vector3(root["gravity"], "gravity") if "gravity" in root else None
    bodies: list[Body | None] = []
    if "bodies" in root:
        if not isinstance(root["bodies"], list) or not root["bodies"]:
            ck.fail("bodies", f"expected a non-empty list of bodies, got {_kind(root['bodies'])}")
        else:
            bodies = [_check_body(ck, b, f"bodies[{i}]") for i, b in enumerate(root["bodies"])]
    names = [b.name for b in bodies if b is not None]
    for n in sorted(set(names)):
        if names.count(n) > 1:
            ck.fail("bodies", f"duplicate body name '{n}'")

    tool_body = tool_offset = outputs = None
    if "tool" in root:
        tool = ck.mapping(root["tool"], "tool", ("body", "outputs"), ("offset",))
        if tool is not None:
            if "body" in tool:
                tool_body = ck.string(tool["body"], "tool.body")
                if tool_body is not None and bodies and all(b is not None for b in bodies):
                    if tool_body not in names:
                        ck.fail("tool.body", f"unknown body '{tool_body}' (bodies: {', '.join(names)})")
                        tool_body = None
            if "offset" in tool:
                tool_offset = ck.vector3(tool["offset"], "tool.offset")
            elif tool_body is not None and tool_body in names:
                tool_offset = next(b.length for b in bodies if b is not None and b.name == tool_body)
            if "outputs" in tool:
                outs = tool["outputs"]
                if not isinstance(outs, list) or not outs:
                    ck.fail("tool.outputs", f"expected a non-empty list, got {_kind(outs)}")
                else:
                    checked = [
                        ck.string(o, f"tool.outputs[{i}]", choices=OUTPUT_NAMES)
                        for i, o in enumerate(outs)
                    ]
                    for o in sorted({c for c in checked if c is not None}):
                        if checked.count(o) > 1:
                            ck.fail("tool.outputs", f"duplicate output '{o}'")
                    if all(c is not None for c in checked):
                        outputs = tuple(checked)
    if outputs is not None and bodies and all(b is not None for b in bodies):
        n_motors = sum(1 for b in bodies for d in b.joint if d.kind == "actuated")
        if len(outputs) != n_motors:
            ck.fail(
                "tool.outputs",
                f"{len(outputs)} outputs but {n_motors} actuated DOFs; the numbers must be equal",
            )
    if ck.problems:
        raise SpecError(source, ck.problems)
    return RobotSpec(
        name=name,
        gravity=gravity,
        bodies=tuple(bodies),
        tool_body=tool_body,
        tool_offset=tool_offset,
        outputs=outputs,
        source=source,
        warnings=tuple(ck.warnings),
    )


# The largest spec file read (the Rust loader's MAX_SPEC_BYTES).
MAX_SPEC_BYTES = 1 << 20


def load(path: str | Path, display: str | None = None) -> RobotSpec:
    """Read and validate a spec file.  ``display`` is the name used in messages."""
    path = Path(path)
    source = display or str(path)
    try:
        size = path.stat().st_size
        if size > MAX_SPEC_BYTES:
            raise SpecError(
                source,
                [f"file of {size} bytes: a spec is a few kB, and more than {MAX_SPEC_BYTES} is refused unread"],
            )
        raw = path.read_bytes()
    except OSError as e:
        raise SpecError(source, [f"cannot read file: {e.strerror}"]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError(source, ["not UTF-8 text"]) from None
    try:
        data = YAML(typ="safe", pure=True).load(text)  # YAML 1.2: 1.0e5 is a float
    except YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "YAML"
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise SpecError(source, [f"{where}: invalid YAML: {problem}"]) from None
    except RecursionError:
        raise SpecError(source, ["YAML: invalid YAML: recursion limit exceeded (nested too deeply)"]) from None
    spec = validate(data, source)
    return RobotSpec(**{**spec.__dict__, "source_sha256": hashlib.sha256(raw).hexdigest()})
