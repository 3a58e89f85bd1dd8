//! One IR function -> one straight-line Rust function.
//!
//! Each CasADi work slot becomes one local variable, declared once at the top
//! and assigned by the instructions (the optimiser turns it into SSA form).
//! One `let` per instruction would nest a debug-info scope per instruction,
//! which overflows LLVM's stack on large models. Outputs are column-major
//! `[[f64; rows]; cols]` arrays, the layout of nalgebra's `ArrayStorage`,
//! written in full (structural zeros included).
//!
//! A function of more than [`WHOLE_LIMIT`] instructions is cut into parts of
//! [`PART_SIZE`], each its own `#[inline(never)]` function: the optimiser's
//! time grows faster than linearly with the size of one function, and a part
//! bounds it. The 18-DOF chain of `codegen/chain_spec.py 8` (functions of up
//! to 70k instructions) builds in release in 64 s in parts of 3000, 56 s in
//! parts of 1500 and 48 s in parts of 800; an earlier 18-DOF chain took 329 s
//! with its functions whole. Functions up to the limit, the per-iteration
//! residual among them, stay whole: a part boundary costs stores and loads.
//! A value that a later part reads is stored in a work array on the caller's
//! stack (`[f64; work_size]`, indexed by its CasADi work slot) when it is
//! computed, and read from there.

use crate::ir::{BinaryOp, Function, Instruction, UnaryOp};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashSet;

/// A float literal with its sign as a unary minus (a literal token cannot be negative).
pub fn float_literal(value: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(value.abs());
    if value.is_sign_negative() { quote!(-#lit) } else { quote!(#lit) }
}

/// Functions of up to this many instructions are emitted whole.
pub const WHOLE_LIMIT: usize = 3000;

/// Instructions per part of a larger function (see the module documentation).
pub const PART_SIZE: usize = 800;

/// How many instructions each part of a function of `len` takes.
fn part_size(len: usize) -> usize {
    if len <= WHOLE_LIMIT { len.max(1) } else { PART_SIZE }
}

/// A value read from a work slot: a local of the current part, a value an
/// earlier part stored in the work array, or a constant inlined at its use.
#[derive(Clone)]
enum Operand {
    Local(TokenStream),
    Stored(usize),
    Const(f64),
}

impl Operand {
    fn place(&self) -> Option<TokenStream> {
        match self {
            Self::Local(t) => Some(t.clone()),
            Self::Stored(w) => {
                let w = Literal::usize_unsuffixed(*w);
                Some(quote!(work[#w]))
            }
            Self::Const(_) => None,
        }
    }

    /// As an operand of an arithmetic operator: negative constants in parentheses.
    fn arithmetic(&self) -> TokenStream {
        match self {
            Self::Const(v) if v.is_sign_negative() => {
                let lit = float_literal(*v);
                quote!((#lit))
            }
            Self::Const(v) => float_literal(*v),
            _ => self.place().unwrap_or_default(),
        }
    }

    /// As the receiver of a method call: constants typed and in parentheses.
    fn receiver(&self) -> TokenStream {
        match self {
            Self::Const(v) => {
                let lit = Literal::f64_suffixed(*v);
                quote!((#lit))
            }
            _ => self.place().unwrap_or_default(),
        }
    }

    /// As a whole right-hand side.
    fn value(&self) -> TokenStream {
        match self {
            Self::Const(v) => float_literal(*v),
            _ => self.place().unwrap_or_default(),
        }
    }
}

fn unary(op: UnaryOp, operand: &Operand) -> TokenStream {
    let a = operand.arithmetic();
    let r = operand.receiver();
    match op {
        UnaryOp::Assign => operand.value(),
        UnaryOp::Neg => quote!(-#a),
        UnaryOp::Sq => quote!(#a * #a),
        UnaryOp::Twice => quote!(#a + #a),
        UnaryOp::Inv => quote!(1.0 / #a),
        UnaryOp::Abs => quote!(#r.abs()),
        UnaryOp::Sqrt => quote!(#r.sqrt()),
        UnaryOp::Sin => quote!(#r.sin()),
        UnaryOp::Cos => quote!(#r.cos()),
        UnaryOp::Tan => quote!(#r.tan()),
        UnaryOp::Asin => quote!(#r.asin()),
        UnaryOp::Acos => quote!(#r.acos()),
        UnaryOp::Atan => quote!(#r.atan()),
        UnaryOp::Exp => quote!(#r.exp()),
        UnaryOp::Log => quote!(#r.ln()),
        UnaryOp::Sinh => quote!(#r.sinh()),
        UnaryOp::Cosh => quote!(#r.cosh()),
        UnaryOp::Tanh => quote!(#r.tanh()),
    }
}

fn binary(op: BinaryOp, lhs: &Operand, rhs: &Operand) -> TokenStream {
    let (a, b, r) = (lhs.arithmetic(), rhs.arithmetic(), lhs.receiver());
    match op {
        BinaryOp::Add => quote!(#a + #b),
        BinaryOp::Sub => quote!(#a - #b),
        BinaryOp::Mul => quote!(#a * #b),
        BinaryOp::Div => quote!(#a / #b),
        BinaryOp::Pow => match rhs {
            Operand::Const(e) if *e == e.trunc() && e.abs() <= 16.0 => {
                let e = Literal::i32_unsuffixed(*e as i32);
                quote!(#r.powi(#e))
            }
            _ => quote!(#r.powf(#b)),
        },
        BinaryOp::Atan2 => quote!(#r.atan2(#b)),
        BinaryOp::Min => quote!(#r.min(#b)),
        BinaryOp::Max => quote!(#r.max(#b)),
        BinaryOp::Hypot => quote!(#r.hypot(#b)),
        BinaryOp::Copysign => quote!(#r.copysign(#b)),
    }
}

/// `w op= b` for `w := w op b`, where Rust has the compound operator.
fn compound(op: BinaryOp, rhs: &Operand) -> Option<TokenStream> {
    let b = rhs.value(); // a whole right-hand side: `w *= -0.5` needs no parentheses
    Some(match op {
        BinaryOp::Add => quote!(+= #b),
        BinaryOp::Sub => quote!(-= #b),
        BinaryOp::Mul => quote!(*= #b),
        BinaryOp::Div => quote!(/= #b),
        _ => return None,
    })
}

/// Work slots read and written by one instruction.
fn slots(ins: &Instruction) -> (Vec<usize>, Option<usize>) {
    match ins {
        Instruction::Input { w, .. } | Instruction::Const { w, .. } => (vec![], Some(*w)),
        Instruction::Output { w, .. } => (vec![*w], None),
        Instruction::Unary { w, a, .. } => (vec![*a], Some(*w)),
        Instruction::Binary { w, a, b, .. } => (vec![*a, *b], Some(*w)),
    }
}

/// The instructions (by index) whose value a later part reads.
fn read_by_later_parts(instructions: &[Instruction], work_size: usize, part_size: usize) -> HashSet<usize> {
    let mut definition: Vec<Option<usize>> = vec![None; work_size];
    let mut crossing = HashSet::new();
    for (i, ins) in instructions.iter().enumerate() {
        let (reads, write) = slots(ins);
        for w in reads {
            if let Some(d) = definition[w]
                && d / part_size < i / part_size
                && !matches!(instructions[d], Instruction::Const { .. })
            {
                crossing.insert(d);
            }
        }
        if let Some(w) = write {
            definition[w] = Some(i);
        }
    }
    crossing
}

/// The code of one part: its declarations and statements, which inputs it
/// reads, which outputs it writes, and whether it uses the work array.
struct Part {
    declarations: Vec<TokenStream>,
    body: Vec<TokenStream>,
    used_inputs: Vec<bool>,
    used_outputs: Vec<bool>,
    uses_work: bool,
}

/// Straight-line code for `instructions` (starting at index `first` of the
/// function); `slot` carries the work slots' values from part to part.
fn part(f: &Function, instructions: &[Instruction], first: usize, slot: &mut [Option<Operand>], crossing: &HashSet<usize>) -> Result<Part, String> {
    let mut assignments = vec![0usize; f.work_size];
    let mut used_inputs = vec![false; f.inputs.len()];
    let mut used_outputs = vec![false; f.outputs.len()];
    let mut uses_work = false;
    let mut body = Vec::with_capacity(instructions.len());
    let read = |slot: &[Option<Operand>], w: usize, uses_work: &mut bool| {
        let operand = slot[w].clone().ok_or_else(|| format!("{}: work slot {w} read before written", f.name))?;
        *uses_work |= matches!(operand, Operand::Stored(_));
        Ok::<_, String>(operand)
    };
    for (k, ins) in instructions.iter().enumerate() {
        // (the slot written, and `= value` or `op= operand`)
        let (w, assignment) = match ins {
            Instruction::Input { w, input, element } => {
                used_inputs[*input] = true;
                let name = format_ident!("{}", f.inputs[*input].name);
                let e = Literal::usize_unsuffixed(*element);
                (*w, quote!(= #name[#e]))
            }
            Instruction::Const { w, value } => {
                slot[*w] = Some(Operand::Const(*value));
                continue;
            }
            Instruction::Output { output, nonzero, w } => {
                used_outputs[*output] = true;
                let o = &f.outputs[*output];
                let [row, col] = o.nonzeros[*nonzero];
                let name = format_ident!("{}", o.name);
                let (r, c) = (Literal::usize_unsuffixed(row), Literal::usize_unsuffixed(col));
                let v = read(slot, *w, &mut uses_work)?.value();
                body.push(quote!(#name[#c][#r] = #v;));
                continue;
            }
            Instruction::Unary { op, w, a } => {
                let value = unary(*op, &read(slot, *a, &mut uses_work)?);
                (*w, quote!(= #value))
            }
            Instruction::Binary { op, w, a, b } => {
                let (lhs, rhs) = (read(slot, *a, &mut uses_work)?, read(slot, *b, &mut uses_work)?);
                // `w := w op x` as `w op= x` on a local of this part; IEEE
                // addition and multiplication commute exactly, so `w := x + w`
                // is `w += x` too.
                let in_place = if a == w && matches!(lhs, Operand::Local(_)) {
                    compound(*op, &rhs)
                } else if b == w && a != w && matches!(rhs, Operand::Local(_)) && matches!(op, BinaryOp::Add | BinaryOp::Mul) {
                    compound(*op, &lhs)
                } else {
                    None
                };
                match in_place {
                    Some(assign) => (*w, assign),
                    None => {
                        let value = binary(*op, &lhs, &rhs);
                        (*w, quote!(= #value))
                    }
                }
            }
        };
        let id = format_ident!("w{}", w);
        body.push(quote!(#id #assignment;));
        slot[w] = Some(Operand::Local(quote!(#id)));
        assignments[w] += 1;
        if crossing.contains(&(first + k)) {
            let index = Literal::usize_unsuffixed(w);
            body.push(quote!(work[#index] = #id;));
            uses_work = true;
        }
    }
    let declarations = assignments
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(w, n)| {
            let id = format_ident!("w{}", w);
            if *n > 1 { quote!(let mut #id: f64;) } else { quote!(let #id: f64;) }
        })
        .collect();
    Ok(Part { declarations, body, used_inputs, used_outputs, uses_work })
}

/// The Rust function for `f`, with `p` (the parameter vector) as first input.
pub fn emit(f: &Function) -> Result<TokenStream, String> {
    let parts = parts_of(f)?;
    let header = Header::of(f);
    Ok(match parts.as_slice() {
        [only] => whole_function(f, only, &header),
        _ => function_in_parts(f, &parts, &header),
    })
}

/// The function's instructions as straight-line parts of at most
/// [`part_size`] instructions each.
fn parts_of(f: &Function) -> Result<Vec<Part>, String> {
    let instructions = f.decode()?;
    let size = part_size(instructions.len());
    let crossing = read_by_later_parts(&instructions, f.work_size, size);
    let mut slot: Vec<Option<Operand>> = vec![None; f.work_size];
    let mut parts = Vec::new();
    for (index, chunk) in instructions.chunks(size).enumerate() {
        parts.push(part(f, chunk, index * size, &mut slot, &crossing)?);
        // what the next part may read of this one's locals is in the work array
        for (w, s) in slot.iter_mut().enumerate() {
            if matches!(s, Some(Operand::Local(_))) {
                *s = Some(Operand::Stored(w));
            }
        }
    }
    if parts.is_empty() {
        // nothing to compute (every output a structural zero): one empty part
        parts.push(part(f, &[], 0, &mut slot, &crossing)?);
    }
    Ok(parts)
}

/// `name: &[f64; size]` for each input (`_name` where `used` is false).
fn input_params(f: &Function, used: &[bool]) -> Vec<TokenStream> {
    f.inputs
        .iter()
        .zip(used)
        .map(|(i, used)| {
            let n = if *used { format_ident!("{}", i.name) } else { format_ident!("_{}", i.name) };
            let size = Literal::usize_unsuffixed(i.size);
            quote!(#n: &[f64; #size])
        })
        .collect()
}

/// `name: &mut [[f64; rows]; cols]` for each output (`_name` where `used` is false).
fn output_params(f: &Function, used: &[bool]) -> Vec<TokenStream> {
    f.outputs
        .iter()
        .zip(used)
        .map(|(o, used)| {
            let n = if *used { format_ident!("{}", o.name) } else { format_ident!("_{}", o.name) };
            let (r, c) = (Literal::usize_unsuffixed(o.rows), Literal::usize_unsuffixed(o.cols));
            quote!(#n: &mut [[f64; #r]; #c])
        })
        .collect()
}

/// What the public function has however it is emitted: its name, docs,
/// output parameters and the zeroing of sparse outputs.
struct Header {
    name: proc_macro2::Ident,
    doc: String,
    shape_doc: Vec<String>,
    outputs: Vec<TokenStream>,
    zeroing: Vec<TokenStream>,
}

impl Header {
    fn of(f: &Function) -> Self {
        let zeroing = f
            .outputs
            .iter()
            .filter(|o| o.nonzeros.len() < o.rows * o.cols)
            .map(|o| {
                let n = format_ident!("{}", o.name);
                let (r, c) = (Literal::usize_unsuffixed(o.rows), Literal::usize_unsuffixed(o.cols));
                quote!(*#n = [[0.0; #r]; #c];)
            })
            .collect();
        Self {
            name: format_ident!("{}", f.name),
            doc: format!(" {}", f.doc),
            shape_doc: f.outputs.iter().map(|o| format!(" `{}`: {}x{}, {} structural non-zeros.", o.name, o.rows, o.cols, o.nonzeros.len())).collect(),
            outputs: output_params(f, &vec![true; f.outputs.len()]),
            zeroing,
        }
    }
}

/// A function of one part: its locals are its own.
fn whole_function(f: &Function, only: &Part, header: &Header) -> TokenStream {
    let Header { name, doc, shape_doc, outputs, zeroing } = header;
    let inputs = input_params(f, &only.used_inputs);
    let (declarations, body) = (&only.declarations, &only.body);
    quote! {
        #[doc = #doc]
        #[doc = ""]
        #(#[doc = #shape_doc])*
        #[inline]
        pub fn #name(#(#inputs,)* #(#outputs,)*) {
            #(#declarations)*
            #(#zeroing)*
            #(#body)*
        }
    }
}

/// A function that calls its non-inlined parts in turn, sharing a work array on its stack.
fn function_in_parts(f: &Function, parts: &[Part], header: &Header) -> TokenStream {
    let Header { name, doc, shape_doc, outputs, zeroing } = header;
    let all_inputs = input_params(f, &vec![true; f.inputs.len()]);
    let work_size = Literal::usize_unsuffixed(f.work_size);
    let input_names: Vec<_> = f.inputs.iter().map(|i| format_ident!("{}", i.name)).collect();
    let output_names: Vec<_> = f.outputs.iter().map(|o| format_ident!("{}", o.name)).collect();
    let mut part_fns = Vec::new();
    let mut calls = Vec::new();
    for (k, part) in parts.iter().enumerate() {
        let part_name = format_ident!("{}_part{}", f.name, k);
        let inputs = input_params(f, &part.used_inputs);
        let part_outputs = output_params(f, &part.used_outputs);
        let work = if part.uses_work { format_ident!("work") } else { format_ident!("_work") };
        let (declarations, body) = (&part.declarations, &part.body);
        let part_doc = format!(" Part {} of [`{}`].", k + 1, f.name);
        part_fns.push(quote! {
            #[doc = #part_doc]
            #[inline(never)]
            fn #part_name(#(#inputs,)* #work: &mut [f64; #work_size], #(#part_outputs,)*) {
                #(#declarations)*
                #(#body)*
            }
        });
        calls.push(quote!(#part_name(#(#input_names,)* &mut work, #(#output_names,)*);));
    }
    quote! {
        #[doc = #doc]
        #[doc = ""]
        #(#[doc = #shape_doc])*
        #[inline]
        pub fn #name(#(#all_inputs,)* #(#outputs,)*) {
            let mut work = [0.0; #work_size];
            #(#zeroing)*
            #(#calls)*
        }
        #(#part_fns)*
    }
}
