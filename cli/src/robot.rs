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
    let parameters = spec.parameter_vector(info.parameter_names).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Resolved { spec, info, parameters })
}

/// A parameter file, as `flexdae identify` writes it: `{"parameters":
/// {"rb3.mass": 209.87, ..}, "std": {..}}` (standard deviations optional,
/// checked but not used).
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterFile {
    parameters: std::collections::BTreeMap<String, f64>,
    #[serde(default)]
    std: std::collections::BTreeMap<String, f64>,
}

impl Resolved {
    /// The spec's values with those of the parameter file `path` (JSON)
    /// instead; every name must be one of the robot's parameters.
    pub fn with_parameter_file(mut self, path: Option<&Path>) -> Result<Self, String> {
        let Some(path) = path else { return Ok(self) };
        let source = path.display();
        let text = std::fs::read_to_string(path).map_err(|e| format!("{source}: {e}"))?;
        let file: ParameterFile = serde_json::from_str(&text).map_err(|e| format!("{source}: {e}"))?;
        for (name, value) in &file.parameters {
            let index = self.info.parameter_index(name).ok_or_else(|| {
                format!("{source}: parameters.{name}: {} has no such parameter (it has: {})", self.info.name, self.info.parameter_names.join(", "))
            })?;
            if !value.is_finite() {
                return Err(format!("{source}: parameters.{name}: must be a finite number (got {value})"));
            }
            self.parameters[index] = *value;
        }
        if let Some((name, sigma)) = file.std.iter().find(|(name, sigma)| !(file.parameters.contains_key(*name) && sigma.is_finite() && **sigma >= 0.0)) {
            return Err(format!("{source}: std.{name}: must be a number >= 0 for a parameter of the file (got {sigma})"));
        }
        flexdae_model::check_parameters(self.info, &self.parameters).map_err(|e| format!("{source}: {e}"))?;
        Ok(self)
    }

    /// Run `visitor` on the generated model with the spec's parameters.
    pub fn visit<T, V: flexdae_robots::RobotVisitor<Output = Result<T, String>>>(&self, visitor: V) -> Result<T, String> {
        flexdae_robots::visit(self.info.name, &self.parameters, visitor)
            .ok_or_else(|| format!("robot {} is listed but not in the registry", self.info.name))?
            .map_err(|e| format!("{}: {e}", self.spec.name))?
    }
}
