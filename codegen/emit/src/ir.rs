//! The model IR written by the Python stage (`codegen/flexdae_codegen/ir.py`).

use serde::Deserialize;

/// Format tag this emitter reads.
pub const FORMAT: &str = "flexdae-ir/1";

/// A whole IR document.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Document {
    /// Format tag, [`FORMAT`].
    pub format: String,
    /// Robot metadata.
    pub robot: Robot,
    /// Straight-line functions.
    pub functions: Vec<Function>,
}

/// Robot metadata.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robot {
    pub name: String,
    pub spec_file: String,
    pub spec_sha256: String,
    pub structure: String,
    pub bodies: Vec<String>,
    pub dofs: Vec<String>,
    pub motors: Vec<String>,
    pub outputs: Vec<String>,
    pub linear_gearboxes: bool,
    pub parameter_names: Vec<String>,
    pub parameter_values: Vec<f64>,
}

/// One function: dense vector inputs, sparse matrix outputs.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Function {
    pub name: String,
    pub doc: String,
    pub inputs: Vec<Input>,
    pub outputs: Vec<Output>,
    pub work_size: usize,
    pub instructions: Vec<Vec<serde_json::Value>>,
}

/// A dense vector input.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Input {
    pub name: String,
    pub size: usize,
}

/// A matrix output with its structural non-zeros `[row, col]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    pub name: String,
    pub rows: usize,
    pub cols: usize,
    pub nonzeros: Vec<[usize; 2]>,
}

/// One decoded instruction.
#[derive(Debug, Clone, PartialEq)]
pub enum Instruction {
    /// `w := input[i][k]`.
    Input { w: usize, input: usize, element: usize },
    /// `w := value`.
    Const { w: usize, value: f64 },
    /// `output[i].nonzero[k] := w`.
    Output { output: usize, nonzero: usize, w: usize },
    /// `w := op(a)`.
    Unary { op: String, w: usize, a: usize },
    /// `w := op(a, b)`.
    Binary { op: String, w: usize, a: usize, b: usize },
}

impl Function {
    /// The instruction list, decoded and checked against the declared shapes.
    pub fn decode(&self) -> Result<Vec<Instruction>, String> {
        self.instructions
            .iter()
            .enumerate()
            .map(|(k, raw)| self.decode_one(raw).map_err(|e| format!("{}: instruction {k}: {e}", self.name)))
            .collect()
    }

    fn decode_one(&self, raw: &[serde_json::Value]) -> Result<Instruction, String> {
        let op = raw.first().and_then(|v| v.as_str()).ok_or("no operation name")?;
        let int = |i: usize| -> Result<usize, String> {
            raw.get(i)
                .and_then(|v| v.as_u64())
                .map(|v| v as usize)
                .ok_or_else(|| format!("operand {i} of '{op}' is not an index"))
        };
        let slot = |i: usize| -> Result<usize, String> {
            let w = int(i)?;
            if w < self.work_size {
                Ok(w)
            } else {
                Err(format!("work slot {w} out of range {}", self.work_size))
            }
        };
        let instruction = match (op, raw.len()) {
            ("input", 4) => {
                let (input, element) = (int(2)?, int(3)?);
                match self.inputs.get(input) {
                    Some(i) if element < i.size => Instruction::Input { w: slot(1)?, input, element },
                    _ => return Err(format!("input {input}[{element}] out of range")),
                }
            }
            ("output", 4) => {
                let (output, nonzero) = (int(1)?, int(2)?);
                match self.outputs.get(output) {
                    Some(o) if nonzero < o.nonzeros.len() => {
                        Instruction::Output { output, nonzero, w: slot(3)? }
                    }
                    _ => return Err(format!("output {output} non-zero {nonzero} out of range")),
                }
            }
            ("const", 3) => {
                let value = raw[2].as_f64().ok_or("constant is not a number")?;
                if !value.is_finite() {
                    return Err(format!("constant {value} is not finite"));
                }
                Instruction::Const { w: slot(1)?, value }
            }
            (_, 3) => Instruction::Unary { op: op.to_owned(), w: slot(1)?, a: slot(2)? },
            (_, 4) => Instruction::Binary { op: op.to_owned(), w: slot(1)?, a: slot(2)?, b: slot(3)? },
            _ => return Err(format!("malformed instruction {raw:?}")),
        };
        Ok(instruction)
    }
}
