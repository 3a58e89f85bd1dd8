//! Robot spec loading and validation: the only validator of specs. The
//! command line and the libraries load specs with it at run time, and the
//! code generator's Python stage reads what it accepted (`flexdae-emit
//! --spec`, canonical JSON).
//!
//! The spec format is described in the README. Loading collects every problem,
//! each naming the field path and what is allowed, into one [`SpecError`]; it
//! never panics. YAML is read as YAML 1.2 (`1.0e5` is a number). The fixtures
//! in `tests/specs/invalid` each list their full set of problems.

#![deny(missing_docs)]

pub mod check;

use std::fmt;
use std::path::Path;

pub use check::validate;

/// Axes a DOF may have: rotations about and translations along the frame axes.
pub const AXES: [&str; 6] = ["rx", "ry", "rz", "tx", "ty", "tz"];
/// Output names: tool position and roll-pitch-yaw angles.
pub const OUTPUT_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
/// Keys of the inertia tensor mapping, in parameter order.
pub const INERTIA_KEYS: [&str; 6] = ["xx", "yy", "zz", "xy", "xz", "yz"];
/// First line of the structure text.
pub const STRUCTURE_HEADER: &str = "flexdae-structure v1";
const XYZ: [&str; 3] = ["x", "y", "z"];

/// A spec that cannot be used: every problem found, one line each.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecError {
    /// The file (or name) the spec came from.
    pub source: String,
    /// One line per problem: `field.path: what is wrong`.
    pub problems: Vec<String>,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.problems.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{}: {}", self.source, p)?;
        }
        Ok(())
    }
}

impl std::error::Error for SpecError {}

/// A spring law.
#[derive(Debug, Clone, PartialEq)]
pub enum Spring {
    /// `k d`.
    Linear {
        /// Stiffness `k`.
        k: f64,
    },
    /// `k1 d + k3 d^3`.
    Cubic {
        /// Linear coefficient.
        k1: f64,
        /// Cubic coefficient.
        k3: f64,
    },
    /// Soft then stiff, `high d - (high - low) w tanh(d / w)`: a strain-wave
    /// or cycloid gearbox, slope `low` at zero torque and `high` beyond the
    /// transition `w` (analytic: every derivative the DAE takes is continuous).
    SoftStiff {
        /// Stiffness at zero deflection.
        low: f64,
        /// Stiffness well beyond the transition.
        high: f64,
        /// Deflection of the transition `w` (rad or m).
        transition: f64,
    },
}

impl Spring {
    /// Name of the law in the structure text.
    pub fn law(&self) -> &'static str {
        match self {
            Self::Linear { .. } => "linear",
            Self::Cubic { .. } => "cubic",
            Self::SoftStiff { .. } => "soft_stiff",
        }
    }

    /// The law's coefficients: parameter name suffix and value.
    pub fn coefficients(&self) -> Vec<(&'static str, f64)> {
        match *self {
            Self::Linear { k } => vec![("stiffness", k)],
            Self::Cubic { k1, k3 } => vec![("stiffness.k1", k1), ("stiffness.k3", k3)],
            Self::SoftStiff { low, high, transition } => vec![("stiffness.low", low), ("stiffness.high", high), ("stiffness.transition", transition)],
        }
    }
}

/// Whether a DOF is driven by a motor through a gearbox.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DofKind {
    /// Gearbox spring between the motor and the arm.
    Actuated,
    /// Spring to the preceding body.
    Elastic,
}

/// One degree of freedom of a joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Dof {
    /// `rx ry rz tx ty tz`.
    pub axis: String,
    /// Actuated or elastic.
    pub kind: DofKind,
    /// Spring law and coefficients.
    pub spring: Spring,
    /// Linear damping coefficient.
    pub damping: f64,
    /// Motor inertia (arm side), for an actuated DOF.
    pub motor_inertia: Option<f64>,
    /// What the motor of an actuated DOF may take (not model parameters).
    pub motor_limits: MotorLimits,
}

/// A motor's limits, arm side, each optional: the feedforward is checked
/// against them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorLimits {
    /// Largest torque magnitude, N m.
    pub torque: Option<f64>,
    /// Largest speed magnitude, rad/s (m/s for a translation).
    pub speed: Option<f64>,
}

/// A rigid body and the joint to its predecessor.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name, unique in the spec.
    pub name: String,
    /// Mass.
    pub mass: f64,
    /// Centre of mass, body frame.
    pub com: [f64; 3],
    /// Inertia about the centre of mass, `xx yy zz xy xz yz`.
    pub inertia: [f64; 6],
    /// Origin of the next frame, body frame.
    pub length: [f64; 3],
    /// Fixed turn of the joint frame from the previous body's frame, roll,
    /// pitch and yaw (rad, `R = Rz(yaw) Ry(pitch) Rx(roll)`), baked into
    /// generated code; zero for most specs.
    pub orientation: [f64; 3],
    /// DOFs from the previous body, in order.
    pub joint: Vec<Dof>,
}

/// A validated robot spec.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// Robot name.
    pub name: String,
    /// Gravity vector, base frame.
    pub gravity: [f64; 3],
    /// Bodies in chain order.
    pub bodies: Vec<Body>,
    /// Name of the body carrying the tool.
    pub tool_body: String,
    /// Tool point in that body's frame.
    pub tool_offset: [f64; 3],
    /// Output names.
    pub outputs: Vec<String>,
    /// Things that are allowed but worth a look.
    pub warnings: Vec<String>,
}

impl RobotSpec {
    /// `(body, dof)` pairs in `q_a` order.
    pub fn dofs(&self) -> impl Iterator<Item = (&Body, &Dof)> {
        self.bodies.iter().flat_map(|b| b.joint.iter().map(move |d| (b, d)))
    }

    /// Number of arm DOFs `N`.
    pub fn n_dofs(&self) -> usize {
        self.dofs().count()
    }

    /// Number of motors `M`.
    pub fn n_motors(&self) -> usize {
        self.dofs().filter(|(_, d)| d.kind == DofKind::Actuated).count()
    }

    /// Each motor's limits, in motor (chain) order.
    pub fn motor_limits(&self) -> Vec<MotorLimits> {
        self.dofs().filter(|(_, d)| d.kind == DofKind::Actuated).map(|(_, d)| d.motor_limits).collect()
    }

    /// Runtime parameters in canonical order with the spec's values.
    pub fn parameters(&self) -> Vec<(String, f64)> {
        let mut p: Vec<(String, f64)> = XYZ.iter().zip(self.gravity).map(|(a, v)| (format!("gravity.{a}"), v)).collect();
        for b in &self.bodies {
            let n = &b.name;
            p.push((format!("{n}.mass"), b.mass));
            p.extend(XYZ.iter().zip(b.com).map(|(a, v)| (format!("{n}.com.{a}"), v)));
            p.extend(INERTIA_KEYS.iter().zip(b.inertia).map(|(k, v)| (format!("{n}.inertia.{k}"), v)));
            p.extend(XYZ.iter().zip(b.length).map(|(a, v)| (format!("{n}.length.{a}"), v)));
            for d in &b.joint {
                let prefix = format!("{n}.joint.{}", d.axis);
                p.extend(d.spring.coefficients().into_iter().map(|(s, v)| (format!("{prefix}.{s}"), v)));
                p.push((format!("{prefix}.damping"), d.damping));
                if let Some(j) = d.motor_inertia {
                    p.push((format!("{prefix}.motor.inertia"), j));
                }
            }
        }
        p.extend(XYZ.iter().zip(self.tool_offset).map(|(a, v)| (format!("tool.offset.{a}"), v)));
        p
    }

    /// Canonical text of everything generated code bakes in; equal texts mean one
    /// generated crate serves both specs.
    pub fn structure(&self) -> String {
        let mut s = format!("{STRUCTURE_HEADER}\n");
        for b in &self.bodies {
            s += &format!("body {}\n", b.name);
            if b.orientation.iter().any(|&a| a != 0.0) {
                // the exact bits: the Python stage writes the same text
                let [roll, pitch, yaw] = b.orientation.map(f64::to_bits);
                s += &format!("orientation {roll:016x} {pitch:016x} {yaw:016x}\n");
            }
            for d in &b.joint {
                let kind = match d.kind {
                    DofKind::Actuated => "actuated",
                    DofKind::Elastic => "elastic",
                };
                s += &format!("dof {} {} {} {}\n", b.name, d.axis, kind, d.spring.law());
            }
        }
        s += &format!("tool {}\noutputs {}\n", self.tool_body, self.outputs.join(" "));
        s
    }

    /// The parameter vector in the order of `names` (a generated robot's
    /// `parameter_names`); an error names what is missing.
    pub fn parameter_vector(&self, names: &[&str]) -> Result<Vec<f64>, String> {
        let own = self.parameters();
        names.iter().map(|n| own.iter().find(|(m, _)| m == n).map(|(_, v)| *v).ok_or_else(|| format!("the spec has no parameter {n}"))).collect()
    }
}

/// The largest spec file read.
pub const MAX_SPEC_BYTES: u64 = 1 << 20;

/// Most YAML nodes a spec may expand to through its aliases (a 15-DOF arm's
/// spec has about 300): beyond, aliases of aliases are a blow-up, not a robot.
pub const MAX_EXPANDED_NODES: usize = 100_000;

/// Counts the nodes a YAML text expands to, aliases included, without
/// building them.
#[derive(Default)]
struct NodeCount {
    total: usize,
    /// Anchor and count at the start of each open collection.
    open: Vec<(usize, usize)>,
    /// Expanded size of each anchored node.
    sizes: std::collections::HashMap<usize, usize>,
}

impl yaml_rust2::parser::EventReceiver for NodeCount {
    fn on_event(&mut self, event: yaml_rust2::Event) {
        use yaml_rust2::Event;
        match event {
            Event::Scalar(_, _, anchor, _) => {
                self.total = self.total.saturating_add(1);
                if anchor > 0 {
                    self.sizes.insert(anchor, 1);
                }
            }
            Event::Alias(anchor) => self.total = self.total.saturating_add(self.sizes.get(&anchor).copied().unwrap_or(1)),
            Event::SequenceStart(anchor, _) | Event::MappingStart(anchor, _) => {
                self.total = self.total.saturating_add(1);
                self.open.push((anchor, self.total));
            }
            Event::SequenceEnd | Event::MappingEnd => {
                if let Some((anchor, start)) = self.open.pop().filter(|(anchor, _)| *anchor > 0) {
                    self.sizes.insert(anchor, self.total - start + 1);
                }
            }
            _ => {}
        }
    }
}

/// Parse one YAML document (the spec's rules: aliases within
/// [`MAX_EXPANDED_NODES`], one document, an empty text is null); `source`
/// names it in messages.
pub fn parse_yaml(text: &str, source: &str) -> Result<yaml_rust2::Yaml, SpecError> {
    let fail = |problem: String| SpecError { source: source.to_owned(), problems: vec![problem] };
    // the loader copies every alias: count first (a scan error is the loader's to report)
    let mut count = NodeCount::default();
    if yaml_rust2::parser::Parser::new_from_str(text).load(&mut count, true).is_ok() && count.total > MAX_EXPANDED_NODES {
        return Err(fail(format!("YAML: its aliases expand to more than {MAX_EXPANDED_NODES} nodes (a spec has a few hundred)")));
    }
    let mut docs = yaml_rust2::YamlLoader::load_from_str(text)
        .map_err(|e| fail(format!("line {}, column {}: invalid YAML: {}", e.marker().line(), e.marker().col() + 1, e.info())))?;
    match docs.len() {
        0 => Ok(yaml_rust2::Yaml::Null),
        1 => Ok(docs.remove(0)),
        _ => Err(fail("more than one YAML document".into())),
    }
}

/// Parse and validate spec text; `source` names it in messages.
pub fn parse(text: &str, source: &str) -> Result<RobotSpec, SpecError> {
    validate(&parse_yaml(text, source)?, source)
}

/// Read, parse and validate a spec file.
pub fn load(path: &Path) -> Result<RobotSpec, SpecError> {
    let source = path.display().to_string();
    let size = std::fs::metadata(path).map_or(0, |m| m.len());
    if size > MAX_SPEC_BYTES {
        return Err(SpecError {
            source,
            problems: vec![format!("file of {size} bytes: a spec is a few kB, and more than {MAX_SPEC_BYTES} is refused unread")],
        });
    }
    let text = std::fs::read_to_string(path).map_err(|e| SpecError { source: source.clone(), problems: vec![format!("cannot read file: {e}")] })?;
    parse(&text, &source)
}
