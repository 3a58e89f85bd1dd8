//! The elasticity overlay: what a URDF does not say. Which joints are
//! actuated (gearbox spring, damper, motor), passive springs or locked,
//! which elastic DOFs a joint adds, gravity, and the tool and its outputs.
//! Checked by the spec's own rules ([`flexdae_spec::check::Checker`]), every
//! problem at once, each naming its field path.

use flexdae_spec::check::{Checker, Map, get, kind};
use flexdae_spec::{MotorLimits, OUTPUT_NAMES, SpecError, Spring};
use yaml_rust2::Yaml;

/// The axes an added elastic DOF may have (the joint's child frame).
const ELASTIC_AXES: [&str; 6] = ["rx", "ry", "rz", "tx", "ty", "tz"];

/// A spring and its damper.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringDamper {
    /// Spring law and coefficients.
    pub spring: Spring,
    /// Linear damping.
    pub damping: f64,
}

/// How a URDF joint moves in the spec.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// Driven by a motor through an elastic gearbox.
    Actuated {
        /// The gearbox.
        gearbox: SpringDamper,
        /// Motor inertia, arm side.
        motor_inertia: f64,
        /// Motor limits, arm side.
        limits: MotorLimits,
    },
    /// A spring-damper DOF without a motor.
    Passive(SpringDamper),
    /// Held at this position (rad or m): a fixed joint.
    Locked(f64),
}

/// An elastic DOF a joint adds after its own motion.
#[derive(Debug, Clone, PartialEq)]
pub struct ElasticDof {
    /// `rx ry rz tx ty tz` of the joint's child frame.
    pub axis: String,
    /// Its spring and damper.
    pub law: SpringDamper,
}

/// What the overlay says of one URDF joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointRole {
    /// The joint's URDF name.
    pub joint: String,
    /// Its motion, if it moves (none for a fixed joint).
    pub motion: Option<Motion>,
    /// Elastic DOFs it adds.
    pub elastic: Vec<ElasticDof>,
}

/// The tool: its link, point and outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Tool {
    /// The URDF link carrying it.
    pub link: String,
    /// The tool point in that link's frame.
    pub offset: [f64; 3],
    /// The output frame's turn from the link's frame (roll, pitch, yaw), if
    /// the outputs' angles are to be taken in another frame than the link's.
    pub orientation: Option<[f64; 3]>,
    /// Output names.
    pub outputs: Vec<String>,
}

/// A checked overlay.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// The spec's name (default: the URDF robot's).
    pub name: Option<String>,
    /// Gravity, base frame.
    pub gravity: [f64; 3],
    /// The link fixed to the ground (default: the URDF's root).
    pub base: Option<String>,
    /// The joints it names, in file order.
    pub joints: Vec<JointRole>,
    /// The tool.
    pub tool: Tool,
}

impl Overlay {
    /// What the overlay says of `joint`, if anything.
    pub fn role(&self, joint: &str) -> Option<&JointRole> {
        self.joints.iter().find(|r| r.joint == joint)
    }
}

/// Parse and check an overlay's text; `source` names it in messages.
pub fn parse(text: &str, source: &str) -> Result<Overlay, SpecError> {
    let doc = flexdae_spec::parse_yaml(text, source)?;
    let mut ck = Checker::default();
    match check_overlay(&mut ck, &doc) {
        Some(overlay) if ck.problems.is_empty() => Ok(overlay),
        _ => Err(SpecError { source: source.to_owned(), problems: ck.problems }),
    }
}

fn check_overlay(ck: &mut Checker, doc: &Yaml) -> Option<Overlay> {
    let root = ck.mapping(doc, "", &["joints", "tool"], &["name", "gravity", "base"])?;
    let name = get(&root, "name").and_then(|v| ck.string(v, "name", None));
    let gravity = match get(&root, "gravity") {
        Some(v) => ck.vector3(v, "gravity"),
        None => Some([0.0, 0.0, -9.81]),
    };
    let base = get(&root, "base").and_then(|v| ck.string(v, "base", None));
    let joints = get(&root, "joints").and_then(|v| joint_roles(ck, v));
    let tool = get(&root, "tool").and_then(|v| tool(ck, v));
    Some(Overlay { name, gravity: gravity?, base, joints: joints?, tool: tool? })
}

fn joint_roles(ck: &mut Checker, node: &Yaml) -> Option<Vec<JointRole>> {
    let Yaml::Hash(hash) = node else {
        ck.fail("joints", format!("expected a mapping of URDF joint names, got {}", kind(node)));
        return None;
    };
    let roles: Vec<Option<JointRole>> = hash
        .iter()
        .map(|(key, value)| match key {
            Yaml::String(joint) => joint_role(ck, joint, value),
            _ => {
                ck.fail("joints", format!("key {} is not a string", kind(key)));
                None
            }
        })
        .collect();
    roles.into_iter().collect()
}

fn joint_role(ck: &mut Checker, joint: &str, node: &Yaml) -> Option<JointRole> {
    let path = format!("joints.{joint}");
    let map = ck.mapping(node, &path, &[], &["actuated", "passive", "locked", "elastic"])?;
    let given: Vec<&str> = ["actuated", "passive", "locked"].into_iter().filter(|k| get(&map, k).is_some()).collect();
    if given.len() > 1 {
        ck.fail(&path, format!("give one of actuated, passive and locked, not {}", given.join(" and ")));
        return None;
    }
    let motion = match given.first() {
        Some(&"actuated") => Some(actuated(ck, get(&map, "actuated")?, &format!("{path}.actuated"))?),
        Some(&"passive") => Some(Motion::Passive(spring_damper(ck, get(&map, "passive")?, &format!("{path}.passive"), &[])?.0)),
        Some(_) => Some(Motion::Locked(ck.number(get(&map, "locked")?, &format!("{path}.locked"), None)?)),
        None => None,
    };
    let elastic = match get(&map, "elastic") {
        Some(v) => elastic_dofs(ck, v, &format!("{path}.elastic"))?,
        None => Vec::new(),
    };
    if motion.is_none() && elastic.is_empty() {
        ck.fail(&path, "says nothing: give actuated, passive or locked, or elastic DOFs");
        return None;
    }
    Some(JointRole { joint: joint.to_owned(), motion, elastic })
}

/// `{stiffness, damping}` plus the keys `extra` (returned as a map).
fn spring_damper<'a>(ck: &mut Checker, node: &'a Yaml, path: &str, extra: &[&str]) -> Option<(SpringDamper, Map<'a>)> {
    let map = ck.mapping(node, path, &["stiffness", "damping"], extra)?;
    let spring = get(&map, "stiffness").and_then(|v| ck.spring(v, &format!("{path}.stiffness")));
    let damping = get(&map, "damping").and_then(|v| ck.number(v, &format!("{path}.damping"), Some((0.0, false))));
    Some((SpringDamper { spring: spring?, damping: damping? }, map))
}

fn actuated(ck: &mut Checker, node: &Yaml, path: &str) -> Option<Motion> {
    let (gearbox, map) = spring_damper(ck, node, path, &["motor"])?;
    let Some(motor) = get(&map, "motor") else {
        ck.fail(&format!("{path}.motor"), "missing field (an actuated joint needs motor: {inertia: ...})");
        return None;
    };
    let (motor_inertia, limits) = ck.motor(motor, &format!("{path}.motor"))?;
    Some(Motion::Actuated { gearbox, motor_inertia, limits })
}

fn elastic_dofs(ck: &mut Checker, node: &Yaml, path: &str) -> Option<Vec<ElasticDof>> {
    let Yaml::Array(items) = node else {
        ck.fail(path, format!("expected a list of DOFs, got {}", kind(node)));
        return None;
    };
    let dofs: Vec<Option<ElasticDof>> = items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            let at = format!("{path}[{i}]");
            let (law, map) = spring_damper(ck, item, &at, &["axis"])?;
            let Some(axis) = get(&map, "axis") else {
                ck.fail(&format!("{at}.axis"), "missing field");
                return None;
            };
            Some(ElasticDof { axis: ck.string(axis, &format!("{at}.axis"), Some(&ELASTIC_AXES))?, law })
        })
        .collect();
    dofs.into_iter().collect()
}

fn tool(ck: &mut Checker, node: &Yaml) -> Option<Tool> {
    let map = ck.mapping(node, "tool", &["link", "outputs"], &["offset", "orientation"])?;
    let link = get(&map, "link").and_then(|v| ck.string(v, "tool.link", None));
    let offset = match get(&map, "offset") {
        Some(v) => ck.vector3(v, "tool.offset"),
        None => Some([0.0; 3]),
    };
    let outputs = match get(&map, "outputs") {
        Some(Yaml::Array(items)) if !items.is_empty() => {
            items.iter().enumerate().map(|(i, o)| ck.string(o, &format!("tool.outputs[{i}]"), Some(&OUTPUT_NAMES))).collect::<Vec<_>>().into_iter().collect()
        }
        Some(other) => {
            ck.fail("tool.outputs", format!("expected a non-empty list, got {}", kind(other)));
            None
        }
        None => None,
    };
    let orientation = match get(&map, "orientation") {
        Some(v) => Some(ck.vector3(v, "tool.orientation")?),
        None => None,
    };
    Some(Tool { link: link?, offset: offset?, orientation, outputs: outputs? })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_problem_is_named_by_its_path() {
        let text = "gravity: [0, 0]\njoints:\n  a: {actuated: {stiffness: -1, damping: 1, motor: {inertia: 1}}}\n  e: {actuated: {stiffness: 1, damping: 1}}\n  b: {passive: {stiffness: 1, damping: 1}, locked: 0.0}\n  c: {}\n  d: {elastic: [{axis: qx, stiffness: 1, damping: 1}]}\ntool: {link: t, outputs: [x, w]}\nextra: 1\n";
        let problems = parse(text, "o.yaml").unwrap_err().problems;
        for expected in [
            "extra: unknown key",
            "gravity: expected a list of 3 numbers, got a list of 2",
            "joints.a.actuated.stiffness: must be > 0.0 (got -1.0)",
            "joints.e.actuated.motor: missing field",
            "joints.b: give one of actuated, passive and locked, not passive and locked",
            "joints.c: says nothing",
            "joints.d.elastic[0].axis: unknown value 'qx'",
            "tool.outputs[1]: unknown value 'w'",
        ] {
            assert!(problems.iter().any(|p| p.starts_with(expected)), "{expected} not in {problems:#?}");
        }
    }

    #[test]
    fn a_good_overlay_reads_back_its_values() {
        let text = "joints:\n  j1:\n    actuated: {stiffness: {k1: 2.0e5, k3: 1.0e7}, damping: 50.0, motor: {inertia: 3.0, torque_limit: 150.0}}\n    elastic:\n      - {axis: rx, stiffness: 1.0e6, damping: 10.0}\n  j2: {locked: 0.25}\ntool: {link: tool0, outputs: [x, y]}\n";
        let overlay = parse(text, "o.yaml").unwrap();
        assert_eq!(overlay.gravity, [0.0, 0.0, -9.81]);
        let j1 = overlay.role("j1").unwrap();
        let Some(Motion::Actuated { gearbox, motor_inertia, limits }) = &j1.motion else { panic!("{j1:?}") };
        assert_eq!((gearbox.spring.clone(), gearbox.damping, *motor_inertia, limits.torque), (Spring::Cubic { k1: 2.0e5, k3: 1.0e7 }, 50.0, 3.0, Some(150.0)));
        assert_eq!(j1.elastic[0].axis, "rx");
        assert_eq!(overlay.role("j2").unwrap().motion, Some(Motion::Locked(0.25)));
        assert_eq!(overlay.tool.offset, [0.0; 3]);
    }
}
