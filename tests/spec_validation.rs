//! Spec validation: one failing fixture per error class, each with its full
//! list of problems (the code generator's tests read them too, through its
//! command line), and every spec in `robot-specs/` agreeing with the crate
//! generated from it.

use flexdae_robots::ROBOTS;
use std::fs;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ has a parent").to_path_buf()
}

fn yaml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    files
}

/// A fixture's expected problems: its leading `# expect: ` lines, in order.
fn expected_problems(text: &str) -> Vec<&str> {
    text.lines().map_while(|l| l.strip_prefix("# expect: ")).collect()
}

#[test]
fn every_invalid_fixture_is_rejected_with_its_full_list_of_problems() {
    let files = yaml_files(&repo().join("tests/specs/invalid"));
    assert!(files.len() >= 20, "expected the full set of fixtures, found {}", files.len());
    let mut failures = Vec::new();
    for path in files {
        let text = fs::read_to_string(&path).unwrap();
        let expected = expected_problems(&text);
        assert!(!expected.is_empty(), "{}: must start with '# expect: ...' lines", path.display());
        match flexdae_spec::load(&path) {
            Ok(_) => failures.push(format!("{}: accepted, expected {expected:?}", path.display())),
            Err(e) if e.problems != expected => failures.push(format!("{}: expected {expected:#?}, got {:#?}", path.display(), e.problems)),
            Err(e) => {
                let source = path.display().to_string();
                if !e.to_string().lines().all(|l| l.starts_with(&source)) {
                    failures.push(format!("{}: every line must name the file:\n{e}", path.display()));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_robot_spec_matches_its_generated_crate() {
    let files = yaml_files(&repo().join("robot-specs"));
    assert!(!files.is_empty());
    for path in files {
        let spec = flexdae_spec::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let info = flexdae_robots::find_by_name(&spec.name).unwrap_or_else(|| panic!("{}: no generated crate named {}", path.display(), spec.name));
        // the Rust reading of the spec gives the same structure and parameters as the Python one
        assert_eq!(spec.structure(), info.structure, "{}", path.display());
        let params = spec.parameters();
        let names: Vec<&str> = params.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, info.parameter_names, "{}", path.display());
        let values: Vec<f64> = params.iter().map(|(_, v)| *v).collect();
        assert_eq!(values, info.nominal_parameters, "{}: generated nominal values are stale", path.display());
        assert_eq!(spec.n_dofs(), info.dofs.len());
        assert_eq!(spec.n_motors(), info.motors.len());
    }
    assert!(ROBOTS.len() >= 2);
}

#[test]
fn yaml_1_2_numbers_are_numbers() {
    let text = fs::read_to_string(repo().join("robot-specs/planar5dof.yaml")).unwrap();
    assert!(text.contains("stiffness: 1.0e5"), "the fixture relies on an exponent-form float");
    let spec = flexdae_spec::parse(&text, "planar5dof").unwrap();
    let (_, dof) = spec.dofs().next().unwrap();
    assert_eq!(dof.spring, flexdae_spec::Spring::Linear { k: 1.0e5 });
    // integers are numbers too
    let spec = flexdae_spec::parse(&text.replace("mass: 100.0", "mass: 100"), "int").unwrap();
    assert_eq!(spec.bodies[0].mass, 100.0);
}

#[test]
fn a_fixed_orientation_enters_the_structure_bit_for_bit() {
    let text = fs::read_to_string(repo().join("robot-specs/planar5dof.yaml")).unwrap();
    let turned = text.replacen("    length: [1.0, 0.0, 0.0]\n", "    length: [1.0, 0.0, 0.0]\n    orientation: [0.3, -0.7, 1.1]\n", 1);
    let spec = flexdae_spec::parse(&turned, "turned").unwrap();
    assert_eq!(spec.bodies[0].orientation, [0.3, -0.7, 1.1]);
    assert!(spec.structure().contains("body rb1\norientation 3fd3333333333333 bfe6666666666666 3ff199999999999a\ndof rb1 ry"), "{}", spec.structure());
    let plain = flexdae_spec::parse(&text, "plain").unwrap();
    assert!(!plain.structure().contains("orientation"));
}

#[test]
fn planar_inertia_only_warns_about_the_triangle_inequality() {
    let spec = flexdae_spec::load(&repo().join("robot-specs/planar5dof.yaml")).unwrap();
    assert_eq!(spec.warnings.len(), 3, "{:?}", spec.warnings);
    assert!(spec.warnings[0].starts_with("bodies[0].inertia: principal moments violate the triangle inequality"));
}

#[test]
fn several_problems_are_all_reported() {
    let text = "name: x\ngravity: [0, 0]\nbodies: []\ntool: {body: a, outputs: [x]}\nextra: 1\n";
    let err = flexdae_spec::parse(text, "multi.yaml").unwrap_err();
    let lines: Vec<&str> = err.problems.iter().map(String::as_str).collect();
    assert_eq!(
        lines,
        [
            "extra: unknown key (allowed: name, gravity, bodies, tool)",
            "gravity: expected a list of 3 numbers, got a list of 2",
            "bodies: expected a non-empty list of bodies, got a list of 0",
        ]
    );
}

/// Anchors and aliases as a spec would use them load as if written out; an
/// alias blow-up (each level ten aliases of the last) is refused at once,
/// before the loader would copy its 10^9 nodes.
#[test]
fn aliases_load_within_reason_and_a_blow_up_is_refused() {
    let planar = fs::read_to_string(repo().join("robot-specs/planar5dof.yaml")).unwrap();
    let written = flexdae_spec::parse(&planar, "planar5dof.yaml").unwrap();
    let com = "com: [0.5, 0.0, 0.0]";
    assert_eq!(planar.matches(com).count(), 2, "the two arm bodies");
    let aliased = planar.replacen(com, "com: &arm_com [0.5, 0.0, 0.0]", 1).replacen(com, "com: *arm_com", 1);
    assert_eq!(flexdae_spec::parse(&aliased, "aliased.yaml").unwrap().parameters(), written.parameters());
    let mut bomb = planar.clone() + "extra: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
    for level in 1..=9 {
        bomb += &format!("x{level}: &a{level} [{}]\n", vec![format!("*a{}", level - 1); 10].join(", "));
    }
    let started = std::time::Instant::now();
    let err = flexdae_spec::parse(&bomb, "bomb.yaml").unwrap_err();
    assert_eq!(err.problems, [format!("YAML: its aliases expand to more than {} nodes (a spec has a few hundred)", flexdae_spec::MAX_EXPANDED_NODES)]);
    assert!(started.elapsed().as_secs_f64() < 5.0, "the refusal took {:?}", started.elapsed());
}
