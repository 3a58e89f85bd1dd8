"""Kane's method for the general serial-link elastic robot (paper Section III).

Every parameter value stays symbolic: the functions built here take the runtime
parameter vector ``p`` (in :meth:`RobotSpec.parameters` order) as their first
input.

Kinematics (the README's robot spec conventions): body ``i`` has the frame
``T_i = T_{i-1} Trans(l_{i-1}) Rot(o_i) D_1(q_1) D_2(q_2) ...`` with ``Rot(o_i)``
its fixed orientation (a constant, identity unless the spec gives one) and its
DOFs applied in spec order, each a rotation about or translation along the
current frame's axis.

With generalized speeds ``v = q'`` the partial velocities of body ``i`` are the
Jacobians ``Jv_i = d p_i / d q`` (centre of mass, base frame) and
``Jw_i = d w_i / d v`` (angular velocity, body frame).  Kane's equations
``F_r + F*_r = 0`` then read ``M_a v' = c + g + tau_a`` with

    M_a = sum_i  m_i Jv_i^T Jv_i + Jw_i^T J_i Jw_i
    c   = -sum_i m_i Jv_i^T (dJv_i/dt v) + Jw_i^T (J_i dJw_i/dt v + w_i x J_i w_i)
    g   =  sum_i m_i Jv_i^T g_vec

The arm residual ``r = M_a a - c - g - tau_a`` is built by a second,
independent route, the recursive Newton-Euler algorithm (:func:`newton_euler`):
O(N) operations where Kane's projections cost O(N^2) and forming ``M_a a``
O(N^3). The tests check that both routes agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .spec import INERTIA_KEYS, XYZ, RobotSpec

AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


def rotation(axis: str, angle: ca.SX, trig: tuple[ca.SX, ca.SX] | None = None) -> ca.SX:
    """Right-handed rotation matrix about a coordinate axis ('x', 'y' or 'z');
    ``trig = (cos, sin)`` of the angle where they are given as inputs."""
    c, s = trig if trig is not None else (ca.cos(angle), ca.sin(angle))
    if axis == "x":
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if axis == "y":
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def fixed_rotation(orientation: tuple[float, float, float]) -> ca.DM | None:
    """The constant turn ``Rz(yaw) Ry(pitch) Rx(roll)`` of a body's joint
    frame, or None for none. Entries within 1e-15 of 0 or +-1 are taken as
    exact, so that quarter turns leave no products by 6e-17 in the code."""
    if all(a == 0.0 for a in orientation):
        return None
    roll, pitch, yaw = orientation
    turn = np.array(ca.DM(ca.mtimes([rotation("z", yaw), rotation("y", pitch), rotation("x", roll)])))
    turn[np.abs(turn) < 1e-15] = 0.0
    near_one = np.abs(np.abs(turn) - 1.0) < 1e-15
    turn[near_one] = np.sign(turn[near_one])
    return ca.DM(turn)


def turned(rot: ca.SX, body) -> ca.SX:
    """The frame ``rot`` turned by ``body``'s fixed orientation."""
    turn = fixed_rotation(body.orientation)
    return rot if turn is None else ca.mtimes(rot, turn)


def unit(axis: str) -> ca.SX:
    e = ca.SX.zeros(3, 1)
    e[AXIS_INDEX[axis]] = 1
    return e


def roll_pitch_yaw(r: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Angles with ``R = Rz(yaw) Ry(pitch) Rx(roll)``; singular at pitch = +-pi/2."""
    roll = ca.atan2(r[2, 1], r[2, 2])
    pitch = ca.atan2(-r[2, 0], ca.sqrt(r[2, 1] ** 2 + r[2, 2] ** 2))
    yaw = ca.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


class Parameters:
    """Named access to the symbolic parameter vector."""

    def __init__(self, spec: RobotSpec):
        self.names = [n for n, _ in spec.parameters()]
        self.vector = ca.SX.sym("p", len(self.names))
        self._index = {n: i for i, n in enumerate(self.names)}

    def __getitem__(self, name: str) -> ca.SX:
        return self.vector[self._index[name]]

    def vec3(self, prefix: str) -> ca.SX:
        return ca.vertcat(*(self[f"{prefix}.{a}"] for a in XYZ))


@dataclass
class Derivation:
    """Symbols and expressions of one robot's equations of motion."""

    spec: RobotSpec
    p: Parameters
    q_a: ca.SX
    q_m: ca.SX
    v_a: ca.SX
    v_m: ca.SX
    a_a: ca.SX
    a_m: ca.SX
    mass_matrix: ca.SX
    coriolis: ca.SX
    gravity: ca.SX
    tau_a: ca.SX
    tau_m: ca.SX
    motor_inertia: ca.SX  # diagonal of M_m
    tool_position: ca.SX
    tool_rotation: ca.SX
    output: ca.SX
    com_positions: list[ca.SX]
    body_rotations: list[ca.SX]

    @property
    def arm_residual(self) -> ca.SX:
        return newton_euler(self.spec, self.p, self.q_a, self.v_a, self.a_a) - self.tau_a

    @property
    def motor_torque(self) -> ca.SX:
        return self.motor_inertia * self.a_m - self.tau_m


def spring_torque(p: Parameters, prefix: str, law: str, deflection: ca.SX) -> ca.SX:
    if law == "linear":
        return p[f"{prefix}.stiffness"] * deflection
    if law == "soft_stiff":
        low, high = p[f"{prefix}.stiffness.low"], p[f"{prefix}.stiffness.high"]
        w = p[f"{prefix}.stiffness.transition"]
        return high * deflection - (high - low) * w * ca.tanh(deflection / w)
    return p[f"{prefix}.stiffness.k1"] * deflection + p[f"{prefix}.stiffness.k3"] * deflection**3


def derive(spec: RobotSpec) -> Derivation:
    """Kinematics and Kane's equations of motion of ``spec``."""
    p = Parameters(spec)
    n, m = len(spec.dofs), len(spec.motors)
    q_a, v_a, a_a = ca.SX.sym("q_a", n), ca.SX.sym("v_a", n), ca.SX.sym("a_a", n)
    q_m, v_m, a_m = ca.SX.sym("q_m", m), ca.SX.sym("v_m", m), ca.SX.sym("a_m", m)
    g_vec = p.vec3("gravity")

    origin = ca.SX.zeros(3, 1)  # of the current frame, base coordinates
    rot = ca.SX.eye(3)  # of the current frame relative to the base
    omega = ca.SX.zeros(3, 1)  # angular velocity, current frame coordinates
    mass_matrix = ca.SX.zeros(n, n)
    coriolis = ca.SX.zeros(n, 1)
    gravity = ca.SX.zeros(n, 1)
    tau_a = ca.SX.zeros(n, 1)
    tau_m = ca.SX.zeros(m, 1)
    motor_inertia = ca.SX.zeros(m, 1)
    com_positions, body_rotations = [], []
    k = 0  # arm DOF index
    j = 0  # motor index
    previous_length = ca.SX.zeros(3, 1)
    tool_position = tool_rotation = None
    for body in spec.bodies:
        origin = origin + ca.mtimes(rot, previous_length)
        turn = fixed_rotation(body.orientation)
        if turn is not None:
            rot = ca.mtimes(rot, turn)
            omega = ca.mtimes(turn.T, omega)
        for dof in body.joint:
            q, v = q_a[k], v_a[k]
            prefix = f"{body.name}.joint.{dof.axis}"
            axis = dof.axis[1]
            if dof.is_rotation:
                r = rotation(axis, q)
                rot = ca.mtimes(rot, r)
                omega = ca.mtimes(r.T, omega) + unit(axis) * v
            else:
                origin = origin + ca.mtimes(rot, unit(axis)) * q
            if dof.kind == "actuated":
                torque = _gearbox_torque(p, prefix, dof, q - q_m[j], v - v_m[j])
                tau_a[k] = -torque
                tau_m[j] = torque
                motor_inertia[j] = p[f"{prefix}.motor.inertia"]
                j += 1
            else:
                tau_a[k] = -_gearbox_torque(p, prefix, dof, q, v)
            k += 1
        com = origin + ca.mtimes(rot, p.vec3(f"{body.name}.com"))
        com_positions.append(com)
        body_rotations.append(rot)
        m_body, c_body, g_body = _body_terms(p, body.name, com, omega, q_a, v_a, g_vec)
        mass_matrix += m_body
        coriolis -= c_body
        gravity += g_body
        if body.name == spec.tool_body:
            tool_position = origin + ca.mtimes(rot, p.vec3("tool.offset"))
            tool_rotation = rot
        previous_length = p.vec3(f"{body.name}.length")

    output = outputs_of(spec, tool_position, tool_rotation)
    return Derivation(
        spec=spec,
        p=p,
        q_a=q_a,
        q_m=q_m,
        v_a=v_a,
        v_m=v_m,
        a_a=a_a,
        a_m=a_m,
        mass_matrix=mass_matrix,
        coriolis=coriolis,
        gravity=gravity,
        tau_a=tau_a,
        tau_m=tau_m,
        motor_inertia=motor_inertia,
        tool_position=tool_position,
        tool_rotation=tool_rotation,
        output=output,
        com_positions=com_positions,
        body_rotations=body_rotations,
    )


def _gearbox_torque(p: Parameters, prefix: str, dof, deflection: ca.SX, rate: ca.SX) -> ca.SX:
    """A DOF's spring-damper torque at its deflection and rate (for an
    actuated one, relative to its motor)."""
    damping = p[f"{prefix}.damping"]
    return spring_torque(p, prefix, dof.spring.law, deflection) + damping * rate


def _body_terms(p: Parameters, body: str, com: ca.SX, omega: ca.SX, q_a: ca.SX, v_a: ca.SX, g_vec: ca.SX):
    """One body's share of Kane's equations: of ``M_a``, of ``-c`` (the
    velocity-product terms, gyroscopic ones included) and of ``g``."""
    mass = p[f"{body}.mass"]
    inertia = _inertia_tensor(p, body)
    jv = ca.jacobian(com, q_a)
    com_velocity = ca.mtimes(jv, v_a)
    jw = ca.jacobian(omega, v_a)
    accel_bias = ca.jtimes(com_velocity, q_a, v_a)
    alpha_bias = ca.jtimes(omega, q_a, v_a)
    gyroscopic = ca.cross(omega, ca.mtimes(inertia, omega))
    mass_matrix = mass * ca.mtimes(jv.T, jv) + ca.mtimes([jw.T, inertia, jw])
    coriolis = mass * ca.mtimes(jv.T, accel_bias) + ca.mtimes(jw.T, ca.mtimes(inertia, alpha_bias) + gyroscopic)
    gravity = mass * ca.mtimes(jv.T, g_vec)
    return mass_matrix, coriolis, gravity


def _inertia_tensor(p: Parameters, body: str) -> ca.SX:
    e = {k: p[f"{body}.inertia.{k}"] for k in INERTIA_KEYS}
    return ca.vertcat(
        ca.horzcat(e["xx"], e["xy"], e["xz"]),
        ca.horzcat(e["xy"], e["yy"], e["yz"]),
        ca.horzcat(e["xz"], e["yz"], e["zz"]),
    )


Trig = tuple[ca.SX, ca.SX]  # (cos q_a, sin q_a) as symbols of their own


def newton_euler(spec: RobotSpec, p: Parameters, q_a: ca.SX, v_a: ca.SX, a_a: ca.SX, trig: Trig | None = None) -> ca.SX:
    """``M_a(q) a - c(q, v) - g(q)`` by the recursive Newton-Euler algorithm
    (with ``trig``, the rotations take ``cos q``, ``sin q`` from those inputs).

    Forward pass in base coordinates over the elementary DOFs: each frame's
    origin acceleration, angular velocity and acceleration (gravity enters as
    an upward acceleration of the base). Backward pass: the force and moment
    that the chain beyond each DOF needs, projected on the DOF's axis.
    """
    rot = ca.SX.eye(3)
    omega, alpha = ca.SX.zeros(3, 1), ca.SX.zeros(3, 1)
    origin = ca.SX.zeros(3, 1)
    accel = -p.vec3("gravity")  # of the frame origin
    joints = []  # per DOF: (is_rotation, axis in base coordinates, origin)
    loads = []  # per body: (index of its last DOF, force, moment about its centre, centre)
    previous_length = ca.SX.zeros(3, 1)
    k = 0
    for body in spec.bodies:
        arm = ca.mtimes(rot, previous_length)
        origin = origin + arm
        accel = accel + ca.cross(alpha, arm) + ca.cross(omega, ca.cross(omega, arm))
        rot = turned(rot, body)
        for dof in body.joint:
            axis = ca.mtimes(rot, unit(dof.axis[1]))
            q, v, a = q_a[k], v_a[k], a_a[k]
            joints.append((dof.is_rotation, axis, origin))
            if dof.is_rotation:
                alpha = alpha + axis * a + ca.cross(omega, axis * v)
                omega = omega + axis * v
                rot = ca.mtimes(rot, rotation(dof.axis[1], q, _trig(trig, k)))
            else:
                shift = axis * q
                accel = (accel + axis * a + 2 * ca.cross(omega, axis * v)
                         + ca.cross(alpha, shift) + ca.cross(omega, ca.cross(omega, shift)))
                origin = origin + shift
            k += 1
        offset = ca.mtimes(rot, p.vec3(f"{body.name}.com"))
        centre = origin + offset
        centre_accel = accel + ca.cross(alpha, offset) + ca.cross(omega, ca.cross(omega, offset))
        force = p[f"{body.name}.mass"] * centre_accel
        inertia = _inertia_tensor(p, body.name)
        omega_b, alpha_b = ca.mtimes(rot.T, omega), ca.mtimes(rot.T, alpha)
        moment = ca.mtimes(rot, ca.mtimes(inertia, alpha_b) + ca.cross(omega_b, ca.mtimes(inertia, omega_b)))
        loads.append((k - 1, force, moment, centre))
        previous_length = p.vec3(f"{body.name}.length")

    n = q_a.numel()
    tau = ca.SX.zeros(n, 1)
    # the wrench the chain beyond the current DOF needs: force, and moment about `point`
    force, moment, point = ca.SX.zeros(3, 1), ca.SX.zeros(3, 1), ca.SX.zeros(3, 1)
    pending = list(loads)  # by body; each body's last-DOF index does not decrease
    for j in range(n - 1, -1, -1):
        is_rotation, axis, joint_origin = joints[j]
        while pending and pending[-1][0] >= j:  # bodies that DOF j carries
            _, f_b, n_b, c_b = pending.pop()
            moment = moment + n_b + ca.cross(c_b - point, f_b)
            force = force + f_b
        moment = moment + ca.cross(point - joint_origin, force)
        point = joint_origin
        tau[j] = ca.dot(axis, moment) if is_rotation else ca.dot(axis, force)
    return tau


def _trig(trig: Trig | None, k: int) -> tuple[ca.SX, ca.SX] | None:
    return None if trig is None else (trig[0][k], trig[1][k])


def tool_output(spec: RobotSpec, p: Parameters, q_a: ca.SX, trig: Trig | None = None) -> ca.SX:
    """``Gamma(q_a)`` by forward kinematics (with ``trig`` as in :func:`newton_euler`)."""
    origin, rot = ca.SX.zeros(3, 1), ca.SX.eye(3)
    previous_length = ca.SX.zeros(3, 1)
    k = 0
    for body in spec.bodies:
        origin = origin + ca.mtimes(rot, previous_length)
        rot = turned(rot, body)
        for dof in body.joint:
            if dof.is_rotation:
                rot = ca.mtimes(rot, rotation(dof.axis[1], q_a[k], _trig(trig, k)))
            else:
                origin = origin + ca.mtimes(rot, unit(dof.axis[1])) * q_a[k]
            k += 1
        if body.name == spec.tool_body:
            return outputs_of(spec, origin + ca.mtimes(rot, p.vec3("tool.offset")), rot)
        previous_length = p.vec3(f"{body.name}.length")
    raise ValueError(f"no tool body {spec.tool_body}")


def outputs_of(spec: RobotSpec, position: ca.SX, rot: ca.SX) -> ca.SX:
    """The outputs ``x y z rx ry rz`` named by the spec, from the tool pose."""
    rpy = dict(zip(("rx", "ry", "rz"), roll_pitch_yaw(rot)))
    coordinates = {a: position[i] for i, a in enumerate(XYZ)}
    return ca.vertcat(*(coordinates[o] if o in coordinates else rpy[o] for o in spec.outputs))
