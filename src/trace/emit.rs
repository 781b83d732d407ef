//! WGSL from a [`Graph`]: the nodes a function's results need, in creation
//! order, one `let` each (constants and arguments inline), each
//! [`Real::repeat`](crate::real::Real::repeat) loop as a `for` with its
//! carried values in `var`s and its loop-invariant nodes hoisted before it.

use super::graph::{Bin, Graph, Id, Input, Op, Un};
use std::fmt::Write as _;

/// A WGSL `f32` literal of `v` that reads back as the same bits: the
/// shortest decimal that round-trips (Rust's `{:?}`) with the `f` suffix
/// (so naga parses it as an `f32`, not as an abstract float rounded
/// again), negative values in parentheses, and a `bitcast` of the bits for
/// infinities and NaN (WGSL has no literal for them).
pub fn f32_literal(v: f32) -> String {
    if !v.is_finite() {
        return format!("bitcast<f32>({:#010x}u)", v.to_bits());
    }
    let s = format!("{v:?}");
    let s = if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    };
    if v.is_sign_negative() {
        format!("({s}f)")
    } else {
        format!("{s}f")
    }
}

/// What a generated function returns.
#[derive(Debug, Clone)]
pub enum Ret {
    /// Nothing (a function whose work is its stores to `model_held`).
    Unit,
    /// One `f32`.
    F32(Id),
    /// One `bool`.
    Bool(Id),
    /// A `vec4<f32>`.
    Vec4([Id; 4]),
    /// The driver's `Outputs` struct.
    Outputs {
        /// `o.force`.
        force: Id,
        /// `o.ch`.
        ch: Vec<Id>,
        /// `o.state`.
        state: [Id; 4],
    },
    /// The gradient functions' `DState`: the state and its tangent per
    /// direction (`NT` of them).
    DState {
        /// The value.
        v: [Id; 4],
        /// The tangents.
        t: Vec<[Id; 4]>,
    },
    /// The gradient functions' `DF`: a value and its `NT` tangents.
    DF {
        /// The value.
        v: Id,
        /// The tangents.
        t: Vec<Id>,
    },
}

impl Ret {
    fn roots(&self) -> Vec<Id> {
        match self {
            Ret::Unit => vec![],
            Ret::F32(a) | Ret::Bool(a) => vec![*a],
            Ret::Vec4(v) => v.to_vec(),
            Ret::Outputs { force, ch, state } => {
                let mut r = vec![*force];
                r.extend(ch);
                r.extend(state);
                r
            }
            Ret::DState { v, t } => v.iter().chain(t.iter().flatten()).copied().collect(),
            Ret::DF { v, t } => std::iter::once(*v).chain(t.iter().copied()).collect(),
        }
    }
}

struct Emitter<'a> {
    g: &'a Graph,
    /// WGSL names of the parameters (`Params` fields), by slot.
    params: &'a [String],
    /// Prefix of this block's names (two blocks of one function differ).
    pre: &'a str,
    live: Vec<bool>,
    loop_done: Vec<bool>,
    out: String,
}

impl Emitter<'_> {
    fn mark(&mut self, roots: &[Id]) {
        let mut stack = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut self.live[id as usize], true) {
                continue;
            }
            let op = self.g.nodes[id as usize];
            if let Op::LoopOut(l, _) = op {
                // a loop is needed whole: every carried value, its start and its body
                let lp = &self.g.loops[l as usize];
                stack.extend(&lp.outs);
                stack.extend(&lp.init);
                stack.extend(&lp.next);
                stack.extend(&lp.vars);
                stack.extend(lp.exit.map(|e| e.0));
                stack.extend(lp.guard);
            }
            stack.extend(op.args());
        }
    }

    /// The WGSL expression that names node `id` (a literal, an argument, a
    /// loop variable, or its `let`).
    fn name(&self, id: Id) -> String {
        let pre = self.pre;
        match self.g.nodes[id as usize] {
            Op::Const(b) => f32_literal(f32::from_bits(b)),
            Op::Bool(b) => b.to_string(),
            Op::Input(i) => match i {
                Input::Param(k) => format!("p.{}", self.params[k as usize]),
                Input::State(k) => format!("x.{}", ["x", "y", "z", "w"][k as usize]),
                Input::Given(k) => format!("given.{}", ["x", "y", "z", "w"][k as usize]),
                Input::HasGiven => "has_given".into(),
                Input::T => "inp.t".into(),
                Input::Length => "inp.length".into(),
                Input::Velocity => "inp.velocity".into(),
                Input::Drive => "inp.drive".into(),
                Input::StateT(k, q) => format!("xt[{q}].{}", ["x", "y", "z", "w"][k as usize]),
                Input::InputT(k, q) => format!("lt[{q}].{}", ["x", "y"][k as usize]),
                Input::Held(k) => format!("model_held[{k}]"),
                Input::Probe(k) => unreachable!("probe {k} outside the forward mode"),
            },
            Op::LoopVar(l, k) | Op::LoopOut(l, k) => format!("{pre}s{l}_{k}"),
            _ => format!("{pre}v{id}"),
        }
    }

    /// The WGSL expression of an operation node.
    fn expr(&self, op: Op) -> String {
        let n = |a: Id| self.name(a);
        match op {
            Op::Un(u, a) => {
                let a = n(a);
                let f = match u {
                    Un::Neg => return format!("-{a}"),
                    Un::Not => return format!("!{a}"),
                    Un::IsNan => return format!("(bitcast<u32>({a}) & 0x7fffffffu) > 0x7f800000u"),
                    Un::IsFinite => {
                        return format!("(bitcast<u32>({a}) & 0x7f800000u) != 0x7f800000u")
                    }
                    Un::Signum => {
                        return format!(
                            "select(select(1.0f, -1.0f, (bitcast<u32>({a}) >> 31u) != 0u), {a}, \
                             (bitcast<u32>({a}) & 0x7fffffffu) > 0x7f800000u)"
                        )
                    }
                    Un::Exp => "exp",
                    Un::Log => "log",
                    Un::Sqrt => "sqrt",
                    Un::Abs => "abs",
                    Un::Tanh => "tanh",
                    Un::Sinh => "sinh",
                    Un::Cosh => "cosh",
                    Un::Asinh => "asinh",
                    Un::Tan => "tan",
                    Un::Atan => "atan",
                    Un::Sin => "sin",
                    Un::Cos => "cos",
                    Un::Asin => "asin",
                    Un::Acos => "acos",
                    Un::Floor => "floor",
                    Un::Ceil => "ceil",
                    Un::Trunc => "trunc",
                };
                format!("{f}({a})")
            }
            Op::Bin(b, x, y) => {
                let (x, y) = (n(x), n(y));
                let infix = match b {
                    Bin::Add => "+",
                    Bin::Sub => "-",
                    Bin::Mul => "*",
                    Bin::Div => "/",
                    Bin::Lt => "<",
                    Bin::Le => "<=",
                    Bin::Gt => ">",
                    Bin::Ge => ">=",
                    Bin::Eq => "==",
                    Bin::Ne => "!=",
                    Bin::And => "&",
                    Bin::Or => "|",
                    Bin::Pow => return format!("pow({x}, {y})"),
                    Bin::Max => return format!("max({x}, {y})"),
                    Bin::Min => return format!("min({x}, {y})"),
                    Bin::Atan2 => return format!("atan2({x}, {y})"),
                };
                format!("{x} {infix} {y}")
            }
            Op::Select(f, t, m) => format!("select({}, {}, {})", n(f), n(t), n(m)),
            Op::Clamp(x, lo, hi) => format!("clamp({}, {}, {})", n(x), n(lo), n(hi)),
            Op::Fma(a, b, c) => format!("fma({}, {}, {})", n(a), n(b), n(c)),
            Op::Slot(k, x) => format!("slot_eval({k}u, {})", n(x)),
            Op::SlotSlope(k, x) => format!("slot_slope({k}u, {})", n(x)),
            Op::SlotIs(k, m) => format!("slot_mode({k}u) == {m}u"),
            other => unreachable!("{other:?} has no let"),
        }
    }

    /// The live nodes of `scope`, in creation order, at `indent`.
    fn scope(&mut self, scope: Option<u32>, indent: usize) {
        for id in 0..self.g.nodes.len() {
            if !self.live[id] || self.g.scope[id] != scope {
                continue;
            }
            let op = self.g.nodes[id];
            match op {
                Op::Const(_) | Op::Bool(_) | Op::Input(_) | Op::LoopVar(..) => {}
                Op::LoopOut(l, _) => {
                    if !std::mem::replace(&mut self.loop_done[l as usize], true) {
                        self.for_loop(l, indent);
                    }
                }
                _ => {
                    let e = self.expr(op);
                    let _ = writeln!(self.out, "{:indent$}let {} = {e};", "", self.name(id as Id));
                }
            }
        }
    }

    fn for_loop(&mut self, l: u32, indent: usize) {
        let g = self.g;
        let lp = &g.loops[l as usize];
        let pre = self.pre;
        for (k, &i) in lp.init.iter().enumerate() {
            let _ = writeln!(
                self.out,
                "{:indent$}var {pre}s{l}_{k} = {};",
                "",
                self.name(i)
            );
        }
        match lp.guard {
            Some(m) => {
                let _ = writeln!(self.out, "{:indent$}if ({}) {{", "", self.name(m));
            }
            None => {
                let _ = writeln!(
                    self.out,
                    "{:indent$}for (var {pre}i{l} = 0u; {pre}i{l} < {}u; {pre}i{l}++) {{",
                    "", lp.n
                );
            }
        }
        self.scope(Some(l), indent + 4);
        // the next values, read before any carried value is assigned
        let inner = indent + 4;
        let mut next: Vec<String> = vec![];
        for (k, &nx) in lp.next.iter().enumerate() {
            let e = self.name(nx);
            if matches!(g.nodes[nx as usize], Op::LoopVar(m, j) if m == l && j as usize != k) {
                let _ = writeln!(self.out, "{:inner$}let {pre}t{l}_{k} = {e};", "");
                next.push(format!("{pre}t{l}_{k}"));
            } else {
                next.push(e);
            }
        }
        // the exit, read before the carried values are assigned
        let exit = lp.exit.map(|(e, min)| {
            let m = self.name(e);
            if min <= 1 {
                m
            } else {
                format!("{pre}i{l} + 1u >= {min}u && {m}")
            }
        });
        for (k, e) in next.iter().enumerate() {
            if *e != format!("{pre}s{l}_{k}") {
                let _ = writeln!(self.out, "{:inner$}{pre}s{l}_{k} = {e};", "");
            }
        }
        if let Some(m) = exit {
            let _ = writeln!(
                self.out,
                "{:inner$}if ({m}) {{\n{:inner$}    break;\n{:inner$}}}",
                "", "", ""
            );
        }
        let _ = writeln!(self.out, "{:indent$}}}", "");
    }
}

/// The body of a function that returns `ret` from graph `g`: its `let`s
/// and loops, then the `return`, each line indented by `indent`; `params`
/// names the parameter slots, `pre` prefixes the names of this block.
pub fn block(g: &Graph, params: &[String], ret: &Ret, pre: &str, indent: usize) -> String {
    let mut e = Emitter {
        g,
        params,
        pre,
        live: vec![false; g.nodes.len()],
        loop_done: vec![false; g.loops.len()],
        out: String::new(),
    };
    let mut roots = ret.roots();
    roots.extend(&g.held_out);
    e.mark(&roots);
    e.scope(None, indent);
    // the values the next evaluation starts from
    for (k, &v) in g.held_out.iter().enumerate() {
        let _ = writeln!(e.out, "{:indent$}model_held[{k}] = {};", "", e.name(v));
    }
    let n = |a: &Id| e.name(*a);
    let list = |v: &[Id]| v.iter().map(n).collect::<Vec<_>>().join(", ");
    let tail = match ret {
        Ret::Unit => String::new(),
        Ret::F32(a) | Ret::Bool(a) => format!("{:indent$}return {};\n", "", n(a)),
        Ret::Vec4(v) => format!("{:indent$}return vec4<f32>({});\n", "", list(v)),
        Ret::Outputs { force, ch, state } => format!(
            "{:indent$}var o: Outputs;\n{:indent$}o.force = {};\n\
             {:indent$}o.ch = array<f32, MAX_CHANNELS>({});\n\
             {:indent$}o.state = vec4<f32>({});\n{:indent$}return o;\n",
            "",
            "",
            n(force),
            "",
            list(ch),
            "",
            list(state),
            ""
        ),
        Ret::DState { v, t } => {
            let ts: Vec<String> = t
                .iter()
                .map(|t| format!("vec4<f32>({})", list(t)))
                .collect();
            format!(
                "{:indent$}return DState(vec4<f32>({}), array<vec4<f32>, NT>({}));\n",
                "",
                list(v),
                ts.join(", ")
            )
        }
        Ret::DF { v, t } => format!(
            "{:indent$}return DF({}, array<f32, NT>({}));\n",
            "",
            n(v),
            list(t)
        ),
    };
    let mut out = e.out;
    out.push_str(&tail);
    out
}
