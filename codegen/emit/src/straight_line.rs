//! One IR function -> one straight-line Rust function.
//!
//! Each CasADi work slot becomes one local variable, declared once at the top
//! and assigned by the instructions (the optimiser turns it into SSA form).
//! One `let` per instruction would nest a debug-info scope per instruction,
//! which overflows LLVM's stack on large models. Outputs are column-major `[[f64; rows]; cols]` arrays, the layout of
//! nalgebra's `ArrayStorage`, written in full (structural zeros included).

use crate::ir::{Function, Instruction};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// A float literal with its sign as a unary minus (a literal token cannot be negative).
pub fn float_literal(value: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(value.abs());
    if value.is_sign_negative() { quote!(-#lit) } else { quote!(#lit) }
}

/// A value read from a work slot: a binding, or a constant inlined at its use.
#[derive(Clone)]
enum Operand {
    Binding(TokenStream),
    Const(f64),
}

impl Operand {
    /// As an operand of an arithmetic operator: negative constants in parentheses.
    fn arithmetic(&self) -> TokenStream {
        match self {
            Self::Binding(t) => t.clone(),
            Self::Const(v) if v.is_sign_negative() => {
                let lit = float_literal(*v);
                quote!((#lit))
            }
            Self::Const(v) => float_literal(*v),
        }
    }

    /// As the receiver of a method call: constants typed and in parentheses.
    fn receiver(&self) -> TokenStream {
        match self {
            Self::Binding(t) => t.clone(),
            Self::Const(v) => {
                let lit = Literal::f64_suffixed(*v);
                quote!((#lit))
            }
        }
    }

    /// As a whole right-hand side.
    fn value(&self) -> TokenStream {
        match self {
            Self::Binding(t) => t.clone(),
            Self::Const(v) => float_literal(*v),
        }
    }
}

fn unary(op: &str, operand: &Operand) -> Result<TokenStream, String> {
    let a = operand.arithmetic();
    let r = operand.receiver();
    Ok(match op {
        "assign" => operand.value(),
        "neg" => quote!(-#a),
        "sq" => quote!(#a * #a),
        "twice" => quote!(#a + #a),
        "inv" => quote!(1.0 / #a),
        "abs" => quote!(#r.abs()),
        "sqrt" | "sin" | "cos" | "tan" | "asin" | "acos" | "atan" | "exp" | "sinh" | "cosh"
        | "tanh" => {
            let f = format_ident!("{}", op);
            quote!(#r.#f())
        }
        "log" => quote!(#r.ln()),
        _ => return Err(format!("unsupported unary operation '{op}'")),
    })
}

fn binary(op: &str, lhs: &Operand, rhs: &Operand) -> Result<TokenStream, String> {
    let (a, b, r) = (lhs.arithmetic(), rhs.arithmetic(), lhs.receiver());
    Ok(match op {
        "add" => quote!(#a + #b),
        "sub" => quote!(#a - #b),
        "mul" => quote!(#a * #b),
        "div" => quote!(#a / #b),
        "pow" => match rhs {
            Operand::Const(e) if *e == e.trunc() && e.abs() <= 16.0 => {
                let e = Literal::i32_unsuffixed(*e as i32);
                quote!(#r.powi(#e))
            }
            _ => quote!(#r.powf(#b)),
        },
        "atan2" => quote!(#r.atan2(#b)),
        "min" => quote!(#r.min(#b)),
        "max" => quote!(#r.max(#b)),
        "hypot" => quote!(#r.hypot(#b)),
        "copysign" => quote!(#r.copysign(#b)),
        _ => return Err(format!("unsupported binary operation '{op}'")),
    })
}

/// `w op= b` for `w := w op b`, where Rust has the compound operator.
fn compound(op: &str, rhs: &Operand) -> Option<TokenStream> {
    let b = rhs.arithmetic();
    Some(match op {
        "add" => quote!(+= #b),
        "sub" => quote!(-= #b),
        "mul" => quote!(*= #b),
        "div" => quote!(/= #b),
        _ => return None,
    })
}

/// The Rust function for `f`, with `p` (the parameter vector) as first input.
pub fn emit(f: &Function) -> Result<TokenStream, String> {
    let instructions = f.decode()?;
    let used_inputs: Vec<bool> = (0..f.inputs.len())
        .map(|i| instructions.iter().any(|ins| matches!(ins, Instruction::Input { input, .. } if *input == i)))
        .collect();

    let mut slot: Vec<Option<Operand>> = vec![None; f.work_size];
    let mut assignments = vec![0usize; f.work_size];
    let mut body = Vec::with_capacity(instructions.len());
    let read = |slot: &[Option<Operand>], w: usize| {
        slot[w].clone().ok_or_else(|| format!("{}: work slot {w} read before written", f.name))
    };
    for ins in &instructions {
        let (w, value) = match ins {
            Instruction::Input { w, input, element } => {
                let name = format_ident!("{}", f.inputs[*input].name);
                let e = Literal::usize_unsuffixed(*element);
                (*w, quote!(#name[#e]))
            }
            Instruction::Const { w, value } => {
                slot[*w] = Some(Operand::Const(*value));
                continue;
            }
            Instruction::Output { output, nonzero, w } => {
                let o = &f.outputs[*output];
                let [row, col] = o.nonzeros[*nonzero];
                let name = format_ident!("{}", o.name);
                let (r, c) = (Literal::usize_unsuffixed(row), Literal::usize_unsuffixed(col));
                let v = read(&slot, *w)?.value();
                body.push(quote!(#name[#c][#r] = #v;));
                continue;
            }
            Instruction::Unary { op, w, a } => (*w, unary(op, &read(&slot, *a)?)?),
            Instruction::Binary { op, w, a, b } => {
                let (lhs, rhs) = (read(&slot, *a)?, read(&slot, *b)?);
                // `w := w op x` as `w op= x`; IEEE addition and multiplication
                // commute exactly, so `w := x + w` is `w += x` too.
                let in_place = if a == w && matches!(lhs, Operand::Binding(_)) {
                    compound(op, &rhs)
                } else if b == w && a != w && matches!(rhs, Operand::Binding(_)) && (op == "add" || op == "mul") {
                    compound(op, &lhs)
                } else {
                    None
                };
                if let Some(assign) = in_place {
                    let id = format_ident!("w{}", w);
                    body.push(quote!(#id #assign;));
                    assignments[*w] += 1;
                    continue;
                }
                (*w, binary(op, &lhs, &rhs)?)
            }
        };
        let id = format_ident!("w{}", w);
        body.push(quote!(#id = #value;));
        slot[w] = Some(Operand::Binding(quote!(#id)));
        assignments[w] += 1;
    }
    let declarations = assignments.iter().enumerate().filter(|(_, n)| **n > 0).map(|(w, n)| {
        let id = format_ident!("w{}", w);
        if *n > 1 { quote!(let mut #id: f64;) } else { quote!(let #id: f64;) }
    });

    let name = format_ident!("{}", f.name);
    let inputs = f.inputs.iter().zip(&used_inputs).map(|(i, used)| {
        let n = if *used { format_ident!("{}", i.name) } else { format_ident!("_{}", i.name) };
        let size = Literal::usize_unsuffixed(i.size);
        quote!(#n: &[f64; #size])
    });
    let outputs = f.outputs.iter().map(|o| {
        let n = format_ident!("{}", o.name);
        let (r, c) = (Literal::usize_unsuffixed(o.rows), Literal::usize_unsuffixed(o.cols));
        quote!(#n: &mut [[f64; #r]; #c])
    });
    let zeroing = f.outputs.iter().filter(|o| o.nonzeros.len() < o.rows * o.cols).map(|o| {
        let n = format_ident!("{}", o.name);
        let (r, c) = (Literal::usize_unsuffixed(o.rows), Literal::usize_unsuffixed(o.cols));
        quote!(*#n = [[0.0; #r]; #c];)
    });
    let doc = format!(" {}", f.doc);
    let shape_doc = f
        .outputs
        .iter()
        .map(|o| format!(" `{}`: {}x{}, {} structural non-zeros.", o.name, o.rows, o.cols, o.nonzeros.len()));
    Ok(quote! {
        #[doc = #doc]
        #[doc = ""]
        #(#[doc = #shape_doc])*
        #[inline]
        pub fn #name(#(#inputs,)* #(#outputs,)*) {
            #(#declarations)*
            #(#zeroing)*
            #(#body)*
        }
    })
}
