//! Finding the generated model for a spec.

use flexdae_model::RobotInfo;
use flexdae_spec::RobotSpec;
use std::path::Path;

/// A spec, the generated robot with its structure, and the spec's parameter vector.
pub struct Resolved {
    pub spec: RobotSpec,
    pub info: &'static RobotInfo,
    pub parameters: Vec<f64>,
}

/// Load `path` and find the generated robot with the same structure.
pub fn resolve(path: &Path) -> Result<Resolved, String> {
    let spec = flexdae_spec::load(path).map_err(|e| e.to_string())?;
    let info = flexdae_robots::find_by_structure(&spec.structure()).ok_or_else(|| {
        let known: Vec<&str> = flexdae_robots::ROBOTS.iter().map(|r| r.name).collect();
        format!(
            "{}: no generated model has this spec's structure (generated: {}); \
             generate one with: make generate ROBOT={}",
            path.display(),
            if known.is_empty() { "none".to_owned() } else { known.join(", ") },
            path.display()
        )
    })?;
    let parameters = spec
        .parameter_vector(info.parameter_names)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Resolved { spec, info, parameters })
}

impl Resolved {
    /// Run `visitor` on the generated model with the spec's parameters.
    pub fn visit<T, V: flexdae_robots::RobotVisitor<Output = Result<T, String>>>(&self, visitor: V) -> Result<T, String> {
        flexdae_robots::visit(self.info.name, &self.parameters, visitor)
            .ok_or_else(|| format!("robot {} is listed but not in the registry", self.info.name))?
            .map_err(|e| format!("{}: {e}", self.spec.name))?
    }
}
