"""The model functions the solver needs, with their analytic Jacobians.

Each entry is a CasADi SX function whose first input is the parameter vector
``p``.  Inputs are dense vectors; outputs keep their sparsity, which the IR
records so that generated code computes only structural non-zeros.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import kane
from .increments import increment
from .kane import Derivation


@dataclass(frozen=True)
class ModelFunction:
    """A CasADi function together with the doc line of its generated twin."""

    function: ca.Function
    doc: str


def _time_derivative(expr: ca.SX, chain: list[tuple[ca.SX, ca.SX]]) -> ca.SX:
    """d/dt of ``expr`` where each ``(x, x')`` pair of ``chain`` is a state and its rate."""
    total = ca.SX.zeros(expr.shape)
    for x, rate in chain:
        total += ca.jtimes(expr, x, rate)
    return total


def motor_rows(d: Derivation) -> list[int]:
    """The arm-DOF index (row of the arm residual) of each motor, in motor order."""
    dofs = d.spec.dofs
    return [i for i, dof in enumerate(dofs) if dof.kind == "actuated"]


def build(d: Derivation) -> list[ModelFunction]:
    """All functions emitted for one robot, in their emission order."""
    fn = _maker(d)
    return _newton_functions(d, fn) + _model_functions(d, fn) + _output_functions(d, fn)


STATE_NAMES = ["q_a", "q_m", "v_a", "v_m"]


def _maker(d: Derivation):
    """``fn(name, inputs, input_names, outputs, output_names, doc)``: a CasADi
    function of the parameters and ``inputs``, with common subexpressions shared."""
    p = d.p.vector
    opts = {"cse": True}

    def fn(name, inputs, input_names, outputs, output_names, doc):
        f = ca.Function(name, [p, *inputs], outputs, ["p", *input_names], output_names, opts)
        return ModelFunction(f, doc)

    return fn


def _newton_functions(d: Derivation, fn) -> list[ModelFunction]:
    """``newton_residual`` and ``newton_system``: what a feedforward step evaluates."""
    state, state_names = [d.q_a, d.q_m, d.v_a, d.v_m], STATE_NAMES
    # The Newton system of a feedforward step: velocities and accelerations are
    # affine in the positions with slopes c_v and c_a. The iteration matrix is
    # c_a M_a + c_v D + K - dg/dq_a, with D and K the derivatives of the
    # spring-damper forces: the exact dr/dq_a + c_v dr/dv_a + c_a M_a at rest
    # (v_a = a_a = 0, so the static solve is a full Newton iteration), less the
    # motion-dependent terms d(M_a a_a - c)/dq_a and dc/dv_a, which are O(h |v_a|)
    # and O(h^2 |a_a|) relative to c_a M_a (1e-3 at 0.5 ms for arm speeds of
    # 2 rad/s). A simplified Newton iteration converges with it all the same, at a
    # fraction of the cost (the exact dr/dq_a of an 18-DOF chain is 70k
    # operations). Each actuated row's slope in its motor position is
    # dr/dq_m + c_v dr/dv_m. cos q_a and sin q_a are inputs of their own: the
    # solver computes them once per step and updates them as the iteration moves
    # q_a (d sin/dq = cos, d cos/dq = -sin below).
    c_v, c_a, z = ca.SX.sym("c_v"), ca.SX.sym("c_a"), ca.SX.sym("z", d.output.numel())
    n = d.q_a.numel()
    cos_q, sin_q = ca.SX.sym("cos_q", n), ca.SX.sym("sin_q", n)
    trig = (cos_q, sin_q)
    residual_t = kane.newton_euler(d.spec, d.p, d.q_a, d.v_a, d.a_a, trig) - d.tau_a
    output_t = kane.tool_output(d.spec, d.p, d.q_a, trig)

    def d_dq(expr):
        """Total derivative in q_a, through q_a itself and its cosine and sine."""
        return (ca.jacobian(expr, d.q_a) + ca.mtimes(ca.jacobian(expr, sin_q), ca.diag(cos_q))
                - ca.mtimes(ca.jacobian(expr, cos_q), ca.diag(sin_q)))

    spring_stiffness = -ca.jacobian(d.tau_a, d.q_a)
    spring_damping = -ca.jacobian(d.tau_a, d.v_a)
    at_rest = ca.SX.zeros(n)
    minus_gravity_t = kane.newton_euler(d.spec, d.p, d.q_a, at_rest, at_rest, trig)
    newton_matrix = (c_a * ca.jacobian(residual_t, d.a_a) + c_v * spring_damping + spring_stiffness
                     + d_dq(minus_gravity_t))
    motor_slopes = ca.vertcat(*(
        ca.jacobian(residual_t[k], d.q_m[j]) + c_v * ca.jacobian(residual_t[k], d.v_m[j])
        for j, k in enumerate(motor_rows(d))
    )) if d.q_m.numel() else ca.SX.zeros(0, 1)
    output_error = output_t - z
    # The output constraint between samples, to the rounding of the step rather
    # than of Gamma: the torque holds the positions' fourth difference.
    d_q, d_cos, d_sin = ca.SX.sym("d_q", n), ca.SX.sym("d_cos", n), ca.SX.sym("d_sin", n)
    gamma = ca.Function("gamma", [d.p.vector, d.q_a, cos_q, sin_q], [output_t], {"cse": True})
    output_increment = increment(gamma, [d.p.vector, d.q_a, cos_q, sin_q], [None, d_q, d_cos, d_sin])[0]
    newton_inputs = state + [d.a_a, c_v, c_a, z, cos_q, sin_q]
    newton_names = state_names + ["a_a", "c_v", "c_a", "z", "cos_q", "sin_q"]
    return [
        fn("newton_residual", newton_inputs, newton_names, [residual_t, output_error],
           ["r", "output_error"],
           "Residuals of a feedforward step: the arm residual and `Gamma(q_a) - z`, with "
           "`cos q_a`, `sin q_a` as inputs."),
        fn("newton_system", newton_inputs, newton_names,
           [residual_t, output_error, newton_matrix, d_dq(output_t), motor_slopes],
           ["r", "output_error", "newton_matrix", "dz_dq_a", "motor_slopes"],
           "Residuals and derivatives of a feedforward step: the iteration matrix "
           "`c_a M_a + c_v D + K - dg/dq_a` (`D`, `K`: spring-damper derivatives; the exact "
           "`dr/dq_a + c_v dr/dv_a + c_a M_a` at rest, less its motion-dependent terms), "
           "`dGamma/dq_a`, and each actuated row's slope `dr_k/dq_m,j + c_v dr_k/dv_m,j` in "
           "its motor position."),
        fn("output_increment", [d.q_a, cos_q, sin_q, d_q, d_cos, d_sin],
           ["q_a", "cos_q", "sin_q", "d_q", "d_cos", "d_sin"], [output_increment], ["d_z"],
           "`Gamma(q_a + d_q) - Gamma(q_a)` to the rounding of the step, not of `Gamma`, "
           "with `cos q_a`, `sin q_a` and their increments `d_cos`, `d_sin` as inputs."),
    ]


def _model_functions(d: Derivation, fn) -> list[ModelFunction]:
    """The terms of the equations of motion, the motor torque and the plant's terms."""
    state, state_names = [d.q_a, d.q_m, d.v_a, d.v_m], STATE_NAMES
    residual = d.arm_residual
    rhs_a = d.coriolis + d.gravity + d.tau_a
    # The elastic rows (those of the DOFs no motor drives) of the residual and
    # of its exact slopes: the preview's linearisation along its look-ahead.
    # The actuated rows are structural zeros, left uncomputed (on industrial6
    # the look-ahead's model took 49.6 against 55.4 us a step so; the same
    # rows in the Newton functions' form, cos and sin as inputs, 59.9).
    motors = set(motor_rows(d))
    elastic = ca.vertcat(*(ca.SX(1, 1) if k in motors else residual[k] for k in range(residual.numel())))
    # One Jacobian in (a_a, v_a, q_a), split: its rows are fewer than its
    # columns, and CasADi takes it in reverse, one sweep a row for all three
    # slopes. On industrial6: 19417 instructions, as many as six explicit
    # reverse sweeps (jtimes), against 36161 for the three Jacobians apart;
    # 12697 emitted assignments against 21249, and the preview step's median
    # 29.4-29.8 against 35.5-36.7 us (make bench-preview, alternating).
    n = d.q_a.numel()
    slopes = ca.jacobian(elastic, ca.vertcat(d.a_a, d.v_a, d.q_a))
    return [
        fn("mass_matrix", [d.q_a], ["q_a"], [d.mass_matrix], ["m_a"],
           "Arm inertia matrix `M_a(q_a)`."),
        fn("coriolis", [d.q_a, d.v_a], ["q_a", "v_a"], [d.coriolis], ["c"],
           "Coriolis and centrifugal forces `c(q_a, v_a)`."),
        fn("gravity", [d.q_a], ["q_a"], [d.gravity], ["g"],
           "Gravity forces `g(q_a)`."),
        fn("spring_forces", state, state_names, [d.tau_a, d.tau_m], ["tau_a", "tau_m"],
           "Spring-damper forces on the arm, `tau_a`, and on the motors, `tau_m`."),
        fn("arm_residual", state + [d.a_a], state_names + ["a_a"], [residual], ["r"],
           "Arm residual `r = M_a(q_a) a_a - c - g - tau_a` (zero on a solution)."),
        fn("arm_residual_jacobians", state + [d.a_a], state_names + ["a_a"],
           [ca.jacobian(residual, x) for x in state],
           ["dr_dq_a", "dr_dq_m", "dr_dv_a", "dr_dv_m"],
           "Jacobians of the arm residual with respect to `q_a, q_m, v_a, v_m` "
           "(the one with respect to `a_a` is `M_a`)."),
        fn("elastic_slopes", state + [d.a_a], state_names + ["a_a"],
           [elastic, slopes[:, :n], slopes[:, n:2 * n], slopes[:, 2 * n:]],
           ["r", "m_a", "dr_dv_a", "dr_dq_a"],
           "The elastic rows (of the DOFs no motor drives; the actuated rows zero) of the "
           "arm residual and of its exact slopes `M_a`, `dr/dv_a`, `dr/dq_a`."),
        fn("motor_torque", state + [d.a_m], state_names + ["a_m"], [d.motor_torque], ["u"],
           "Motor torque `u = M_m a_m - tau_m` that realises motor accelerations `a_m`."),
        fn("dynamics_terms", state, state_names, [d.mass_matrix, rhs_a, d.tau_m, d.motor_inertia],
           ["m_a", "rhs_a", "tau_m", "m_m"],
           "Forward-dynamics terms: `M_a`, `c + g + tau_a`, `tau_m` and the diagonal of `M_m`."),
    ]


def _output_functions(d: Derivation, fn) -> list[ModelFunction]:
    """The tool's pose, outputs, their Jacobian and time derivatives, and the body frames."""
    n_bodies = len(d.com_positions)
    # Kinematic output derivatives: Z^[k] as functions of q_a and its derivatives.
    jerk, snap = ca.SX.sym("j_a", d.q_a.numel()), ca.SX.sym("s_a", d.q_a.numel())
    chain = [(d.q_a, d.v_a), (d.v_a, d.a_a), (d.a_a, jerk), (jerk, snap)]
    z_derivatives = [d.output]
    for _ in range(4):
        z_derivatives.append(_time_derivative(z_derivatives[-1], chain))

    return [
        fn("tool_pose", [d.q_a], ["q_a"], [d.tool_position, d.tool_rotation],
           ["position", "rotation"],
           "Tool point position and tool frame rotation, base coordinates."),
        fn("output", [d.q_a], ["q_a"], [d.output], ["z"], "Tool output `Z = Gamma(q_a)`."),
        fn("output_jacobian", [d.q_a], ["q_a"], [ca.jacobian(d.output, d.q_a)], ["dz_dq_a"],
           "Output Jacobian `dGamma/dq_a`."),
        fn("output_derivatives", [d.q_a, d.v_a, d.a_a, jerk, snap],
           ["q_a", "v_a", "a_a", "j_a", "s_a"], z_derivatives[1:],
           ["z_d1", "z_d2", "z_d3", "z_d4"],
           "Time derivatives `Z', Z'', Z''', Z''''` of the output along a motion with "
           "arm velocity `v_a`, acceleration `a_a`, jerk `j_a` and snap `s_a`."),
        fn("body_frames", [d.q_a], ["q_a"],
           [ca.horzcat(*d.com_positions), ca.horzcat(*d.body_rotations)],
           ["com_positions", "rotations"],
           f"Centre of mass (columns, one per body) and frame rotation (3x3 blocks side by "
           f"side) of all {n_bodies} bodies."),
    ]
