"""Increment arithmetic: ``f(x + d) - f(x)`` to the rounding of ``d``, not of ``f``.

The feedforward torque holds the fourth difference of the arm positions, so
the output constraint must be met between samples to far better than the
rounding of ``Gamma(q_a)`` itself (1e-16 of a tool 2 m out). Subtracting two
evaluations of ``Gamma`` cannot give that; re-evaluating its algorithm on
(value, increment) pairs can: every operation passes on its increment in a
form without cancellation, e.g. ``(a + da)(b + db) - ab = a db + da (b + db)``
or ``atan2`` of the cross and dot products for an angle.
"""

from __future__ import annotations

import casadi as ca


class UnsupportedIncrement(Exception):
    """An operation without an increment rule."""


def _unary(op, a, da):
    """``op(a + da) - op(a)`` for a one-operand operation."""
    if op == ca.OP_ASSIGN:
        return da
    if op == ca.OP_NEG:
        return -da
    if op == ca.OP_TWICE:
        return 2 * da
    if op == ca.OP_SQ:
        return da * (2 * a + da)
    if op == ca.OP_SQRT:
        return da / (ca.sqrt(a + da) + ca.sqrt(a))
    if op == ca.OP_INV:
        return -da / (a * (a + da))
    if op == ca.OP_SIN:
        return 2 * ca.cos(a + da / 2) * ca.sin(da / 2)
    if op == ca.OP_COS:
        return -2 * ca.sin(a + da / 2) * ca.sin(da / 2)
    raise AssertionError(op)


def _binary(op, a, b, da, db):
    """``op(a + da, b + db) - op(a, b)`` for a two-operand operation."""
    if op == ca.OP_ADD:
        return da + db
    if op == ca.OP_SUB:
        return da - db
    if op == ca.OP_MUL:
        return a * db + da * (b + db)
    if op == ca.OP_DIV:
        return (da * b - a * db) / (b * (b + db))
    if op == ca.OP_ATAN2:
        # the angle between (b, a) and (b + db, a + da), taken the short way
        return ca.atan2(b * da - a * db, b * (b + db) + a * (a + da))
    raise AssertionError(op)


_VALUE = {
    ca.OP_ASSIGN: lambda a: a, ca.OP_NEG: lambda a: -a, ca.OP_TWICE: lambda a: 2 * a,
    ca.OP_SQ: lambda a: a * a, ca.OP_SQRT: ca.sqrt, ca.OP_INV: lambda a: 1 / a,
    ca.OP_SIN: ca.sin, ca.OP_COS: ca.cos,
    ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b, ca.OP_DIV: lambda a, b: a / b, ca.OP_ATAN2: ca.atan2,
}
"""The value of each operation that has an increment rule."""


def increment(f: ca.Function, values: list[ca.SX], increments: list[ca.SX | None]) -> list[ca.SX]:
    """The increments of ``f``'s outputs when its inputs ``values`` move by
    ``increments`` (``None``: an input that does not move), evaluated on
    ``f``'s own algorithm so that no step subtracts two nearly equal values."""
    zero = ca.SX(0)
    work: dict[int, ca.SX] = {}
    delta: dict[int, ca.SX] = {}
    outputs = [ca.SX.zeros(f.sparsity_out(i)) for i in range(f.n_out())]
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins, outs = f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            moved = increments[ins[0]]
            work[outs[0]] = values[ins[0]][ins[1]]
            delta[outs[0]] = zero if moved is None else moved[ins[1]]
        elif op == ca.OP_CONST:
            work[outs[0]], delta[outs[0]] = ca.SX(f.instruction_constant(k)), zero
        elif op == ca.OP_OUTPUT:
            outputs[outs[0]].nz[outs[1]] = delta[ins[0]]
        elif op not in _VALUE:
            raise UnsupportedIncrement(f"{f.name()}: no increment rule for CasADi operation {op}")
        elif len(ins) == 1:
            a, da = work[ins[0]], delta[ins[0]]
            delta[outs[0]] = zero if da.is_zero() else _unary(op, a, da)
            work[outs[0]] = _VALUE[op](a)
        else:
            (a, b), (da, db) = (work[ins[0]], work[ins[1]]), (delta[ins[0]], delta[ins[1]])
            delta[outs[0]] = zero if da.is_zero() and db.is_zero() else _binary(op, a, b, da, db)
            work[outs[0]] = _VALUE[op](a, b)
    return outputs
