"""The Python package end to end, the way a notebook uses it."""

from pathlib import Path

import numpy as np
import pytest

import flexdae

SPECS = Path(__file__).resolve().parents[2] / "robot-specs"
H = 0.0005


def rest_output(robot, guess):
    """The tool's output with the arm at ``guess``."""
    return robot.eval(np.array(guess), np.zeros(len(robot.motors)), np.zeros(len(guess)), np.zeros(len(robot.motors)), np.zeros(len(guess)))["z"]


def circle_offsets(outputs, radius=0.01, seconds=0.3):
    """A smooth quarter circle from the origin, then rest: the offsets of each sample."""
    t = np.arange(0.0, seconds + 0.1, H)
    s = np.clip(t / seconds, 0.0, 1.0)
    angle = 0.5 * np.pi * s**5 * (126 - 420 * s + 540 * s**2 - 315 * s**3 + 70 * s**4)  # C4 smoothstep
    z = np.zeros((len(t), outputs))
    z[:, 0] = radius * (np.cos(angle) - 1.0)
    z[:, 1] = radius * np.sin(angle)
    return z


def circle(robot, guess, radius=0.01, seconds=0.3):
    """A smooth quarter circle of the tool from its rest point, then rest: z of each sample."""
    z0 = rest_output(robot, guess)
    return z0 + circle_offsets(len(z0), radius, seconds)


def test_eval_is_consistent_with_its_own_terms_and_finite_differences():
    robot = flexdae.Robot(str(SPECS / "planar5dof.yaml"))
    q_a, q_m = np.array([0.1, 0.3, -0.2]), np.array([0.1, 0.3])
    v_a, v_m, a_a = np.array([0.5, -0.2, 0.1]), np.array([0.4, 0.0]), np.array([1.0, 2.0, 3.0])
    terms = robot.eval(q_a, q_m, v_a, v_m, a_a)
    np.testing.assert_allclose(terms["arm_residual"], terms["mass_matrix"] @ a_a - terms["rhs_a"], rtol=1e-12, atol=1e-9)
    step = 1e-6
    for k in range(3):
        dq = np.zeros(3)
        dq[k] = step
        ahead = robot.eval(q_a + dq, q_m, v_a, v_m, a_a)["z"]
        behind = robot.eval(q_a - dq, q_m, v_a, v_m, a_a)["z"]
        np.testing.assert_allclose((ahead - behind) / (2 * step), terms["dz_dq_a"][:, k], atol=1e-8)


def test_the_feedforward_drives_the_simulated_robot_along_the_path():
    robot = flexdae.Robot(str(SPECS / "planar5dof.yaml"))
    z = circle(robot, [0.0, 0.3, 0.0])
    solution = robot.ffw(z, H, order=1, guess=[0.0, 0.3, 0.0])
    assert solution["u"].shape == (len(z), 2) and solution["q_a"].shape == (len(z), 3)
    run = robot.simulate(solution["u"][:-1], H, z[0], guess=[0.0, 0.3, 0.0])
    error = np.abs(run["z"] - z).max()
    # BDF 1 with the sample hold, open loop: O(h) off the path (0.09 mm), far below the 10 mm radius
    assert error < 2e-4, f"{error:.3e} m off the path"


def test_a_glitch_in_the_reference_is_refused_unless_allowed():
    robot = flexdae.Robot(str(SPECS / "planar5dof.yaml"))
    z = circle(robot, [0.0, 0.3, 0.0])
    z[200, 0] += 1e-3
    with pytest.raises(flexdae.FlexdaeError, match="allow_rough=True") as refused:
        robot.ffw(z, H, order=1, guess=[0.0, 0.3, 0.0])
    assert "row 200 (t = 0.100000 s): z1 has a fourth difference" in str(refused.value)
    solution = robot.ffw(z, H, order=1, guess=[0.0, 0.3, 0.0], allow_rough=True)
    assert solution["u"].shape == (len(z), 2) and np.isfinite(solution["u"]).all()


def test_a_non_minimum_phase_robot_needs_and_gets_the_noncausal_feedforward():
    robot = flexdae.Robot(str(SPECS / "spatial3r.yaml"))
    guess = [0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 0.3, 0.0]
    z = circle(robot, guess, radius=0.005, seconds=0.2)
    with pytest.raises(flexdae.FlexdaeError, match="not minimum phase at the start"):
        robot.ffw(z, H, order=4, guess=guess)
    solution = robot.ffw(z, H, guess=guess, noncausal=True)
    pre = int(round(-solution["t"][0] / H))
    assert pre > 0, "the torque starts before the path: pre-actuation"
    # the simulated robot, driven open loop by that torque from rest, follows the path held before and after it
    run = robot.simulate(solution["u"][:-1], H, z[0], guess=guess)
    held = z[np.clip(np.arange(len(solution["t"])) - pre, 0, len(z) - 1)]
    error = np.abs(run["z"] - held).max()
    assert error < 1e-4, f"{error:.3e} m off the 5 mm path"


def test_the_preview_solver_drives_a_non_minimum_phase_robot_along_the_path_from_python():
    robot = flexdae.Robot(str(SPECS / "spatial3r.yaml"))
    guess = [0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 0.3, 0.0]
    z = circle(robot, guess, radius=0.005, seconds=0.2)
    solution = robot.ffw(z, H, guess=guess, preview=True)
    p = int(round(-solution["t"][0] / H))
    assert p > 0 and len(solution["t"]) == len(z) + 2 * p
    run = robot.simulate(solution["u"][:-1], H, z[0], guess=guess)
    held = z[np.clip(np.arange(len(solution["t"])) - p, 0, len(z) - 1)]
    error = np.abs(run["z"] - held).max()
    assert error < 1e-4, f"{error:.3e} m off the 5 mm path"
    # the preview's own check: the static deflection under the elastic forces it
    # leaves unbalanced, far below the open loop's own error (measured 4.1e-7
    # against 1.9e-5 m; 2.1e-5 against 4.0e-5 m with the start's linearisation)
    deflection = np.abs(solution["unbalanced_deflection"]).max()
    assert solution["unbalanced_deflection"].shape == solution["u"].shape
    assert 0 < deflection < 0.1 * error, f"{error:.3e} m off the path, {deflection:.3e} m estimated"
    # against the offline stable inversion at the same times: 1.8e-4 of its peak
    # torque measured (6.9e-2 with the start's linearisation; its pre-actuation
    # starts 268 samples ahead, the preview's 107)
    offline = robot.ffw(z, H, guess=guess, noncausal=True)
    k_preview, k_offline = (np.round(s["t"] / H).astype(int) for s in (solution, offline))
    common = np.intersect1d(k_preview, k_offline)
    u_preview, u_offline = (s["u"][np.searchsorted(k, common)] for s, k in ((solution, k_preview), (offline, k_offline)))
    assert np.abs(u_preview - u_offline).max() < 1e-3 * np.abs(u_offline).max()
    with pytest.raises(flexdae.FlexdaeError, match="ask for one"):
        robot.ffw(z, H, guess=guess, preview=True, noncausal=True)


def test_a_reference_given_as_offsets_from_an_origin_solves_the_same_motion():
    robot = flexdae.Robot(str(SPECS / "spatial3r.yaml"))
    guess = [0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 0.3, 0.0]
    origin = rest_output(robot, guess)
    offsets = circle_offsets(len(origin), radius=0.005, seconds=0.2)
    absolute = robot.ffw(origin + offsets, H, guess=guess, noncausal=True)
    relative = robot.ffw(offsets, H, guess=guess, noncausal=True, reference_origin=origin)
    assert absolute["q_a"].shape == relative["q_a"].shape
    assert np.abs(absolute["q_a"] - relative["q_a"]).max() < 1e-12
    # the torques differ by the absolute positions' rounding, fourfold differenced
    assert np.abs(absolute["u"] - relative["u"]).max() < 1e-3 * np.abs(absolute["u"]).max()
    with pytest.raises(flexdae.FlexdaeError, match="reference_origin: 2 values for the 3 outputs"):
        robot.ffw(offsets, H, guess=guess, noncausal=True, reference_origin=origin[:2])


def test_the_tool_mass_is_identified_from_motor_data():
    nominal = flexdae.Robot(str(SPECS / "planar5dof.yaml"))
    plant = flexdae.Robot(str(SPECS / "planar5dof.yaml"), parameters={"rb3.mass": nominal.parameters["rb3.mass"] + 10.0})
    guess = [0.0, 0.3, 0.0]
    z = circle(nominal, guess, radius=0.05, seconds=0.3)
    u = nominal.ffw(z, H, order=1, guess=guess)["u"][:-1]
    run = plant.simulate(u, H, z[0], guess=guess)
    result = nominal.identify(u, run["q_m"][:-1], H, ["rb3.mass"])
    assert abs(result["parameters"]["rb3.mass"] - plant.parameters["rb3.mass"]) < 0.01, result


def test_analyze_gives_the_papers_modes_and_verdict():
    report = flexdae.Robot(str(SPECS / "planar5dof.yaml")).analyze([0.0, 0.3])
    first = next(m for m in report["modes_motors_free"] if m["damping"] is not None)
    assert abs(first["frequency_hz"] - 5.17) < 0.01
    assert report["minimum_phase"] is True and report["decoupling_rank"] == 2


def test_bad_input_raises_with_the_command_lines_message():
    with pytest.raises(flexdae.FlexdaeError, match="no-such.yaml"):
        flexdae.Robot(str(SPECS / "no-such.yaml"))
    robot = flexdae.Robot(str(SPECS / "planar5dof.yaml"))
    with pytest.raises(flexdae.FlexdaeError, match="z: 3 columns, the robot has 2"):
        robot.ffw(np.zeros((10, 3)), H)
    with pytest.raises(flexdae.FlexdaeError, match="do not excite rb3.inertia.xx"):
        u, q_m = np.zeros((20, 2)), np.tile([0.0, 0.3], (20, 1))
        robot.identify(u, q_m, H, ["rb3.inertia.xx"])
