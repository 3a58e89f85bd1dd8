"""The IR is a faithful copy of each CasADi function: an interpreter of its
instruction list gives CasADi's own numbers."""

import json
import math

import numpy as np
import pytest

from conftest import REPO
from flexdae_codegen import functions, ir, kane, spec

SPECS = sorted((REPO / "robot-specs").glob("*.yaml"))

UNARY = {
    "assign": lambda a: a, "neg": lambda a: -a, "sq": lambda a: a * a, "twice": lambda a: 2 * a,
    "inv": lambda a: 1 / a, "abs": abs, "sqrt": math.sqrt, "sin": math.sin, "cos": math.cos,
    "tan": math.tan, "asin": math.asin, "acos": math.acos, "atan": math.atan, "exp": math.exp,
    "log": math.log, "sinh": math.sinh, "cosh": math.cosh, "tanh": math.tanh,
}
BINARY = {
    "add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
    "div": lambda a, b: a / b, "pow": lambda a, b: a**b, "atan2": math.atan2,
    "min": min, "max": max, "hypot": math.hypot, "copysign": math.copysign,
}


def interpret(fir: dict, inputs: list[np.ndarray]) -> list[np.ndarray]:
    w = [0.0] * fir["work_size"]
    outs = [np.zeros((o["rows"], o["cols"])) for o in fir["outputs"]]
    for ins in fir["instructions"]:
        op = ins[0]
        if op == "input":
            w[ins[1]] = float(inputs[ins[2]][ins[3]])
        elif op == "const":
            w[ins[1]] = ins[2]
        elif op == "output":
            r, c = fir["outputs"][ins[1]]["nonzeros"][ins[2]]
            outs[ins[1]][r, c] = w[ins[3]]
        elif len(ins) == 3:
            w[ins[1]] = UNARY[op](w[ins[2]])
        else:
            w[ins[1]] = BINARY[op](w[ins[2]], w[ins[3]])
    return outs


@pytest.mark.parametrize("path", SPECS, ids=[p.stem for p in SPECS])
def test_ir_interpreter_matches_casadi(path):
    robot = spec.load(path)
    built = functions.build(kane.derive(robot))
    document = json.loads(json.dumps(ir.robot_ir(robot, built, path.name)))  # through JSON, as the emitter reads it
    rng = np.random.default_rng(3)
    p = np.array([v for _, v in robot.parameters()]) * rng.uniform(0.8, 1.2, len(robot.parameters()))
    for mf, fir in zip(built, document["functions"]):
        f = mf.function
        args = [p] + [rng.uniform(-1, 1, f.numel_in(i)) for i in range(1, f.n_in())]
        expected = f(*args)
        expected = [expected] if f.n_out() == 1 else expected
        for got, want in zip(interpret(fir, args), expected):
            want = want.full()
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * max(1, np.abs(want).max()))


def test_document_lists_names_and_structure():
    robot = spec.load(REPO / "robot-specs" / "planar5dof.yaml")
    doc = ir.robot_ir(robot, functions.build(kane.derive(robot)), "planar5dof.yaml")
    assert doc["format"] == ir.FORMAT
    assert doc["robot"]["dofs"] == ["rb1.ry", "rb2.ry", "rb3.ry"]
    assert doc["robot"]["motors"] == ["rb1.ry", "rb2.ry"]
    assert doc["robot"]["structure"] == robot.structure()
    assert len(doc["robot"]["parameter_names"]) == len(doc["robot"]["parameter_values"])
