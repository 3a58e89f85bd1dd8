//! `flexdae-emit IR.json --out DIR`: write the robot crate `DIR/<name>/` from a
//! model IR, then rewrite the registry crate `DIR/all-robots/` from every
//! `DIR/*/robot.json`. Files are written to a temporary folder and moved into
//! place, so a failure leaves the previous crate as it was.
//!
//! `flexdae-emit --c-api generated/<name> --out DIR`: the robot's C library
//! crate and header ([`c_api`]).
//!
//! `flexdae-emit --remove NAME --out DIR`: remove the robot crate `DIR/NAME/`
//! and rewrite the registry without it (a folder deleted by hand leaves the
//! registry naming a crate that is gone, and no cargo command then runs).
//!
//! `flexdae-emit --spec SPEC.yaml [--display NAME]`: the spec validated, as
//! canonical JSON for the Python stage ([`spec_json`]); its problems on
//! stderr, `NAME: field.path: what`, and exit code 2.

mod c_api;
mod ir;
mod robot_crate;
mod spec_json;
mod straight_line;

use robot_crate::{Entry, REGISTRY_DIR};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn usage() -> String {
    "usage: flexdae-emit IR.json --out DIR, flexdae-emit --c-api generated/<name> --out DIR, flexdae-emit --remove NAME --out DIR, or flexdae-emit --spec SPEC.yaml [--display NAME]".to_owned()
}

/// What to write.
enum Job {
    /// A robot crate from its IR.
    Robot { ir: PathBuf, out: PathBuf },
    /// The C library of a generated robot crate.
    CLibrary { robot: PathBuf, out: PathBuf },
    /// A robot crate removed, and the registry rewritten without it.
    Remove { name: String, out: PathBuf },
    /// A spec, validated, as canonical JSON; `display` names it in messages.
    Spec { path: PathBuf, display: Option<String> },
}

fn parse_args() -> Result<Job, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [c, robot, flag, out] if c == "--c-api" && flag == "--out" => Ok(Job::CLibrary { robot: robot.into(), out: out.into() }),
        [r, name, flag, out] if r == "--remove" && flag == "--out" => Ok(Job::Remove { name: name.clone(), out: out.into() }),
        [ir, flag, out] if flag == "--out" => Ok(Job::Robot { ir: ir.into(), out: out.into() }),
        [s, path] if s == "--spec" => Ok(Job::Spec { path: path.into(), display: None }),
        [s, path, d, display] if s == "--spec" && d == "--display" => Ok(Job::Spec { path: path.into(), display: Some(display.clone()) }),
        _ => Err(usage()),
    }
}

/// Write the C library crate and header of the robot crate `robot` into `out`.
fn c_library(robot: &Path, out: &Path) -> Result<(), String> {
    let entry_path = robot.join("robot.json");
    let text = fs::read_to_string(&entry_path).map_err(|e| format!("{}: {e} (a folder of generated/ has it)", entry_path.display()))?;
    let entry: Entry = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", entry_path.display()))?;
    let robot = fs::canonicalize(robot).map_err(|e| format!("{}: {e}", robot.display()))?;
    let repo = robot.parent().and_then(Path::parent).ok_or("the robot folder must be generated/<name> of the repository")?;
    fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    write_crate(&out.join("crate"), &c_api::crate_files(&entry, repo)?)?;
    let header = c_api::header(&entry, &out.join("crate/src/lib.rs"), repo)?;
    write_crate(&out.join("include"), &[(&format!("flexdae_{}.h", entry.name), header)])?;
    println!("{}: wrote the C library crate {}/crate and include/flexdae_{}.h", entry.name, out.display(), entry.name);
    Ok(())
}

/// Replace folder `target` by the files `files` (relative path, contents).
fn write_crate(target: &Path, files: &[(&str, String)]) -> Result<(), String> {
    let parent = target.parent().ok_or("target has no parent folder")?;
    let name = target.file_name().ok_or("target has no name")?.to_string_lossy();
    let staging = parent.join(format!(".{name}.staging"));
    let old = parent.join(format!(".{name}.old"));
    let io = |what: &str, p: &Path, e: std::io::Error| format!("{what} {}: {e}", p.display());
    for stale in [&staging, &old] {
        if stale.exists() {
            fs::remove_dir_all(stale).map_err(|e| io("cannot remove", stale, e))?;
        }
    }
    for (rel, contents) in files {
        let path = staging.join(rel);
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir).map_err(|e| io("cannot create", dir, e))?;
        }
        fs::write(&path, contents).map_err(|e| io("cannot write", &path, e))?;
    }
    if target.exists() {
        fs::rename(target, &old).map_err(|e| io("cannot move", target, e))?;
    }
    fs::rename(&staging, target).map_err(|e| io("cannot move", &staging, e))?;
    if old.exists() {
        fs::remove_dir_all(&old).map_err(|e| io("cannot remove", &old, e))?;
    }
    Ok(())
}

fn registry_entries(out: &Path) -> Result<Vec<Entry>, String> {
    let mut entries = Vec::new();
    let dir = fs::read_dir(out).map_err(|e| format!("cannot list {}: {e}", out.display()))?;
    for item in dir {
        let path = item.map_err(|e| e.to_string())?.path().join("robot.json");
        if path.is_file() {
            let text = fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            entries.push(serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?);
        }
    }
    entries.sort_by(|a: &Entry, b: &Entry| a.name.cmp(&b.name));
    Ok(entries)
}

/// Rewrite the registry crate `out/all-robots/` from every `out/*/robot.json`;
/// its entries.
fn write_registry(out: &Path) -> Result<Vec<Entry>, String> {
    let entries = registry_entries(out)?;
    let registry = [("Cargo.toml", robot_crate::registry_cargo_toml(&entries)), ("src/lib.rs", robot_crate::registry_lib_rs(&entries)?)];
    write_crate(&out.join(REGISTRY_DIR), &registry)?;
    Ok(entries)
}

/// Remove the robot crate `out/<name>/` and rewrite the registry without it.
fn remove(name: &str, out: &Path) -> Result<(), String> {
    let folder = out.join(name);
    let plain = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !plain || !folder.join("robot.json").is_file() {
        return Err(format!("{}: not a generated robot crate (no robot.json there)", folder.display()));
    }
    fs::remove_dir_all(&folder).map_err(|e| format!("cannot remove {}: {e}", folder.display()))?;
    let entries = write_registry(out)?;
    println!("{name}: removed {}, registry of {} robots", folder.display(), entries.len());
    Ok(())
}

fn run() -> Result<(), String> {
    let (ir_path, out) = match parse_args()? {
        Job::Robot { ir, out } => (ir, out),
        Job::CLibrary { robot, out } => return c_library(&robot, &out),
        Job::Remove { name, out } => return remove(&name, &out),
        Job::Spec { .. } => return Err(usage()),
    };
    let text = fs::read_to_string(&ir_path).map_err(|e| format!("{}: {e}", ir_path.display()))?;
    let doc: ir::Document = serde_json::from_str(&text).map_err(|e| format!("{}: not a model IR: {e}", ir_path.display()))?;
    if doc.format != ir::FORMAT {
        return Err(format!("{}: format '{}', expected '{}'", ir_path.display(), doc.format, ir::FORMAT));
    }
    let robot = &doc.robot;
    let files = [
        ("Cargo.toml", robot_crate::cargo_toml(robot)),
        ("robot.json", robot_crate::registry_entry(robot)),
        ("src/lib.rs", robot_crate::lib_rs(&doc)?),
        ("src/functions.rs", robot_crate::functions_rs(&doc)?),
    ];
    fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    write_crate(&out.join(&robot.name), &files)?;

    let entries = write_registry(&out)?;
    let lines: usize = files.iter().map(|(_, f)| f.lines().count()).sum();
    println!("{}: wrote {}/{} ({lines} lines, {} functions), registry of {} robots", robot.name, out.display(), robot.name, doc.functions.len(), entries.len());
    Ok(())
}

/// Print the canonical JSON of the spec at `path`; a spec that fails
/// validation prints its problems and exits with 2.
fn spec(path: &Path, display: Option<&str>) -> ExitCode {
    match flexdae_spec::load(path) {
        Ok(spec) => {
            println!("{}", spec_json::canonical(&spec));
            ExitCode::SUCCESS
        }
        Err(e) => {
            let source = display.map_or(e.source, str::to_owned);
            eprintln!("{}", flexdae_spec::SpecError { source, problems: e.problems });
            ExitCode::from(2)
        }
    }
}

fn main() -> ExitCode {
    if let Ok(Job::Spec { path, display }) = parse_args() {
        return spec(&path, display.as_deref());
    }
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("flexdae-emit: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scratch folder holding copies of two generated robots' entries.
    fn two_robots(tag: &str) -> PathBuf {
        let out = std::env::temp_dir().join(format!("flexdae-emit-{tag}-{}", std::process::id()));
        let generated = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../generated");
        for name in ["planar5dof", "spatial3r"] {
            fs::create_dir_all(out.join(name)).unwrap();
            fs::copy(generated.join(name).join("robot.json"), out.join(name).join("robot.json")).unwrap();
        }
        write_registry(&out).unwrap();
        out
    }

    #[test]
    fn a_removed_robot_is_gone_from_the_folder_and_the_registry() {
        let out = two_robots("remove");
        remove("spatial3r", &out).unwrap();
        assert!(!out.join("spatial3r").exists() && out.join("planar5dof/robot.json").is_file());
        let registry = fs::read_to_string(out.join(REGISTRY_DIR).join("Cargo.toml")).unwrap();
        assert!(registry.contains("planar5dof") && !registry.contains("spatial3r"), "{registry}");
        fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn only_a_robot_crate_is_removed() {
        let out = two_robots("refuse");
        for name in ["all-robots", "../planar5dof", "missing", ""] {
            let refused = remove(name, &out).unwrap_err();
            assert!(refused.contains("not a generated robot crate"), "{name}: {refused}");
        }
        assert!(out.join("planar5dof/robot.json").is_file() && out.join(REGISTRY_DIR).join("Cargo.toml").is_file());
        fs::remove_dir_all(&out).unwrap();
    }
}
