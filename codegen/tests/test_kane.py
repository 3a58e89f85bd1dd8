"""Kane's equations on cases small enough to solve by hand."""

import casadi as ca
import numpy as np
import pytest

from conftest import REPO
from flexdae_codegen import functions, kane, spec


def robot(text: str) -> spec.RobotSpec:
    return spec.loads(text)


PENDULUM = """
name: pendulum
gravity: [0.0, 0.0, -9.81]
bodies:
  - name: link
    mass: 2.0
    com: [0.3, 0.0, 0.0]
    inertia: {xx: 0.1, yy: 0.2, zz: 0.2}
    length: [0.5, 0.0, 0.0]
    joint:
      - {axis: ry, kind: actuated, stiffness: 1000.0, damping: 3.0, motor: {inertia: 0.7}}
tool: {body: link, outputs: [x]}
"""

SLIDER = """
name: slider
gravity: [0.0, 0.0, 0.0]
bodies:
  - name: cart
    mass: 4.0
    com: [0.0, 0.0, 0.0]
    inertia: {}
    length: [0.0, 0.0, 0.0]
    joint:
      - {axis: tx, kind: actuated, stiffness: {k1: 10.0, k3: 100.0}, damping: 1.0, motor: {inertia: 2.0}}
  - name: mast
    mass: 1.0
    com: [0.0, 0.0, 1.0]
    inertia: {xx: 0.5, yy: 0.5, zz: 0.1}
    length: [0.0, 0.0, 1.0]
    joint:
      - {axis: ry, kind: elastic, stiffness: 50.0, damping: 0.5}
tool: {body: mast, outputs: [x]}
"""


def evaluate(text, name, *args):
    r = robot(text)
    fs = {mf.function.name(): mf.function for mf in functions.build(kane.derive(r))}
    p = np.array([v for _, v in r.parameters()])
    out = fs[name](p, *args)
    return [o.full() for o in out] if fs[name].n_out() > 1 else out.full()


def test_pendulum_by_hand():
    q = 0.4
    m_a = evaluate(PENDULUM, "mass_matrix", [q])
    assert m_a[0, 0] == pytest.approx(0.2 + 2.0 * 0.3**2, rel=1e-14)
    # positive ry turns +x toward -z: the centre of mass height is -0.3 sin q
    g = evaluate(PENDULUM, "gravity", [q])
    assert g[0, 0] == pytest.approx(2.0 * 9.81 * 0.3 * np.cos(q), rel=1e-14)
    tau_a, tau_m = evaluate(PENDULUM, "spring_forces", [q], [0.1], [2.0], [1.5])
    torque = 1000.0 * (q - 0.1) + 3.0 * (2.0 - 1.5)
    assert tau_a[0, 0] == pytest.approx(-torque) and tau_m[0, 0] == pytest.approx(torque)
    u = evaluate(PENDULUM, "motor_torque", [q], [0.1], [2.0], [1.5], [4.0])
    assert u[0, 0] == pytest.approx(0.7 * 4.0 - torque)
    z = evaluate(PENDULUM, "output", [q])
    assert z[0, 0] == pytest.approx(0.5 * np.cos(q))


def test_cart_with_elastic_mast_by_hand():
    # cart position x, mast angle th (about y): mast COM at (x + sin th, 0, cos th)
    x, th, vx, vth = 0.2, 0.3, 0.7, -1.1
    m_a = evaluate(SLIDER, "mass_matrix", [x, th])
    expected = np.array([[5.0, np.cos(th)], [np.cos(th), 1.0 + 0.5]])
    np.testing.assert_allclose(m_a, expected, rtol=1e-14)
    c = evaluate(SLIDER, "coriolis", [x, th], [vx, vth])
    np.testing.assert_allclose(c[:, 0], [np.sin(th) * vth**2, 0.0], atol=1e-14)
    tau_a, _ = evaluate(SLIDER, "spring_forces", [x, th], [0.0], [vx, vth], [0.0])
    np.testing.assert_allclose(tau_a[:, 0], [-(10.0 * x + 100.0 * x**3 + vx), -(50.0 * th + 0.5 * vth)])


def test_orientation_outputs_follow_roll_pitch_yaw():
    r = ca.mtimes([kane.rotation("z", 0.3), kane.rotation("y", -0.2), kane.rotation("x", 0.1)])
    angles = [float(ca.evalf(a)) for a in kane.roll_pitch_yaw(r)]
    np.testing.assert_allclose(angles, [0.1, -0.2, 0.3], rtol=1e-14)


def test_soft_then_stiff_gearbox_law():
    robot = spec.load(REPO / "robot-specs" / "planar5dof_sw.yaml")
    p = kane.Parameters(robot)
    d = ca.SX.sym("d")
    torque = kane.spring_torque(p, "rb1.joint.ry", "soft_stiff", d)
    f = ca.Function("f", [p.vector, d], [torque, ca.jacobian(torque, d)])
    values = ca.DM([v for _, v in robot.parameters()])
    low, high, w = 4.0e4, 1.2e5, 0.005
    for deflection, slope in [(0.0, low), (20 * w, high), (-20 * w, high)]:
        tau, k = (float(x) for x in f(values, deflection))
        assert abs(k - slope) < 1e-9 * high
    # odd, and past the transition the high slope offset by (high - low) w, to
    # within (high - low) w (1 - tanh(d / w)), about 2 (high - low) w exp(-2 d / w)
    d_far = 10 * w
    tau_plus, _ = f(values, d_far)
    tau_minus, _ = f(values, -d_far)
    assert float(tau_plus) == -float(tau_minus)
    gap = abs(float(tau_plus) - (high * d_far - (high - low) * w))
    expected_gap = 2 * (high - low) * w * np.exp(-2 * d_far / w)
    assert 0.9 * expected_gap < gap < 1.1 * expected_gap


# The pendulum of PENDULUM with its yy and zz moments 0.25 and 0.2, built
# twice: swinging about y directly, and about the z axis of a joint frame
# turned by -90 degrees of roll (which carries z onto y, and swaps the body
# frame's y and z).
PENDULUM_ABOUT_Y = PENDULUM.replace("yy: 0.2, zz: 0.2", "yy: 0.25, zz: 0.2")
PENDULUM_TURNED = (
    PENDULUM.replace("yy: 0.2, zz: 0.2", "yy: 0.2, zz: 0.25")
    .replace("axis: ry", "axis: rz")
    .replace("    length:", "    orientation: [-1.5707963267948966, 0.0, 0.0]\n    length:")
)


def test_a_turned_joint_frame_equals_the_untwisted_joint():
    state = ([0.4], [0.1], [2.0], [1.5])
    for name, args in [("mass_matrix", state[:1]), ("gravity", state[:1]), ("output", state[:1]),
                       ("coriolis", state[:1] + state[2:3]), ("spring_forces", state)]:
        plain, turned = evaluate(PENDULUM_ABOUT_Y, name, *args), evaluate(PENDULUM_TURNED, name, *args)
        np.testing.assert_allclose(turned, plain, rtol=1e-14, atol=1e-15, err_msg=name)
    assert evaluate(PENDULUM_TURNED, "mass_matrix", [0.0])[0, 0] == pytest.approx(0.25 + 2.0 * 0.3**2, rel=1e-14)


TURNED_CHAIN = """
name: turned_chain
gravity: [0.3, -1.2, -9.81]
bodies:
  - name: a
    mass: 3.0
    com: [0.1, 0.2, 0.3]
    inertia: {xx: 0.3, yy: 0.2, zz: 0.25, xy: 0.01, xz: -0.02, yz: 0.03}
    orientation: [0.3, -0.7, 1.1]
    length: [0.4, -0.1, 0.2]
    joint:
      - {axis: rz, kind: actuated, stiffness: 1000.0, damping: 3.0, motor: {inertia: 0.7}}
      - {axis: rx, kind: elastic, stiffness: 5000.0, damping: 1.0}
  - name: b
    mass: 2.0
    com: [0.2, -0.1, 0.05]
    inertia: {xx: 0.1, yy: 0.15, zz: 0.12}
    orientation: [-1.2, 0.4, 2.5]
    length: [0.3, 0.1, -0.2]
    joint:
      - {axis: ty, kind: actuated, stiffness: 2000.0, damping: 2.0, motor: {inertia: 0.4}}
      - {axis: ry, kind: elastic, stiffness: 3000.0, damping: 1.0}
tool: {body: b, outputs: [x, rz]}
"""


def test_turned_frames_agree_between_kane_and_newton_euler():
    """Kane's projections turn the angular velocity into each joint frame,
    Newton-Euler works in base coordinates: the two must agree on any turn."""
    r = robot(TURNED_CHAIN)
    d = kane.derive(r)
    p = ca.DM([v for _, v in r.parameters()])
    kane_residual = ca.mtimes(d.mass_matrix, d.a_a) - d.coriolis - d.gravity
    rnea = kane.newton_euler(r, d.p, d.q_a, d.v_a, d.a_a)
    f = ca.Function("f", [d.p.vector, d.q_a, d.v_a, d.a_a], [kane_residual, rnea])
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, v, a = (rng.uniform(-1, 1, 4) for _ in range(3))
        by_kane, by_rnea = (np.array(x).ravel() for x in f(p, q, v, a))
        np.testing.assert_allclose(by_kane, by_rnea, rtol=1e-12, atol=1e-12)


def test_a_fixed_orientation_is_part_of_the_structure():
    r = robot(TURNED_CHAIN)
    assert "orientation 3fd3333333333333 bfe6666666666666 3ff199999999999a" in r.structure()
    assert "orientation" not in robot(PENDULUM).structure()
