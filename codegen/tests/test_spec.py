"""The spec as the Python stage reads it, from the one validator (the Rust
loader, through ``flexdae-emit --spec``): every invalid fixture's full list
of problems through the stage's command line, YAML 1.2 numbers, parameters
and structure."""

import sys
from pathlib import Path

import pytest

from conftest import REPO
from flexdae_codegen import spec
from flexdae_codegen.__main__ import display_name, main

INVALID = sorted((REPO / "tests" / "specs" / "invalid").glob("*.yaml"))
PLANAR = REPO / "robot-specs" / "planar5dof.yaml"


def test_there_is_a_fixture_per_error_class():
    assert len(INVALID) >= 20


@pytest.mark.parametrize("path", INVALID, ids=[p.stem for p in INVALID])
def test_invalid_fixture_gets_its_full_list_of_problems_and_no_traceback(path: Path, capsys):
    expected = [line.removeprefix("# expect: ") for line in path.read_text().splitlines() if line.startswith("# expect: ")]
    assert expected, f"{path}: no '# expect: ' lines"
    assert main([str(path), "--check"]) == 2
    shown = display_name(path)
    assert capsys.readouterr().err.splitlines() == [f"{shown}: {problem}" for problem in expected]


def test_yaml_1_2_exponent_floats_are_numbers():
    robot = spec.load(PLANAR)
    assert "stiffness: 1.0e5" in PLANAR.read_text()
    assert robot.bodies[0].joint[0].spring.coefficients == (("stiffness", 1.0e5),)
    assert isinstance(robot.bodies[0].joint[0].spring.coefficients[0][1], float)


def test_planar_parameters_and_structure():
    robot = spec.load(PLANAR)
    params = dict(robot.parameters())
    assert len(params) == 3 + 3 * 13 + 3 * 2 + 2 + 3
    assert params["rb3.mass"] == 200.0
    assert params["rb2.joint.ry.motor.inertia"] == 100.0
    assert params["tool.offset.x"] == 0.2
    assert robot.structure().splitlines() == [
        "flexdae-structure v1",
        "body rb1",
        "dof rb1 ry actuated linear",
        "body rb2",
        "dof rb2 ry actuated linear",
        "body rb3",
        "dof rb3 ry elastic linear",
        "tool rb3",
        "outputs x z",
    ]
    assert len(robot.warnings) == 3  # J_yy alone breaks the triangle inequality: a warning only


def test_tool_offset_defaults_to_the_body_length():
    text = PLANAR.read_text().replace("  offset: [0.2, 0.0, 0.0]\n", "")
    assert spec.loads(text).tool_offset == (0.2, 0.0, 0.0)


def test_all_problems_are_reported_at_once():
    text = "name: x\ngravity: [0, 0]\nbodies: []\ntool: {body: a, outputs: [x]}\nextra: 1\n"
    with pytest.raises(spec.SpecError) as info:
        spec.loads(text, "multi.yaml")
    assert info.value.problems == [
        "extra: unknown key (allowed: name, gravity, bodies, tool)",
        "gravity: expected a list of 3 numbers, got a list of 2",
        "bodies: expected a non-empty list of bodies, got a list of 0",
    ]


def test_display_name_is_relative_inside_the_repository_and_bare_outside(tmp_path):
    assert display_name(PLANAR) == "robot-specs/planar5dof.yaml"
    outside = tmp_path / "arm.yaml"
    assert display_name(outside) == "arm.yaml"


def test_failing_spec_writes_no_ir(tmp_path):
    out = tmp_path / "ir.json"
    assert main([str(INVALID[0]), "--ir", str(out)]) == 2
    assert not out.exists()


def test_motor_limits_are_checked_but_are_not_model_parameters(tmp_path):
    limited = tmp_path / "limited.yaml"
    text = PLANAR.read_text().replace(
        "motor: {inertia: 100.0}", "motor: {inertia: 100.0, torque_limit: 2000.0, speed_limit: 0.5}"
    )
    assert text.count("torque_limit") == 2
    limited.write_text(text)
    plain, with_limits = spec.load(PLANAR), spec.load(limited)
    assert with_limits.parameters() == plain.parameters()
    assert with_limits.structure() == plain.structure()


def test_a_spec_file_of_megabytes_is_refused_unread(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("# padding\n" * ((1 << 20) // 10 + 1))
    with pytest.raises(spec.SpecError) as info:
        spec.load(big)
    assert "a spec is a few kB, and more than 1048576 is refused unread" in str(info.value)


def test_progress_is_shown_on_a_terminal_only(tmp_path, capsys, monkeypatch):
    assert main([str(PLANAR), "--ir", str(tmp_path / "quiet.json")]) == 0
    assert "deriving" not in capsys.readouterr().err
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main([str(PLANAR), "--ir", str(tmp_path / "shown.json")]) == 0
    stages = [line for line in capsys.readouterr().err.splitlines() if " s)" in line]
    assert [s.split(": ")[1].split(" (")[0] for s in stages] == [
        "deriving the equations of motion",
        "building the model functions",
        "writing the IR of 17 functions",
    ]
