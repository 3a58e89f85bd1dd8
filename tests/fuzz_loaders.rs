//! Property tests of the Rust loaders on malformed input (cargo-fuzz needs a
//! nightly toolchain; these run on stable, a bounded number of cases in the
//! test run): every robot spec and experiment file of the repository, a
//! reference CSV, an `eval` states file, and a URDF with its elasticity
//! overlay, cut, spliced, duplicated and sprinkled with YAML's, JSON's, XML's
//! and CSV's punctuation. The loaders
//! must answer each with a value or an error whose every problem names
//! something, never a panic, and quickly. A failing case is kept by proptest
//! in `proptest-regressions/` and replayed first from then on. More cases:
//! `PROPTEST_CASES=100000 cargo test -p flexdae-tests --test fuzz_loaders`.

use flexdae_sim::error::SimError;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn texts(dir: &str) -> Vec<String> {
    let mut files: Vec<PathBuf> =
        std::fs::read_dir(repo().join(dir)).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|x| x == "yaml")).collect();
    files.sort();
    files.iter().map(|p| std::fs::read_to_string(p).unwrap()).collect()
}

/// One edit of a text, at a fraction of its length.
#[derive(Debug, Clone)]
enum Edit {
    Delete { at: f64, len: usize },
    Insert { at: f64, what: String },
    DuplicateLine { at: f64 },
    SwapLines { a: f64, b: f64 },
    Truncate { at: f64 },
}

fn edit() -> impl Strategy<Value = Edit> {
    let piece = prop::sample::select(vec![
        "[", "]", "{", "}", ":", ": ", "- ", "&a ", "*a", "'", "\"", "#", "\n", "\t", "  ", ",", "-1e308", ".nan", "~", "!!str ", "\u{ff}", "0x", "1e999",
        "---\n", "<", ">", "/>", "</link>", "=\"", "&amp;", "null", "true",
    ]);
    prop_oneof![
        (0.0..1.0f64, 1usize..40).prop_map(|(at, len)| Edit::Delete { at, len }),
        (0.0..1.0f64, prop::collection::vec(piece, 1..4)).prop_map(|(at, p)| Edit::Insert { at, what: p.concat() }),
        (0.0..1.0f64).prop_map(|at| Edit::DuplicateLine { at }),
        (0.0..1.0f64, 0.0..1.0f64).prop_map(|(a, b)| Edit::SwapLines { a, b }),
        (0.0..1.0f64).prop_map(|at| Edit::Truncate { at }),
    ]
}

/// The line at fraction `at` of `n`, if there is one.
fn pick(n: usize, at: f64) -> Option<usize> {
    (n > 0).then(|| ((n as f64 * at) as usize).min(n - 1))
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_owned();
    let index = |s: &str, at: f64| {
        let mut i = ((s.len() as f64) * at) as usize;
        while !s.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    for e in edits {
        match e {
            Edit::Delete { at, len } => {
                let start = index(&s, *at);
                let mut end = (start + len).min(s.len());
                while !s.is_char_boundary(end) {
                    end -= 1;
                }
                s.replace_range(start..end, "");
            }
            Edit::Insert { at, what } => s.insert_str(index(&s, *at), what),
            Edit::DuplicateLine { at } => {
                let mut lines: Vec<&str> = s.lines().collect();
                if let Some(k) = pick(lines.len(), *at) {
                    lines.insert(k, lines[k]);
                    s = lines.join("\n");
                }
            }
            Edit::SwapLines { a, b } => {
                let mut lines: Vec<&str> = s.lines().collect();
                if let (Some(i), Some(j)) = (pick(lines.len(), *a), pick(lines.len(), *b)) {
                    lines.swap(i, j);
                    s = lines.join("\n");
                }
            }
            Edit::Truncate { at } => {
                let i = index(&s, *at);
                s.truncate(i);
            }
        }
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(512), ..ProptestConfig::default() })]

    #[test]
    fn a_mangled_spec_is_parsed_or_refused_without_panic(which in 0usize..16, edits in prop::collection::vec(edit(), 1..8)) {
        let specs = texts("robot-specs");
        let text = apply(&specs[which % specs.len()], &edits);
        let started = Instant::now();
        match flexdae_spec::parse(&text, "mangled.yaml") {
            Ok(spec) => prop_assert!(!spec.bodies.is_empty()),
            Err(e) => prop_assert!(!e.problems.is_empty() && e.problems.iter().all(|p| !p.trim().is_empty()), "{e:?}"),
        }
        prop_assert!(started.elapsed() < Duration::from_secs(2), "took {:?}", started.elapsed());
    }

    #[test]
    fn a_mangled_experiment_file_is_read_or_refused_without_panic(which in 0usize..4, edits in prop::collection::vec(edit(), 1..8)) {
        // the robot paths made absolute, so that the mangled file can live anywhere
        let robots = format!("{}/", repo().join("robot-specs").display());
        let experiments: Vec<String> = texts("experiments").iter().map(|t| t.replace("../robot-specs/", &robots)).collect();
        let text = apply(&experiments[which % experiments.len()], &edits);
        let path = std::env::temp_dir().join(format!("flexdae-fuzz-{}.yaml", std::process::id()));
        std::fs::write(&path, &text).unwrap();
        let started = Instant::now();
        let paper = flexdae_sim::experiment::Experiment::load(&path).map(|_| ());
        let industrial = flexdae_sim::inversion_experiment::InversionExperiment::load(&path).map(|_| ());
        std::fs::remove_file(&path).unwrap();
        for result in [paper, industrial] {
            if let Err(e) = result {
                // an experiment file's problem is the file's, and names it
                prop_assert!(matches!(&e, SimError::Input { file, .. } if *file == path.display().to_string()), "{e}");
            }
        }
        prop_assert!(started.elapsed() < Duration::from_secs(2), "took {:?}", started.elapsed());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(512), ..ProptestConfig::default() })]

    #[test]
    fn a_mangled_reference_is_read_or_refused_without_panic(edits in prop::collection::vec(edit(), 1..8)) {
        let info = &flexdae_planar5dof::INFO;
        let rows: String = (0..40).map(|k| format!("{},{},{}\n", k as f64 * 0.001, 2.1 + 1e-4 * k as f64, -0.35)).collect();
        let text = apply(&format!("t,z1,z2\n{rows}"), &edits);
        let path = std::env::temp_dir().join(format!("flexdae-fuzz-{}.csv", std::process::id()));
        std::fs::write(&path, &text).unwrap();
        let result = flexdae_sim::reference::read_reference(&path, info, 0.001);
        std::fs::remove_file(&path).unwrap();
        match result {
            Ok(r) => prop_assert!(r.z.len() >= 2 && r.z.iter().all(|row| row.len() == 2 && row.iter().all(|v| v.is_finite()))),
            Err(e) => prop_assert!(matches!(&e, SimError::Input { file, .. } if *file == path.display().to_string()), "{e}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(512), ..ProptestConfig::default() })]

    #[test]
    fn a_mangled_states_file_is_read_or_refused_without_panic(edits in prop::collection::vec(edit(), 1..8)) {
        let info = &flexdae_planar5dof::INFO;
        let state = r#"{"q_a": [0.1, 0.3, -0.2], "q_m": [0.1, 0.3], "v_a": [0.5, -0.2, 0.1], "v_m": [0.4, 0.0], "a_a": [1.0, 2.0, 3.0]}"#;
        let text = apply(&format!("{{\"states\": [\n{state},\n{state}\n]}}\n"), &edits);
        match flexdae::eval::parse_states(&text, "mangled.json", info) {
            Ok(states) => prop_assert!(states.iter().all(|s| s.q_a.len() == 3 && s.q_m.len() == 2 && s.a_a.iter().all(|v| v.is_finite()))),
            Err(e) => prop_assert!(e.lines().all(|l| l.starts_with("mangled.json: ")), "{e}"),
        }
    }

    #[test]
    fn a_mangled_urdf_or_overlay_is_imported_or_refused_without_panic(mangle_urdf: bool, edits in prop::collection::vec(edit(), 1..8)) {
        let read = |p: &str| std::fs::read_to_string(repo().join(p)).unwrap();
        let (mut urdf, mut overlay) = (read("tests/urdf/oddities.urdf"), read("tests/urdf/oddities.overlay.yaml"));
        if mangle_urdf { urdf = apply(&urdf, &edits) } else { overlay = apply(&overlay, &edits) }
        let started = Instant::now();
        match flexdae_urdf::convert(&urdf, "odd.urdf", &overlay, "odd.yaml") {
            Ok(imported) => prop_assert!(!imported.spec.bodies.is_empty() && imported.text.contains("bodies:")),
            Err(e) => prop_assert!(
                !e.problems.is_empty() && e.problems.iter().all(|p| p.starts_with("odd.urdf: ") || p.starts_with("odd.yaml: ")),
                "{e}"
            ),
        }
        prop_assert!(started.elapsed() < Duration::from_secs(2), "took {:?}", started.elapsed());
    }
}
