"""URDF import against Pinocchio reading the same URDF: the imported spec's
rigid-body dynamics (mass matrix, Coriolis and gravity terms, inverse
dynamics) and its tool frame, derived by flexdae's own Kane and Newton-Euler
code, must match Pinocchio's to 1e-9 at random states.

The robots: the UR5 and the Panda of example-robot-data (maintained robot
descriptions from PyPI) and tests/urdf/oddities.urdf, a small arm with every
case the importer handles (negative and oblique axes, a prismatic joint,
fixed joints with turns mid-chain, inertial frames with rpy, welded fixed and
locked branches). Elastic DOFs the overlay adds are held at zero deflection.
"""

import re
import sys
from pathlib import Path
from xml.etree import ElementTree

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import flexdae

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "codegen"))
from flexdae_codegen import kane, spec  # noqa: E402

ROBOTS = Path(pin.__file__).parents[4] / "share" / "example-robot-data" / "robots"
CASES = {
    "ur5": (ROBOTS / "ur_description/urdf/ur5_robot.urdf", REPO / "robot-specs/overlays/ur5.yaml"),
    "panda": (ROBOTS / "panda_description/urdf/panda.urdf", REPO / "tests/urdf/panda.overlay.yaml"),
    "oddities": (REPO / "tests/urdf/oddities.urdf", REPO / "tests/urdf/oddities.overlay.yaml"),
}
# each overlay's tool: link, point in its frame, and the outputs' frame turn
TOOLS = {
    "ur5": ("tool0", [0.0, 0.0, 0.1], pin.rpy.rpyToMatrix(np.pi, 0.0, 0.0)),
    "panda": ("panda_hand_tcp", [0.0, 0.0, 0.0], np.eye(3)),
    "oddities": ("flange", [0.0, 0.0, 0.05], np.eye(3)),
}
LOCKED = {"panda": {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}, "oddities": {"cable_reel": 0.7}}


def spec_functions(robot):
    d = kane.derive(robot)
    p = ca.DM([v for _, v in robot.parameters()])
    rnea = kane.newton_euler(robot, d.p, d.q_a, d.v_a, d.a_a)
    f = ca.Function("f", [d.p.vector, d.q_a, d.v_a, d.a_a],
                    [d.mass_matrix, d.coriolis + d.gravity, rnea, d.tool_position, d.tool_rotation])
    return lambda q, v, a: [np.array(x) for x in f(p, q, v, a)]


def reduced(model, locked):
    """``model`` with the joints ``locked`` (name: position) held."""
    if not locked:
        return model
    q_ref = pin.neutral(model)
    for joint, value in locked.items():
        q_ref[model.joints[model.getJointId(joint)].idx_q] = value
    return pin.buildReducedModel(model, [model.getJointId(j) for j in locked], q_ref)


def spec_name(link):
    """The importer's body name of a URDF link."""
    name = re.sub(r"[^A-Za-z0-9]", "_", link)
    return name if name[0].isalpha() else f"l_{name}"


def motion_dofs(model, robot):
    """For each Pinocchio joint, the index in q_a of its spec DOF (the first DOF of its child link's body)."""
    names = [d.name for d in robot.dofs]
    indices = []
    for j in range(1, model.njoints):
        child = next(f.name for f in model.frames if f.parentJoint == j and f.type == pin.FrameType.BODY)
        body = next(b for b in robot.bodies if b.name == spec_name(child))
        indices.append(names.index(body.joint[0].name))
    return indices


def pinocchio_q(model, angles):
    q = np.zeros(model.nq)
    for j, angle in zip(range(1, model.njoints), angles):
        joint = model.joints[j]
        q[joint.idx_q:joint.idx_q + joint.nq] = [np.cos(angle), np.sin(angle)] if joint.nq == 2 else [angle]
    return q


def close(ours, theirs, what):
    scale = max(1.0, float(np.abs(theirs).max()))
    assert np.abs(ours - theirs).max() <= 1e-9 * scale, f"{what}: off by {np.abs(ours - theirs).max():.3e}"


def compare_with_pinocchio(spec_file, model, tool, samples=5):
    """The spec's M_a, c + g, inverse dynamics and tool pose against
    Pinocchio's ``model`` at random states; ``tool`` is (link, point in its
    frame, the outputs' turn from its frame)."""
    robot = spec.load(spec_file)
    model.gravity.linear = np.array(robot.gravity)
    data = model.createData()
    rows = motion_dofs(model, robot)
    assert len(rows) == model.nv and len(robot.dofs) >= model.nv
    evaluate = spec_functions(robot)
    link, offset, turn = tool
    frame_id = model.getFrameId(link, pin.FrameType.BODY)
    rng = np.random.default_rng(3)
    for _ in range(samples):
        angles, speeds, accelerations = (rng.uniform(-1.5, 1.5, model.nv) for _ in range(3))
        q, v, a = np.zeros(len(robot.dofs)), np.zeros(len(robot.dofs)), np.zeros(len(robot.dofs))
        q[rows], v[rows], a[rows] = angles, speeds, accelerations
        m_a, c_g, rnea, position, rotation = evaluate(q, v, a)
        q_pin = pinocchio_q(model, angles)
        m_pin = pin.crba(model, data, q_pin)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        close(m_a[np.ix_(rows, rows)], m_pin, "mass matrix")
        close(-c_g.ravel()[rows], pin.nonLinearEffects(model, data, q_pin, speeds), "Coriolis and gravity")
        close(rnea.ravel()[rows], pin.rnea(model, data, q_pin, speeds, accelerations), "inverse dynamics")
        pin.framesForwardKinematics(model, data, q_pin)
        frame = data.oMf[frame_id]
        close(rotation, frame.rotation @ turn, "tool rotation")
        close(position.ravel(), frame.translation + frame.rotation @ np.array(offset), "tool point")


@pytest.mark.parametrize("name", list(CASES))
def test_imported_rigid_dynamics_match_pinocchio(name, tmp_path):
    urdf, overlay = CASES[name]
    out = tmp_path / f"{name}.yaml"
    flexdae.import_urdf(urdf, overlay, out)
    compare_with_pinocchio(out, reduced(pin.buildModelFromUrdf(str(urdf)), LOCKED.get(name, {})), TOOLS[name])


def sweep_overlay(model, urdf):
    """An overlay for the chain to the body with the most joints above it: its
    first six joints actuated, the others passive springs (mimic ones locked),
    every joint off the chain locked at zero. Returns it, the tool link and the
    locked joints."""
    bodies = [f for f in model.frames if f.type == pin.FrameType.BODY]
    deepest = max(bodies, key=lambda f: len(model.supports[f.parentJoint]))
    chain = [model.names[j] for j in model.supports[deepest.parentJoint][1:]]
    mimic = {j.get("name") for j in ElementTree.parse(urdf).getroot().iter("joint") if j.find("mimic") is not None}
    moving = [j for j in chain if j not in mimic]
    motors = moving[:6]
    lines = ["joints:"]
    lines += [f"  {j}: {{actuated: {{stiffness: 1.0e4, damping: 1.0, motor: {{inertia: 0.1}}}}}}" for j in motors]
    lines += [f"  {j}: {{passive: {{stiffness: 100.0, damping: 0.1}}}}" for j in moving[6:]]
    locked = {model.names[j]: 0.0 for j in range(1, model.njoints) if model.names[j] not in moving}
    lines += [f"  {j}: {{locked: 0.0}}" for j in locked]
    outputs = ", ".join(["x", "y", "z", "rx", "ry", "rz"][:len(motors)])
    lines.append(f"tool: {{link: {deepest.name}, outputs: [{outputs}]}}")
    return "\n".join(lines) + "\n", deepest.name, locked, len(motors)


def test_every_robot_of_example_robot_data_imports_and_matches_pinocchio(tmp_path):
    """Each URDF of the package (arms, hands, legged robots, humanoids): the
    chain to its deepest body, as sweep_overlay sets it up."""
    matched, skipped = [], []
    for urdf in sorted(ROBOTS.rglob("*.urdf")):
        try:
            model = pin.buildModelFromUrdf(str(urdf))
            overlay, tool, locked, motors = sweep_overlay(model, urdf)
            model = reduced(model, locked)
        except (RuntimeError, ValueError) as e:  # Pinocchio cannot read or reduce it
            skipped.append(f"{urdf.name}: {str(e).splitlines()[0]}")
            continue
        if motors == 0:
            skipped.append(f"{urdf.name}: nothing moves")
            continue
        (tmp_path / "overlay.yaml").write_text(overlay)
        flexdae.import_urdf(urdf, tmp_path / "overlay.yaml", tmp_path / "spec.yaml")
        compare_with_pinocchio(tmp_path / "spec.yaml", model, (tool, [0.0, 0.0, 0.0], np.eye(3)), samples=3)
        matched.append(urdf.name)
    print(f"{len(matched)} URDFs matched; skipped: {skipped}")
    assert len(matched) >= 60, skipped


def test_the_checked_in_ur5_spec_is_the_import_of_its_urdf(tmp_path):
    urdf, overlay = CASES["ur5"]
    assert flexdae.import_urdf(urdf, overlay).text == (REPO / "robot-specs/ur5.yaml").read_text(), "run make import-ur5"


def test_the_imported_ur5_follows_a_circle_under_its_feedforward():
    """robot-specs/ur5.yaml through make generate (generated/ur5) and the
    feedforward: its soft-then-stiff gearboxes from the overlay, gravity on, a
    50 mm circle of the tool in 0.5 s with the tool's orientation held."""
    from test_flexdae import H, circle

    robot = flexdae.Robot(str(REPO / "robot-specs/ur5.yaml"))
    home = [0.3, -1.2, 1.5, -1.9, -1.2, 0.2]
    z = circle(robot, home, radius=0.05, seconds=0.5)
    solution = robot.ffw(z, H, order=4, guess=home)
    run = robot.simulate(solution["u"][:-1], H, z[0], guess=home)
    position, angles = (np.abs(run["z"] - z)[:, part].max() for part in (slice(0, 3), slice(3, 6)))
    # open loop, the torque held over each sample: 0.077 mm and 4e-6 mrad measured
    assert position < 1.5e-4 and angles < 1e-5, (position, angles)
    # the arm's static torque: the shoulder holds the upper arm and forearm up
    assert 10.0 < abs(solution["u"][0, 1]) < 150.0, solution["u"][0]
