//! `flexdae-emit --spec SPEC.yaml [--display NAME]`: the robot spec as the
//! code generator's Python stage reads it. Specs have one validator, the
//! Rust loader `flexdae-spec` (the one the command line and the libraries
//! use at run time); this writes what it accepted as canonical JSON, with the
//! parameter list and the structure text, so that the Python stage neither
//! parses YAML nor repeats a rule.

use flexdae_spec::{DofKind, RobotSpec};
use serde_json::{Value, json};

/// The spec as canonical JSON: every value, the parameters in canonical
/// order, the structure text and the warnings.
pub fn canonical(spec: &RobotSpec) -> Value {
    let bodies: Vec<Value> = spec
        .bodies
        .iter()
        .map(|b| {
            let joint: Vec<Value> = b
                .joint
                .iter()
                .map(|d| {
                    json!({
                        "axis": d.axis,
                        "kind": if d.kind == DofKind::Actuated { "actuated" } else { "elastic" },
                        "law": d.spring.law(),
                        "coefficients": d.spring.coefficients(),
                        "damping": d.damping,
                        "motor_inertia": d.motor_inertia,
                    })
                })
                .collect();
            json!({"name": b.name, "mass": b.mass, "com": b.com, "inertia": b.inertia, "length": b.length, "orientation": b.orientation, "joint": joint})
        })
        .collect();
    json!({
        "name": spec.name,
        "gravity": spec.gravity,
        "bodies": bodies,
        "tool_body": spec.tool_body,
        "tool_offset": spec.tool_offset,
        "outputs": spec.outputs,
        "parameters": spec.parameters(),
        "structure": spec.structure(),
        "warnings": spec.warnings,
    })
}
