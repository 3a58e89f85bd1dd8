"""The model IR: what the Rust emitter needs, as plain JSON.

Each function is a straight-line instruction list read from CasADi's SX
instruction API.  An instruction is a list whose first element names the
operation:

    ["input",  w, i, k]      w := input i, element k
    ["const",  w, value]     w := value
    ["output", i, k, w]      output i, non-zero k := w
    [op, w, a]               unary:  w := op(a)
    [op, w, a, b]            binary: w := op(a, b)

``w``, ``a`` and ``b`` are work-vector slots (reused by CasADi). Outputs list
their non-zeros as ``[row, col]`` pairs in CasADi's column-major order.
"""

from __future__ import annotations

import casadi as ca

from .functions import ModelFunction
from .spec import RobotSpec

FORMAT = "flexdae-ir/1"

UNARY = {
    "OP_ASSIGN": "assign", "OP_NEG": "neg", "OP_SQ": "sq", "OP_TWICE": "twice",
    "OP_SQRT": "sqrt", "OP_SIN": "sin", "OP_COS": "cos", "OP_TAN": "tan",
    "OP_ASIN": "asin", "OP_ACOS": "acos", "OP_ATAN": "atan", "OP_EXP": "exp",
    "OP_LOG": "log", "OP_FABS": "abs", "OP_INV": "inv", "OP_SIGN": "sign",
    "OP_SINH": "sinh", "OP_COSH": "cosh", "OP_TANH": "tanh",
}
BINARY = {
    "OP_ADD": "add", "OP_SUB": "sub", "OP_MUL": "mul", "OP_DIV": "div",
    "OP_POW": "pow", "OP_CONSTPOW": "pow", "OP_ATAN2": "atan2", "OP_FMIN": "min",
    "OP_FMAX": "max", "OP_HYPOT": "hypot", "OP_COPYSIGN": "copysign",
}
_UNARY = {getattr(ca, k): v for k, v in UNARY.items()}
_BINARY = {getattr(ca, k): v for k, v in BINARY.items()}


class UnsupportedOperation(Exception):
    """A CasADi operation the emitter has no Rust translation for."""


def function_ir(mf: ModelFunction) -> dict:
    """IR of one function."""
    f = mf.function
    instructions = []
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins, outs = f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            instructions.append(["input", outs[0], ins[0], ins[1]])
        elif op == ca.OP_OUTPUT:
            instructions.append(["output", outs[0], outs[1], ins[0]])
        elif op == ca.OP_CONST:
            instructions.append(["const", outs[0], float(f.instruction_constant(k))])
        elif op in _UNARY:
            instructions.append([_UNARY[op], outs[0], ins[0]])
        elif op in _BINARY:
            instructions.append([_BINARY[op], outs[0], ins[0], ins[1]])
        else:
            raise UnsupportedOperation(f"{f.name()}: CasADi operation {op} has no translation")
    inputs = [{"name": f.name_in(i), "size": f.numel_in(i)} for i in range(f.n_in())]
    outputs = []
    for i in range(f.n_out()):
        sp = f.sparsity_out(i)
        rows, cols = sp.get_triplet()
        outputs.append({
            "name": f.name_out(i),
            "rows": sp.size1(),
            "cols": sp.size2(),
            "nonzeros": [[r, c] for r, c in zip(rows, cols)],
        })
    return {
        "name": f.name(),
        "doc": mf.doc,
        "inputs": inputs,
        "outputs": outputs,
        "work_size": f.sz_w(),
        "instructions": instructions,
    }


def robot_ir(spec: RobotSpec, functions: list[ModelFunction], spec_display: str) -> dict:
    """The whole IR document of one robot."""
    params = spec.parameters()
    return {
        "format": FORMAT,
        "robot": {
            "name": spec.name,
            "spec_file": spec_display,
            "spec_sha256": spec.source_sha256,
            "structure": spec.structure(),
            "bodies": [b.name for b in spec.bodies],
            "dofs": [d.name for d in spec.dofs],
            "motors": [d.name for d in spec.motors],
            "outputs": list(spec.outputs),
            "linear_gearboxes": all(d.spring.law == "linear" for d in spec.motors),
            "parameter_names": [n for n, _ in params],
            "parameter_values": [v for _, v in params],
        },
        "functions": [function_ir(mf) for mf in functions],
    }
