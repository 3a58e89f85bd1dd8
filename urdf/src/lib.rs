//! URDF import: a robot description plus an elasticity overlay to a flexdae
//! robot spec (`flexdae import-urdf`).
//!
//! The URDF gives the bodies (links: mass, centre of mass, inertia), the joint
//! frames (origins with their fixed `rpy` turns, which become the spec's
//! `orientation`) and the joint axes. The overlay ([`overlay`]) gives what a
//! URDF does not: which joints are actuated and through which gearbox
//! spring, damper and motor, which are passive springs or locked, the elastic
//! DOFs each joint adds, gravity, and the tool with its outputs. The chain
//! from base to tool becomes the spec's bodies ([`chain`]); the result is
//! checked by the spec's own loader before it is returned.

#![deny(missing_docs)]

pub mod chain;
pub mod description;
pub mod frames;
pub mod overlay;
mod write;

use chain::{Converter, Tree, spec_name};
use flexdae_spec::RobotSpec;
use nalgebra::{Matrix3, Vector3};
use std::fmt;
use std::path::Path;

/// The largest URDF read (those of maintained description packages are below 100 kB).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Why an import failed: every problem, each naming its file and its joint, link or field.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportError {
    /// One line per problem, starting with the file it is in.
    pub problems: Vec<String>,
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.problems.join("\n"))
    }
}

impl std::error::Error for ImportError {}

/// A spec made from a URDF.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The spec, as loaded back from its text.
    pub spec: RobotSpec,
    /// The spec's YAML text.
    pub text: String,
    /// What the import did that a user should know (welded links, turned frames).
    pub notes: Vec<String>,
}

fn in_file(file: &str, problems: Vec<String>) -> ImportError {
    ImportError { problems: problems.into_iter().map(|p| format!("{file}: {p}")).collect() }
}

/// Convert URDF text and overlay text; the names are the files', for messages.
pub fn convert(urdf: &str, urdf_name: &str, overlay_text: &str, overlay_name: &str) -> Result<Imported, ImportError> {
    let robot = description::parse(urdf).map_err(|problems| in_file(urdf_name, problems))?;
    let overlay = overlay::parse(overlay_text, overlay_name).map_err(|e| in_file(overlay_name, e.problems))?;
    let mut urdf_problems = Vec::new();
    let tree = Tree::new(&robot, &mut urdf_problems);
    if !urdf_problems.is_empty() {
        return Err(in_file(urdf_name, urdf_problems));
    }
    let roots = tree.roots();
    let base = match (&overlay.base, roots.as_slice()) {
        (Some(base), _) => base.clone(),
        (None, [root]) => (*root).to_owned(),
        (None, _) => {
            return Err(in_file(
                overlay_name,
                vec![format!("base: missing, and the URDF has {} root links ({}): name the base link", roots.len(), roots.join(", "))],
            ));
        }
    };
    let mut converter = Converter::new(&tree, &overlay);
    let known: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
    for role in &overlay.joints {
        if !known.contains(&role.joint.as_str()) {
            converter.problems.push(format!("joints.{}: no joint of that name in {urdf_name}", role.joint));
        }
    }
    let built = converter.bodies(&base);
    for role in overlay.joints.iter().filter(|r| known.contains(&r.joint.as_str()) && !converter.used.contains(&r.joint)) {
        converter.problems.push(format!("joints.{}: neither between the base and the tool nor below a link between them: nothing reads it", role.joint));
    }
    if !(converter.problems.is_empty() && converter.urdf_problems.is_empty()) {
        let mut error = in_file(urdf_name, converter.urdf_problems);
        error.problems.extend(in_file(overlay_name, converter.problems).problems);
        return Err(error);
    }
    let Some((mut bodies, mut comments, tool_turn)) = built else { return Err(in_file(overlay_name, vec!["the chain could not be built".into()])) };
    let tool_offset = place_tool(&overlay.tool, &mut bodies, &mut comments, &tool_turn);
    let spec = RobotSpec {
        name: spec_name(overlay.name.as_deref().unwrap_or(&robot.name)).to_lowercase(),
        gravity: overlay.gravity,
        tool_body: bodies.last().map(|b| b.name.clone()).unwrap_or_default(),
        tool_offset,
        outputs: overlay.tool.outputs.clone(),
        bodies,
        warnings: Vec::new(),
    };
    let file = |name: &str| Path::new(name).file_name().map_or_else(|| name.to_owned(), |f| f.to_string_lossy().into_owned());
    let header = [
        format!("Imported by `flexdae import-urdf` from {} (robot '{}')", file(urdf_name), robot.name),
        format!("with the elasticity overlay {}. Regenerate rather than edit.", file(overlay_name)),
        "Each body is a URDF link in its URDF frame (turned where its joint axis is".into(),
        "not +x, +y or +z); `orientation` is the joint origin's rpy.".into(),
    ];
    let text = write::spec_text(&spec, &header, &comments);
    let spec = flexdae_spec::parse(&text, "the imported spec").map_err(|e| in_file(overlay_name, e.problems))?;
    Ok(Imported { spec, text, notes: converter.notes })
}

/// The tool offset, in the frame of the spec's last body. The outputs'
/// angles are those of the tool link's URDF frame, turned by
/// `tool.orientation` if given: where the spec's frame of that link differs
/// (a turn, or a link frame turned onto its joint axis), the last body is a
/// new massless one at the tool point in that frame.
fn place_tool(tool: &overlay::Tool, bodies: &mut Vec<flexdae_spec::Body>, comments: &mut Vec<String>, link_turn: &Matrix3<f64>) -> [f64; 3] {
    let offset = (link_turn.transpose() * Vector3::from(tool.offset)).into();
    let frame = link_turn.transpose() * tool.orientation.map_or_else(Matrix3::identity, frames::from_rpy);
    let Some(link) = bodies.last_mut().filter(|_| frame != Matrix3::identity()) else { return offset };
    link.length = offset;
    bodies.push(flexdae_spec::Body {
        name: "tool_frame".into(),
        mass: 0.0,
        com: [0.0; 3],
        inertia: [0.0; 6],
        length: [0.0; 3],
        orientation: tool.orientation.filter(|_| *link_turn == Matrix3::identity()).unwrap_or_else(|| frames::to_rpy(&frame)),
        joint: Vec::new(),
    });
    comments.push(format!("the outputs' frame: link {}'s URDF frame, turned by tool.orientation if given", tool.link));
    [0.0; 3]
}

fn read(path: &Path, limit: u64) -> Result<String, ImportError> {
    let name = path.display().to_string();
    let size = std::fs::metadata(path).map_err(|e| in_file(&name, vec![format!("cannot read file: {e}")]))?.len();
    if size > limit {
        return Err(in_file(&name, vec![format!("file of {size} bytes, more than the {limit} read")]));
    }
    let bytes = std::fs::read(path).map_err(|e| in_file(&name, vec![format!("cannot read file: {e}")]))?;
    String::from_utf8(bytes).map_err(|_| in_file(&name, vec!["not UTF-8 text".into()]))
}

/// Import the URDF file `urdf` with the overlay file `overlay`.
pub fn import(urdf: &Path, overlay: &Path) -> Result<Imported, ImportError> {
    let urdf_text = read(urdf, MAX_URDF_BYTES)?;
    let overlay_text = read(overlay, flexdae_spec::MAX_SPEC_BYTES)?;
    convert(&urdf_text, &urdf.display().to_string(), &overlay_text, &overlay.display().to_string())
}
