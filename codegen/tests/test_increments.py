"""Increment arithmetic against the Taylor series, and its refusals."""

import casadi as ca
import numpy as np
import pytest

from flexdae_codegen.increments import UnsupportedIncrement, increment


def _taylor(expr, x, d):
    """The Taylor series of ``expr`` along ``d`` to fourth order: for moves of
    1e-6 its remainder lies far below the rounding of the increment."""
    terms, total = expr, 0
    for k in range(1, 5):
        terms = ca.jtimes(terms, x, d)
        total = total + terms / float(np.prod(range(1, k + 1)))
    return ca.Function("taylor", [x, d], [total])


def test_every_rule_keeps_the_rounding_of_the_increment():
    x, d = ca.SX.sym("x", 3), ca.SX.sym("d", 3)
    expr = ca.vertcat(
        ca.atan2(x[0] * x[1], ca.sqrt(x[2] ** 2 + 1)) - x[2] / x[1],
        ca.sin(x[0]) * (2 * x[1]) - 1 / x[1] + ca.cos(-x[1]) * 3 + x[2],
    )
    f = ca.Function("f", [x], [expr])
    moved = ca.Function("moved", [x, d], increment(f, [x], [d]))
    taylor = _taylor(expr, x, d)
    x0 = np.array([0.7, -1.3, 2.1])
    for size in (1e-6, 1e-8):
        d0 = size * np.array([1.0, -0.3, 2.0])
        exact = np.array(taylor(x0, d0)).ravel()
        error = np.abs(np.array(moved(x0, d0)).ravel() - exact)
        plain = np.abs(np.array(f(x0 + d0) - f(x0)).ravel() - exact)
        assert error.max() < 1e-13 * size, (size, error)
        # the plain difference loses the digits that cancel
        assert plain.max() > 1e-12 * size, (size, plain)


def test_an_input_that_does_not_move_adds_nothing():
    p, x, d = ca.SX.sym("p"), ca.SX.sym("x"), ca.SX.sym("d")
    f = ca.Function("f", [p, x], [p * ca.sin(x) + p ** 2])
    (moved,) = increment(f, [p, x], [None, d])
    g = ca.Function("g", [p, x, d], [moved])
    assert float(g(3.0, 0.4, 0.0)) == 0.0
    assert abs(float(g(3.0, 0.4, 1e-7)) - 3 * (np.sin(0.4 + 1e-7) - np.sin(0.4))) < 1e-15


def test_an_angle_moves_the_short_way_across_its_cut():
    y, x, dy = ca.SX.sym("y"), ca.SX.sym("x"), ca.SX.sym("dy")
    f = ca.Function("f", [y, x], [ca.atan2(y, x)])
    (moved,) = increment(f, [y, x], [dy, None])
    g = ca.Function("g", [y, x, dy], [moved])
    # from just above the negative x axis to just below, on past pi: 2e-8,
    # not 2 pi less
    assert abs(float(g(1e-8, -1.0, -2e-8)) - 2e-8) < 1e-20


def test_an_operation_without_a_rule_is_refused():
    x, d = ca.SX.sym("x"), ca.SX.sym("d")
    f = ca.Function("f", [x], [ca.exp(x)])
    with pytest.raises(UnsupportedIncrement, match="no increment rule"):
        increment(f, [x], [d])
