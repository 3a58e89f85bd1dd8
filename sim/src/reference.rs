//! Reading a sampled reference, `Z.csv`: a header `t,z1,..,zM` and one row
//! per sample `t_k = k h`. Every problem names the file and the line.

use crate::error::SimError;
use flexdae_model::RobotInfo;
use std::path::Path;

/// The reference as read: sample times and output values, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// `t_k = k h`.
    pub t: Vec<f64>,
    /// `z1..zM` of each sample.
    pub z: Vec<Vec<f64>>,
}

/// The numbers of CSV row `record` (line `line` of the file `source`), all
/// finite, or the error that names the file and the line.
pub fn finite_row(record: Result<csv::StringRecord, csv::Error>, source: &str, line: usize) -> Result<Vec<f64>, SimError> {
    let record = record.map_err(|e| SimError::input(source, format!("line {line}: {e}")))?;
    record
        .iter()
        .map(|v| v.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| SimError::input(source, format!("line {line}: every value must be a finite number")))
}

/// Read `path` for the robot `info` (its outputs are what the header's
/// `z1..zM` stand for), sampled at `h`.
pub fn read_reference(path: &Path, info: &RobotInfo, h: f64) -> Result<Reference, SimError> {
    let source = path.display().to_string();
    let m = info.outputs.len();
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_path(path).map_err(|e| SimError::input(&source, e))?;
    let expected: Vec<String> = std::iter::once("t".to_owned()).chain((1..=m).map(|i| format!("z{i}"))).collect();
    let header: Vec<String> = reader.headers().map_err(|e| SimError::input(&source, e))?.iter().map(str::to_owned).collect();
    if header != expected {
        return Err(SimError::input(
            &source,
            format!("header must be '{}' for the outputs {} of {}, got '{}'", expected.join(","), info.outputs.join(" "), info.name, header.join(",")),
        ));
    }
    let (mut t, mut z) = (Vec::new(), Vec::new());
    for (k, record) in reader.records().enumerate() {
        let (line, values) = (k + 2, finite_row(record, &source, k + 2)?);
        let expected_t = k as f64 * h;
        if (values[0] - expected_t).abs() > 1e-9 * h.max(expected_t) {
            return Err(SimError::input(&source, format!("line {line}: t = {} but sample {k} of h = {h} is at {expected_t}", values[0])));
        }
        t.push(values[0]);
        z.push(values[1..].to_vec());
    }
    if z.len() < 2 {
        return Err(SimError::input(&source, "needs at least two samples"));
    }
    Ok(Reference { t, z })
}
