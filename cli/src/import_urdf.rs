//! `flexdae import-urdf`: a robot spec from a URDF and an elasticity overlay.

use std::path::Path;

/// What `flexdae import-urdf` was asked.
pub struct Request<'a> {
    /// The robot description.
    pub urdf: &'a Path,
    /// The elasticity overlay (YAML).
    pub elasticity: &'a Path,
    /// Where the spec goes.
    pub out: &'a Path,
}

/// Import, write the spec, and say what was made (the notes on stderr).
pub fn run(request: &Request) -> Result<String, String> {
    let imported = flexdae_urdf::import(request.urdf, request.elasticity).map_err(|e| e.to_string())?;
    std::fs::write(request.out, &imported.text).map_err(|e| format!("{}: cannot write: {e}", request.out.display()))?;
    for note in &imported.notes {
        eprintln!("note: {note}");
    }
    let spec = &imported.spec;
    Ok(format!(
        "{}: robot {}, {} bodies, N = {} arm DOFs, M = {} motors, outputs {}; next: make generate ROBOT={}",
        request.out.display(),
        spec.name,
        spec.bodies.len(),
        spec.n_dofs(),
        spec.n_motors(),
        spec.outputs.join(" "),
        request.out.display()
    ))
}
