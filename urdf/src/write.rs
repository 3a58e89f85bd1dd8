//! A spec as YAML text, in the layout of the hand-written ones.

use flexdae_spec::{Body, Dof, DofKind, INERTIA_KEYS, RobotSpec, Spring};
use std::fmt::Write;

/// Shortest round-trip text of a number, always with a `.` (YAML 1.2 reads
/// `1.0e-5` as a number on both sides).
fn number(v: f64) -> String {
    let s = format!("{:?}", v + 0.0); // + 0.0: no -0.0
    match s.find('e') {
        Some(e) if !s[..e].contains('.') => format!("{}.0{}", &s[..e], &s[e..]),
        _ => s,
    }
}

fn vector(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", number(v[0]), number(v[1]), number(v[2]))
}

fn spring(s: &Spring) -> String {
    match s {
        Spring::Linear { k } => number(*k),
        Spring::Cubic { k1, k3 } => format!("{{k1: {}, k3: {}}}", number(*k1), number(*k3)),
        Spring::SoftStiff { low, high, transition } => format!("{{low: {}, high: {}, transition: {}}}", number(*low), number(*high), number(*transition)),
    }
}

fn dof(d: &Dof) -> String {
    let kind = if d.kind == DofKind::Actuated { "actuated" } else { "elastic" };
    let mut s = format!("{{axis: {}, kind: {kind}, stiffness: {}, damping: {}", d.axis, spring(&d.spring), number(d.damping));
    if let Some(inertia) = d.motor_inertia {
        s += &format!(", motor: {{inertia: {}", number(inertia));
        for (key, limit) in [("torque_limit", d.motor_limits.torque), ("speed_limit", d.motor_limits.speed)] {
            if let Some(v) = limit {
                s += &format!(", {key}: {}", number(v));
            }
        }
        s += "}";
    }
    s + "}"
}

fn body(out: &mut String, b: &Body, comment: &str) {
    let inertia: Vec<String> = INERTIA_KEYS.iter().zip(b.inertia).filter(|(_, v)| *v != 0.0).map(|(k, v)| format!("{k}: {}", number(v))).collect();
    let _ = writeln!(out, "  - name: {}  # {comment}", b.name);
    let _ = writeln!(out, "    mass: {}\n    com: {}\n    inertia: {{{}}}", number(b.mass), vector(&b.com), inertia.join(", "));
    if b.orientation.iter().any(|&a| a != 0.0) {
        let _ = writeln!(out, "    orientation: {}", vector(&b.orientation));
    }
    let _ = writeln!(out, "    length: {}", vector(&b.length));
    if b.joint.is_empty() {
        let _ = writeln!(out, "    joint: []");
    } else {
        let _ = writeln!(out, "    joint:");
        for d in &b.joint {
            let _ = writeln!(out, "      - {}", dof(d));
        }
    }
}

/// The spec's text: `header` as comment lines, then each body with its comment.
pub fn spec_text(spec: &RobotSpec, header: &[String], comments: &[String]) -> String {
    let mut out: String = header.iter().map(|line| format!("# {line}\n")).collect();
    let _ = writeln!(out, "name: {}\ngravity: {}\nbodies:", spec.name, vector(&spec.gravity));
    for (b, comment) in spec.bodies.iter().zip(comments) {
        body(&mut out, b, comment);
    }
    let _ = writeln!(out, "tool:\n  body: {}\n  offset: {}\n  outputs: [{}]", spec.tool_body, vector(&spec.tool_offset), spec.outputs.join(", "));
    out
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_keep_a_point() {
        assert_eq!(number(1e-5), "1.0e-5");
        assert_eq!(number(2.5e-7), "2.5e-7");
        assert_eq!(number(100.0), "100.0");
        assert_eq!(number(-0.089159), "-0.089159");
        assert_eq!(number(1e20), "1.0e20");
        assert_eq!(number(-0.0), "0.0");
    }
}
