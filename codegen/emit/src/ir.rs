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
    Unary { op: UnaryOp, w: usize, a: usize },
    /// `w := op(a, b)`.
    Binary { op: BinaryOp, w: usize, a: usize, b: usize },
}

/// A one-operand operation, by its IR name in lower case (`codegen/flexdae_codegen/ir.py`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UnaryOp {
    Assign,
    Neg,
    Sq,
    Twice,
    Inv,
    Abs,
    Sqrt,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Exp,
    Log,
    Sinh,
    Cosh,
    Tanh,
}

/// A two-operand operation, by its IR name in lower case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Atan2,
    Min,
    Max,
    Hypot,
    Copysign,
}

/// The operation named `op`, or which kind of operation is not supported.
fn operation<T: serde::de::DeserializeOwned>(op: &str, kind: &str) -> Result<T, String> {
    T::deserialize(serde::de::value::StrDeserializer::<serde::de::value::Error>::new(op)).map_err(|_| format!("unsupported {kind} operation '{op}'"))
}

impl Function {
    /// The instruction list, decoded and checked against the declared shapes.
    pub fn decode(&self) -> Result<Vec<Instruction>, String> {
        self.instructions.iter().enumerate().map(|(k, raw)| self.decode_one(raw).map_err(|e| format!("{}: instruction {k}: {e}", self.name))).collect()
    }

    fn decode_one(&self, raw: &[serde_json::Value]) -> Result<Instruction, String> {
        let op = raw.first().and_then(|v| v.as_str()).ok_or("no operation name")?;
        let int = |i: usize| -> Result<usize, String> {
            raw.get(i).and_then(|v| v.as_u64()).map(|v| v as usize).ok_or_else(|| format!("operand {i} of '{op}' is not an index"))
        };
        let slot = |i: usize| -> Result<usize, String> {
            let w = int(i)?;
            if w < self.work_size { Ok(w) } else { Err(format!("work slot {w} out of range {}", self.work_size)) }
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
                    Some(o) if nonzero < o.nonzeros.len() => Instruction::Output { output, nonzero, w: slot(3)? },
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
            (_, 3) => Instruction::Unary { op: operation(op, "unary")?, w: slot(1)?, a: slot(2)? },
            (_, 4) => Instruction::Binary { op: operation(op, "binary")?, w: slot(1)?, a: slot(2)?, b: slot(3)? },
            _ => return Err(format!("malformed instruction {raw:?}")),
        };
        Ok(instruction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn function(instructions: Vec<Vec<serde_json::Value>>) -> Function {
        Function { name: "f".into(), doc: String::new(), inputs: Vec::new(), outputs: Vec::new(), work_size: 2, instructions }
    }

    #[test]
    fn operations_decode_to_their_enum_and_an_unknown_one_is_named() {
        let f = function(vec![vec![json!("tanh"), json!(1), json!(0)], vec![json!("copysign"), json!(0), json!(0), json!(1)]]);
        assert_eq!(
            f.decode().unwrap(),
            [Instruction::Unary { op: UnaryOp::Tanh, w: 1, a: 0 }, Instruction::Binary { op: BinaryOp::Copysign, w: 0, a: 0, b: 1 }]
        );
        // CasADi's sign(0) is 0 and Rust's signum(0.0) is 1: not emitted
        let f = function(vec![vec![json!("sign"), json!(1), json!(0)]]);
        assert_eq!(f.decode().unwrap_err(), "f: instruction 0: unsupported unary operation 'sign'");
        let f = function(vec![vec![json!("fmod"), json!(1), json!(0), json!(1)]]);
        assert_eq!(f.decode().unwrap_err(), "f: instruction 0: unsupported binary operation 'fmod'");
    }
}
