//! The validating walk over the YAML tree.
//!
//! [`Checker`] is public so that other YAML inputs that hold spec fragments
//! (the URDF importer's elasticity overlay) are checked by the same rules,
//! with the same messages.

use crate::{AXES, Body, Dof, DofKind, INERTIA_KEYS, MotorLimits, OUTPUT_NAMES, RobotSpec, SpecError, Spring};
use nalgebra::Matrix3;
use yaml_rust2::Yaml;

/// Keys of the soft-then-stiff spring law.
const SOFT_STIFF_KEYS: [&str; 3] = ["low", "high", "transition"];

/// Collects every problem (and warning) of a walk over a YAML tree, each
/// naming its field path.
#[derive(Debug, Default)]
pub struct Checker {
    /// One line per problem, `path: what`.
    pub problems: Vec<String>,
    /// Things allowed but worth a look.
    pub warnings: Vec<String>,
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() { key.to_owned() } else { format!("{path}.{key}") }
}

/// What a YAML node is, for messages ("a list of 2", "the string 'x'").
pub fn kind(node: &Yaml) -> String {
    match node {
        Yaml::Null | Yaml::BadValue => "nothing".into(),
        Yaml::Boolean(_) => "a boolean".into(),
        Yaml::Integer(_) | Yaml::Real(_) => "a number".into(),
        Yaml::String(s) => format!("the string '{s}'"),
        Yaml::Array(a) => format!("a list of {}", a.len()),
        Yaml::Hash(_) => "a mapping".into(),
        Yaml::Alias(_) => "an alias".into(),
    }
}

/// Shortest round-trip text, with `.0` on whole numbers (Python's `repr`).
fn fmt(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'i', 'N']) { s } else { format!("{s}.0") }
}

/// A checked mapping: its string keys and values, in file order.
pub type Map<'a> = Vec<(&'a str, &'a Yaml)>;

/// The value of `key` in a checked mapping.
pub fn get<'a>(map: &Map<'a>, key: &str) -> Option<&'a Yaml> {
    map.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
}

impl Checker {
    /// Record a problem at `path`.
    pub fn fail(&mut self, path: &str, what: impl Into<String>) {
        self.problems.push(format!("{path}: {}", what.into()));
    }

    /// A mapping with the `required` keys and no keys beyond `optional`.
    pub fn mapping<'a>(&mut self, node: &'a Yaml, path: &str, required: &[&str], optional: &[&str]) -> Option<Map<'a>> {
        let Yaml::Hash(hash) = node else {
            self.fail(path, format!("expected a mapping, got {}", kind(node)));
            return None;
        };
        let allowed: Vec<&str> = required.iter().chain(optional).copied().collect();
        let mut map = Vec::new();
        for (k, v) in hash {
            let key = match k {
                Yaml::String(s) => s.as_str(),
                _ => {
                    self.fail(path, format!("key {} is not a string", kind(k)));
                    continue;
                }
            };
            if !allowed.contains(&key) {
                self.fail(&join(path, key), format!("unknown key (allowed: {})", allowed.join(", ")));
            }
            map.push((key, v));
        }
        for key in required {
            if get(&map, key).is_none() {
                self.fail(&join(path, key), "missing field");
            }
        }
        Some(map)
    }

    /// A finite number, at least (or, `strict`, above) `minimum`.
    pub fn number(&mut self, node: &Yaml, path: &str, minimum: Option<(f64, bool)>) -> Option<f64> {
        let value = match node {
            Yaml::Integer(i) => *i as f64,
            Yaml::Real(_) => node.as_f64()?,
            _ => {
                self.fail(path, format!("expected a number, got {}", kind(node)));
                return None;
            }
        };
        if !value.is_finite() {
            let shown = if let Yaml::Real(s) = node { s.clone() } else { fmt(value) };
            self.fail(path, format!("must be a finite number (got {shown})"));
            return None;
        }
        if let Some((min, strict)) = minimum {
            if strict && value <= min {
                self.fail(path, format!("must be > {} (got {})", fmt(min), fmt(value)));
                return None;
            }
            if !strict && value < min {
                self.fail(path, format!("must be >= {} (got {})", fmt(min), fmt(value)));
                return None;
            }
        }
        Some(value)
    }

    /// A list of three finite numbers.
    pub fn vector3(&mut self, node: &Yaml, path: &str) -> Option<[f64; 3]> {
        match node {
            Yaml::Array(items) if items.len() == 3 => {
                let v: Vec<Option<f64>> = items.iter().enumerate().map(|(i, x)| self.number(x, &format!("{path}[{i}]"), None)).collect();
                Some([v[0]?, v[1]?, v[2]?])
            }
            _ => {
                self.fail(path, format!("expected a list of 3 numbers, got {}", kind(node)));
                None
            }
        }
    }

    /// A string, one of `choices` if given.
    pub fn string(&mut self, node: &Yaml, path: &str, choices: Option<&[&str]>) -> Option<String> {
        let Yaml::String(s) = node else {
            self.fail(path, format!("expected a string, got {}", kind(node)));
            return None;
        };
        if let Some(choices) = choices
            && !choices.contains(&s.as_str())
        {
            self.fail(path, format!("unknown value '{s}' (allowed: {})", choices.join(", ")));
            return None;
        }
        Some(s.clone())
    }

    fn named(&mut self, node: &Yaml, path: &str, pattern: &str, first_lower_only: bool) -> Option<String> {
        let s = self.string(node, path, None)?;
        let mut chars = s.chars();
        let first_ok = chars.next().is_some_and(|c| if first_lower_only { c.is_ascii_lowercase() } else { c.is_ascii_alphabetic() });
        let rest_ok = chars.all(|c| c == '_' || c.is_ascii_digit() || if first_lower_only { c.is_ascii_lowercase() } else { c.is_ascii_alphabetic() });
        if first_ok && rest_ok {
            Some(s)
        } else {
            self.fail(path, format!("'{s}' does not match {pattern}"));
            None
        }
    }

    fn inertia(&mut self, node: &Yaml, path: &str) -> Option<[f64; 6]> {
        let map = self.mapping(node, path, &[], &INERTIA_KEYS)?;
        let mut j = [0.0; 6];
        for (slot, key) in j.iter_mut().zip(INERTIA_KEYS) {
            if let Some(v) = get(&map, key) {
                *slot = self.number(v, &format!("{path}.{key}"), None)?;
            }
        }
        let [xx, yy, zz, xy, xz, yz] = j;
        let tensor = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        let eigenvalues = tensor.symmetric_eigenvalues();
        let largest = eigenvalues.iter().fold(1.0_f64, |m, e| m.max(e.abs()));
        let smallest = eigenvalues.min();
        let tol = 1e-12 * largest;
        if smallest < -tol {
            self.fail(path, format!("inertia tensor is not positive semi-definite (smallest eigenvalue {})", fmt(smallest)));
            return None;
        }
        if xx + yy < zz - tol || xx + zz < yy - tol || yy + zz < xx - tol {
            self.warnings.push(format!("{path}: principal moments violate the triangle inequality (fine for a planar model that only uses one of them)"));
        }
        Some(j)
    }

    fn soft_stiff(&mut self, node: &Yaml, path: &str) -> Option<Spring> {
        let map = self.mapping(node, path, &SOFT_STIFF_KEYS, &[])?;
        let mut coefficient = |key: &str| get(&map, key).and_then(|v| self.number(v, &format!("{path}.{key}"), Some((0.0, true))));
        let (low, high, transition) = (coefficient("low"), coefficient("high"), coefficient("transition"));
        let (low, high, transition) = (low?, high?, transition?);
        if high < low {
            self.fail(&format!("{path}.high"), format!("must be at least low = {low:?} (got {high:?})"));
            return None;
        }
        Some(Spring::SoftStiff { low, high, transition })
    }

    /// A spring law: a number (linear), `{k1, k3}` or `{low, high, transition}`.
    pub fn spring(&mut self, node: &Yaml, path: &str) -> Option<Spring> {
        if let Yaml::Hash(h) = node
            && SOFT_STIFF_KEYS.iter().any(|k| h.contains_key(&Yaml::String((*k).to_owned())))
        {
            return self.soft_stiff(node, path);
        }
        if let Yaml::Hash(_) = node {
            let map = self.mapping(node, path, &["k1", "k3"], &[])?;
            let (k1, k3) = (get(&map, "k1")?, get(&map, "k3")?);
            let k1 = self.number(k1, &format!("{path}.k1"), Some((0.0, true)));
            let k3 = self.number(k3, &format!("{path}.k3"), Some((0.0, false)));
            return Some(Spring::Cubic { k1: k1?, k3: k3? });
        }
        Some(Spring::Linear { k: self.number(node, path, Some((0.0, true)))? })
    }

    fn dof(&mut self, node: &Yaml, path: &str) -> Option<Dof> {
        let map = self.mapping(node, path, &["axis", "kind", "stiffness", "damping"], &["motor"])?;
        let axis = get(&map, "axis").and_then(|v| self.string(v, &format!("{path}.axis"), Some(&AXES)));
        let kind = get(&map, "kind").and_then(|v| {
            self.string(v, &format!("{path}.kind"), Some(&["actuated", "elastic"])).map(|k| if k == "actuated" { DofKind::Actuated } else { DofKind::Elastic })
        });
        let spring = get(&map, "stiffness").and_then(|v| self.spring(v, &format!("{path}.stiffness")));
        let damping = get(&map, "damping").and_then(|v| self.number(v, &format!("{path}.damping"), Some((0.0, false))));
        let (mut motor_inertia, mut motor_limits) = (None, MotorLimits::default());
        match (kind, get(&map, "motor")) {
            (Some(DofKind::Actuated), None) => self.fail(&format!("{path}.motor"), "missing field (an actuated DOF needs motor: {inertia: ...})"),
            (Some(DofKind::Actuated), Some(motor)) => {
                let (inertia, limits) = self.motor(motor, &format!("{path}.motor"))?;
                (motor_inertia, motor_limits) = (Some(inertia), limits);
            }
            (Some(DofKind::Elastic), Some(_)) => self.fail(&format!("{path}.motor"), "only an actuated DOF has a motor"),
            _ => {}
        }
        Some(Dof { axis: axis?, kind: kind?, spring: spring?, damping: damping?, motor_inertia, motor_limits })
    }

    /// A motor: `{inertia, torque_limit?, speed_limit?}`.
    pub fn motor(&mut self, node: &Yaml, path: &str) -> Option<(f64, MotorLimits)> {
        let m = self.mapping(node, path, &["inertia"], &["torque_limit", "speed_limit"])?;
        let inertia = get(&m, "inertia").and_then(|v| self.number(v, &format!("{path}.inertia"), Some((0.0, true))));
        let mut limit = |key: &str| get(&m, key).and_then(|v| self.number(v, &format!("{path}.{key}"), Some((0.0, true))));
        let limits = MotorLimits { torque: limit("torque_limit"), speed: limit("speed_limit") };
        Some((inertia?, limits))
    }

    fn body(&mut self, node: &Yaml, path: &str) -> Option<Body> {
        let map = self.mapping(node, path, &["name", "mass", "com", "inertia", "length", "joint"], &["orientation"])?;
        let field = |k: &str| get(&map, k);
        let name = field("name").and_then(|v| self.named(v, &format!("{path}.name"), "^[A-Za-z][A-Za-z0-9_]*$", false));
        let mass = field("mass").and_then(|v| self.number(v, &format!("{path}.mass"), Some((0.0, false))));
        let com = field("com").and_then(|v| self.vector3(v, &format!("{path}.com")));
        let inertia = field("inertia").and_then(|v| self.inertia(v, &format!("{path}.inertia")));
        let length = field("length").and_then(|v| self.vector3(v, &format!("{path}.length")));
        let joint = field("joint").and_then(|v| self.joint(v, &format!("{path}.joint")));
        let orientation = match field("orientation") {
            Some(v) => self.vector3(v, &format!("{path}.orientation"))?,
            None => [0.0; 3],
        };
        Some(Body { name: name?, mass: mass?, com: com?, inertia: inertia?, length: length?, orientation, joint: joint? })
    }

    fn joint(&mut self, node: &Yaml, path: &str) -> Option<Vec<Dof>> {
        let Yaml::Array(items) = node else {
            self.fail(path, format!("expected a list of DOFs, got {}", kind(node)));
            return None;
        };
        let dofs: Vec<Option<Dof>> = items.iter().enumerate().map(|(i, d)| self.dof(d, &format!("{path}[{i}]"))).collect();
        let valid: Vec<&Dof> = dofs.iter().flatten().collect();
        let mut axes: Vec<&str> = valid.iter().map(|d| d.axis.as_str()).collect();
        axes.sort_unstable();
        axes.dedup();
        for axis in axes {
            let count = valid.iter().filter(|d| d.axis == axis).count();
            if count > 1 {
                self.fail(path, format!("axis {axis} appears {count} times in one joint"));
            }
        }
        let actuated: Vec<&str> = valid.iter().filter(|d| d.kind == DofKind::Actuated).map(|d| d.axis.as_str()).collect();
        if actuated.len() > 1 {
            self.fail(path, format!("{} actuated DOFs ({}); at most one per body", actuated.len(), actuated.join(", ")));
        }
        dofs.into_iter().collect()
    }
}

/// Validate a parsed YAML document; `source` names it in messages.
pub fn validate(doc: &Yaml, source: &str) -> Result<RobotSpec, SpecError> {
    let mut ck = Checker::default();
    let result = check_robot(&mut ck, doc);
    match result {
        Some(spec) if ck.problems.is_empty() => Ok(RobotSpec { warnings: ck.warnings, ..spec }),
        _ => Err(SpecError { source: source.to_owned(), problems: ck.problems }),
    }
}

fn check_robot(ck: &mut Checker, doc: &Yaml) -> Option<RobotSpec> {
    let root = ck.mapping(doc, "", &["name", "gravity", "bodies", "tool"], &[])?;
    let name = get(&root, "name").and_then(|v| ck.named(v, "name", "^[a-z][a-z0-9_]*$", true));
    let gravity = get(&root, "gravity").and_then(|v| ck.vector3(v, "gravity"));
    let mut bodies: Option<Vec<Body>> = None;
    if let Some(node) = get(&root, "bodies") {
        match node {
            Yaml::Array(items) if !items.is_empty() => {
                let checked: Vec<Option<Body>> = items.iter().enumerate().map(|(i, b)| ck.body(b, &format!("bodies[{i}]"))).collect();
                let names: Vec<&str> = checked.iter().flatten().map(|b| b.name.as_str()).collect();
                let mut unique = names.clone();
                unique.sort_unstable();
                unique.dedup();
                for n in unique {
                    if names.iter().filter(|m| **m == n).count() > 1 {
                        ck.fail("bodies", format!("duplicate body name '{n}'"));
                    }
                }
                bodies = checked.into_iter().collect();
            }
            _ => ck.fail("bodies", format!("expected a non-empty list of bodies, got {}", kind(node))),
        }
    }

    let (mut tool_body, mut tool_offset, mut outputs) = (None, None, None);
    if let Some(tool) = get(&root, "tool").and_then(|t| ck.mapping(t, "tool", &["body", "outputs"], &["offset"])) {
        let carrier = get(&tool, "body").and_then(|v| ck.string(v, "tool.body", None));
        if let (Some(b), Some(list)) = (&carrier, &bodies) {
            match list.iter().find(|x| &x.name == b) {
                Some(x) => {
                    tool_body = carrier.clone();
                    tool_offset = Some(x.length);
                }
                None => {
                    let names: Vec<&str> = list.iter().map(|x| x.name.as_str()).collect();
                    ck.fail("tool.body", format!("unknown body '{b}' (bodies: {})", names.join(", ")));
                }
            }
        }
        if let Some(offset) = get(&tool, "offset") {
            tool_offset = ck.vector3(offset, "tool.offset");
        }
        if let Some(node) = get(&tool, "outputs") {
            match node {
                Yaml::Array(items) if !items.is_empty() => {
                    let checked: Vec<Option<String>> =
                        items.iter().enumerate().map(|(i, o)| ck.string(o, &format!("tool.outputs[{i}]"), Some(&OUTPUT_NAMES))).collect();
                    for o in OUTPUT_NAMES {
                        if checked.iter().flatten().filter(|c| c.as_str() == o).count() > 1 {
                            ck.fail("tool.outputs", format!("duplicate output '{o}'"));
                        }
                    }
                    outputs = checked.into_iter().collect::<Option<Vec<String>>>();
                }
                _ => ck.fail("tool.outputs", format!("expected a non-empty list, got {}", kind(node))),
            }
        }
    }
    if let (Some(outs), Some(list)) = (&outputs, &bodies) {
        let motors = list.iter().flat_map(|b| &b.joint).filter(|d| d.kind == DofKind::Actuated).count();
        if outs.len() != motors {
            ck.fail("tool.outputs", format!("{} outputs but {motors} actuated DOFs; the numbers must be equal", outs.len()));
        }
    }
    Some(RobotSpec {
        name: name?,
        gravity: gravity?,
        bodies: bodies?,
        tool_body: tool_body?,
        tool_offset: tool_offset?,
        outputs: outputs?,
        warnings: Vec::new(),
    })
}
