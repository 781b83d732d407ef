//! The expression graph a trace records, and [`Sym`], the [`Real`] that
//! records into it.
//!
//! A [`Sym`] (and its mask, [`SymMask`]) is a `Copy` handle, the index of a
//! node in the graph of the running [`trace`] (a thread-local). Each
//! operation of [`Real`] pushes a node, hash-consed on (operation,
//! arguments), so a common subexpression is one node; operations on
//! constants that are exact in f32 (the IEEE ops `+ - * /`, `sqrt`, `abs`,
//! `min`, `max`, `fma`, comparisons, rounding to integers) fold to a
//! constant, computed as the Rust `f32` code computes it; transcendental
//! functions never fold (the GPU's differ from `std`'s).
//!
//! Where tracing is not recording (see `docs/design.md`, "Generated WGSL"):
//! [`crate::real::Mask::any`] answers true and `all` false (both sides of a
//! fast path are recorded, and the models select the results), loops are
//! [`Real::repeat`] (one loop node), and a lane-by-lane lookup
//! ([`Real::extract`], [`crate::real::Mask::lane`]) panics: it has no WGSL
//! form yet.

use crate::real::{Mask, Real};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// A node's index in its graph.
pub type Id = u32;

/// What a traced function reads: the names of its WGSL arguments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Input {
    /// Parameter `k` of the model (`p.<field>`).
    Param(u16),
    /// Integrator state `k` (`x.x` … `x.w`).
    State(u8),
    /// Given public state `k` of `model_init` (`given.x` …).
    Given(u8),
    /// `model_init`'s `has_given` (a mask).
    HasGiven,
    /// Time `inp.t`.
    T,
    /// Length `inp.length`.
    Length,
    /// Length rate `inp.velocity`.
    Velocity,
    /// Drive `inp.drive`.
    Drive,
    /// The root `k` of [`Real::implicit`] as its residual reads it: the
    /// root's value with no tangent (only the forward mode reads it).
    Probe(u8),
    /// The tangent of integrator state `k` in direction `q` (`xt[q].x` …,
    /// the gradient functions' argument).
    StateT(u8, u8),
    /// The tangent of input `k` (0: length, 1: velocity) in direction `q`
    /// (`lt[q].x`, `lt[q].y`: the gradient functions' argument, nonzero
    /// under a load, whose state the length is).
    InputT(u8, u8),
    /// Held value `k` (`model_held[k]`: what a model keeps between its
    /// evaluations, [`Real::held`]).
    Held(u16),
}

/// One-argument operations (each the [`Real`] method of its name, or the
/// mask operation its doc names).
#[allow(missing_docs)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Un {
    Neg,
    Exp,
    Log,
    Sqrt,
    Abs,
    Tanh,
    Sinh,
    Cosh,
    Asinh,
    Tan,
    Atan,
    Sin,
    Cos,
    Asin,
    Acos,
    Floor,
    Ceil,
    Trunc,
    /// Rust's `signum` (±1 by the sign bit, NaN for NaN).
    Signum,
    /// Mask: NaN.
    IsNan,
    /// Mask: neither infinite nor NaN.
    IsFinite,
    /// Mask: not.
    Not,
}

/// Two-argument operations (each the [`Real`] method or operator of its
/// name, or the mask operation its doc names).
#[allow(missing_docs)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Max,
    Min,
    Atan2,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    /// Mask: and.
    And,
    /// Mask: or.
    Or,
}

/// A node of the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Op {
    /// An f32 constant (its bits).
    Const(u32),
    /// A mask constant.
    Bool(bool),
    /// An argument of the traced function.
    Input(Input),
    /// `op(a)`.
    Un(Un, Id),
    /// `op(a, b)`.
    Bin(Bin, Id, Id),
    /// WGSL `select(f, t, cond)`.
    Select(Id, Id, Id),
    /// WGSL `clamp(x, lo, hi)`.
    Clamp(Id, Id, Id),
    /// WGSL `fma(a, b, c)`.
    Fma(Id, Id, Id),
    /// Load-curve slot `k` at `x` (WGSL `slot_eval(k, x)`).
    Slot(u8, Id),
    /// The slope of slot `k` at `x` (WGSL `slot_slope(k, x)`: a table's
    /// segment slope, 0 otherwise), the forward mode's tangent of [`Op::Slot`].
    SlotSlope(u8, Id),
    /// Mask: slot `k` has mode `m` (WGSL `slot_mode(k) == m`).
    SlotIs(u8, u8),
    /// Carried value `k` of loop `l` inside its body.
    LoopVar(u32, u8),
    /// Carried value `k` of loop `l` after it.
    LoopOut(u32, u8),
}

impl Op {
    /// True for the nodes of mask type (WGSL `bool`).
    pub fn is_mask(&self) -> bool {
        match self {
            Op::Bool(_) | Op::Input(Input::HasGiven) | Op::SlotIs(..) => true,
            Op::Un(u, _) => matches!(u, Un::IsNan | Un::IsFinite | Un::Not),
            Op::Bin(b, ..) => matches!(
                b,
                Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::Eq | Bin::Ne | Bin::And | Bin::Or
            ),
            _ => false,
        }
    }
    /// The node's arguments.
    pub fn args(&self) -> Vec<Id> {
        match *self {
            Op::Un(_, a) | Op::Slot(_, a) | Op::SlotSlope(_, a) => vec![a],
            Op::Bin(_, a, b) => vec![a, b],
            Op::Select(a, b, c) | Op::Clamp(a, b, c) | Op::Fma(a, b, c) => vec![a, b, c],
            _ => vec![],
        }
    }
}

/// A loop recorded by [`Real::repeat`] or [`Real::repeat_until`], or a
/// branch recorded by [`Real::when_all`]/[`Real::when_any`] (a region run
/// once where its guard holds).
#[derive(Debug, Clone)]
pub struct Loop {
    /// Iterations (1 for a branch).
    pub n: u32,
    /// The mask that ends the loop (`repeat_until`, a node of its body or
    /// before it) and the iterations before it may: `break` after
    /// iteration `i` where `i + 1 >= min` and the mask holds.
    pub exit: Option<(Id, u32)>,
    /// A branch's guard (a node before it): the region runs where it
    /// holds, else the carried values keep their start. The nodes made
    /// while a branch is open stay in it (never hoisted out: that would
    /// run them where the branch is not taken).
    pub guard: Option<Id>,
    /// Carried values before the first iteration.
    pub init: Vec<Id>,
    /// The carried values inside the body ([`Op::LoopVar`] nodes).
    pub vars: Vec<Id>,
    /// The body's next carried values.
    pub next: Vec<Id>,
    /// The carried values after the loop ([`Op::LoopOut`] nodes).
    pub outs: Vec<Id>,
    /// The loop whose body this loop is in (`None`: the function's top level).
    pub parent: Option<u32>,
}

/// A recorded computation: nodes in creation order (every argument before
/// its node), each with the innermost loop it depends on.
#[derive(Debug, Clone, Default)]
pub struct Graph {
    /// The nodes.
    pub nodes: Vec<Op>,
    /// Per node: the innermost loop whose carried values it reads (`None`:
    /// loop-invariant, emitted at the top level).
    pub scope: Vec<Option<u32>>,
    /// The loops.
    pub loops: Vec<Loop>,
    index: HashMap<(Op, Option<u32>), Id>,
    /// Loops whose bodies are being recorded, innermost last.
    open: Vec<u32>,
    /// The roots [`Real::implicit`] recorded: (root, its probe, the
    /// residual at the probe). The values never read the residual; the
    /// forward mode ([`super::forward`]) gives the root its tangents from it.
    pub implicits: Vec<(Id, Id, Id)>,
    /// Whether [`Real::held`] reads `model_held` (traces of the values;
    /// the gradient's start every evaluation from `held_reset`).
    pub held_on: bool,
    /// The values [`Real::held_store`] stored, by index of `model_held`.
    pub held_out: Vec<Id>,
    /// `Mask::any`/`all` calls so far (a `while mask.any()` loop on a trace
    /// would never end).
    reductions: u32,
}

fn f(bits: u32) -> f32 {
    f32::from_bits(bits)
}

impl Graph {
    /// The constant value of node `a`, if it is one.
    pub fn constant(&self, a: Id) -> Option<f32> {
        match self.nodes[a as usize] {
            Op::Const(b) => Some(f(b)),
            _ => None,
        }
    }
    fn boolean(&self, a: Id) -> Option<bool> {
        match self.nodes[a as usize] {
            Op::Bool(b) => Some(b),
            _ => None,
        }
    }
    /// Loop depth of a scope.
    fn depth(&self, s: Option<u32>) -> usize {
        let mut d = 0;
        let mut s = s;
        while let Some(l) = s {
            d += 1;
            s = self.loops[l as usize].parent;
        }
        d
    }

    /// Exact simplifications: a folded constant, or an existing node.
    fn simplify(&mut self, op: Op) -> Option<Result<Op, Id>> {
        let c = |g: &Self, a: Id| g.constant(a);
        Some(match op {
            Op::Un(u, a) => {
                if let Some(b) = self.boolean(a) {
                    if u == Un::Not {
                        return Some(Ok(Op::Bool(!b)));
                    }
                }
                if let (Un::Neg, Op::Un(Un::Neg, x)) = (u, self.nodes[a as usize]) {
                    return Some(Err(x));
                }
                if let (Un::Not, Op::Un(Un::Not, x)) = (u, self.nodes[a as usize]) {
                    return Some(Err(x));
                }
                let x = c(self, a)?;
                let k = |v: f32| Ok(Op::Const(v.to_bits()));
                match u {
                    Un::Neg => k(-x),
                    Un::Abs => k(x.abs()),
                    Un::Sqrt => k(x.sqrt()),
                    Un::Floor => k(x.floor()),
                    Un::Ceil => k(x.ceil()),
                    Un::Trunc => k(x.trunc()),
                    Un::Signum => k(x.signum()),
                    Un::IsNan => Ok(Op::Bool(x.is_nan())),
                    Un::IsFinite => Ok(Op::Bool(x.is_finite())),
                    _ => return None,
                }
            }
            Op::Bin(b, x, y) => {
                match b {
                    Bin::And | Bin::Or => {
                        if x == y {
                            return Some(Err(x));
                        }
                        let and = b == Bin::And;
                        for (p, q) in [(x, y), (y, x)] {
                            if let Some(v) = self.boolean(p) {
                                // true & q = q, false & q = false; false | q = q, true | q = true
                                return Some(if v == and { Err(q) } else { Ok(Op::Bool(v)) });
                            }
                        }
                        return None;
                    }
                    Bin::Mul => {
                        if c(self, y) == Some(1.0) {
                            return Some(Err(x));
                        }
                        if c(self, x) == Some(1.0) {
                            return Some(Err(y));
                        }
                    }
                    Bin::Div => {
                        if c(self, y) == Some(1.0) {
                            return Some(Err(x));
                        }
                    }
                    Bin::Sub => {
                        // x − (+0) = x for every x (−0 included)
                        if c(self, y).map(f32::to_bits) == Some(0) {
                            return Some(Err(x));
                        }
                    }
                    Bin::Add => {
                        // x + (−0) = x for every x
                        if c(self, y).map(f32::to_bits) == Some(0x8000_0000) {
                            return Some(Err(x));
                        }
                        if c(self, x).map(f32::to_bits) == Some(0x8000_0000) {
                            return Some(Err(y));
                        }
                    }
                    _ => {}
                }
                let (p, q) = (c(self, x)?, c(self, y)?);
                let k = |v: f32| Ok(Op::Const(v.to_bits()));
                match b {
                    Bin::Add => k(p + q),
                    Bin::Sub => k(p - q),
                    Bin::Mul => k(p * q),
                    Bin::Div => k(p / q),
                    Bin::Max => k(p.max(q)),
                    Bin::Min => k(p.min(q)),
                    Bin::Lt => Ok(Op::Bool(p < q)),
                    Bin::Le => Ok(Op::Bool(p <= q)),
                    Bin::Gt => Ok(Op::Bool(p > q)),
                    Bin::Ge => Ok(Op::Bool(p >= q)),
                    Bin::Eq => Ok(Op::Bool(p == q)),
                    Bin::Ne => Ok(Op::Bool(p != q)),
                    _ => return None,
                }
            }
            Op::Select(fa, t, m) => {
                if let Some(v) = self.boolean(m) {
                    return Some(Err(if v { t } else { fa }));
                }
                if fa == t {
                    return Some(Err(fa));
                }
                return None;
            }
            Op::Clamp(x, lo, hi) => {
                let (x, lo, hi) = (c(self, x)?, c(self, lo)?, c(self, hi)?);
                Ok(Op::Const(x.max(lo).min(hi).to_bits()))
            }
            Op::Fma(a, b2, d) => {
                let (a, b2, d) = (c(self, a)?, c(self, b2)?, c(self, d)?);
                Ok(Op::Const(a.mul_add(b2, d).to_bits()))
            }
            _ => return None,
        })
    }

    /// The node of `op`: simplified, then shared with an equal one, else new.
    pub fn node(&mut self, op: Op) -> Id {
        let op = match self.simplify(op) {
            Some(Err(id)) => return id,
            Some(Ok(op)) => op,
            None => op,
        };
        // constants and arguments belong to no region; any other node made
        // in an open branch stays in it (`floor`), and is shared only with
        // equal nodes of the branches it is in (or of none)
        let leaf = matches!(op, Op::Const(_) | Op::Bool(_) | Op::Input(_));
        let floor = if leaf { None } else { self.floor() };
        let mut f = floor;
        loop {
            if let Some(&id) = self.index.get(&(op, f)) {
                return id;
            }
            match f {
                Some(b) => f = self.enclosing_branch(self.loops[b as usize].parent),
                None => break,
            }
        }
        let scope = match op {
            // a probe stands for its root: replayed where the root is visible
            Op::Input(Input::Probe(_)) => self.open.last().copied(),
            Op::LoopVar(l, _) => Some(l),
            Op::LoopOut(l, _) => self.loops[l as usize].parent,
            _ => op
                .args()
                .into_iter()
                .map(|a| self.scope[a as usize])
                .chain(std::iter::once(floor))
                .max_by_key(|s| self.depth(*s))
                .flatten(),
        };
        let id = self.nodes.len() as Id;
        self.nodes.push(op);
        self.scope.push(scope);
        self.index.insert((op, floor), id);
        id
    }

    /// The innermost branch among the open regions (`None`: none open).
    fn floor(&self) -> Option<u32> {
        self.enclosing_branch(self.open.last().copied())
    }

    /// The innermost branch at or around region `s`.
    fn enclosing_branch(&self, s: Option<u32>) -> Option<u32> {
        let mut s = s;
        while let Some(l) = s {
            if self.loops[l as usize].guard.is_some() {
                return Some(l);
            }
            s = self.loops[l as usize].parent;
        }
        None
    }
}

thread_local! {
    static GRAPH: RefCell<Option<Graph>> = const { RefCell::new(None) };
}

fn with<R>(f: impl FnOnce(&mut Graph) -> R) -> R {
    GRAPH.with(|g| {
        let mut g = g.borrow_mut();
        let g = g
            .as_mut()
            .expect("a Sym is used outside hillbatch::trace::graph::trace");
        f(g)
    })
}

/// Runs `f` with a fresh graph to record into, and returns the graph and
/// what `f` returned (its [`Sym`]s index the graph).
pub fn trace<R>(f: impl FnOnce() -> R) -> (Graph, R) {
    GRAPH.with(|g| {
        let mut g = g.borrow_mut();
        assert!(g.is_none(), "traces do not nest");
        *g = Some(Graph::default());
    });
    // the graph is taken back even if `f` panics (so a later trace starts clean)
    struct Reset;
    impl Drop for Reset {
        fn drop(&mut self) {
            GRAPH.with(|g| {
                if let Ok(mut g) = g.try_borrow_mut() {
                    *g = None;
                }
            });
        }
    }
    let reset = Reset;
    let r = f();
    let g = GRAPH
        .with(|g| g.borrow_mut().take())
        .expect("the trace's graph");
    drop(reset);
    (g, r)
}

/// The node of `op` in the running trace's graph (for the forward mode,
/// which replays a graph into a new trace).
pub(crate) fn push(op: Op) -> Id {
    node(op)
}

/// [`Real::repeat`] with a run-time number of carried values, on node ids.
pub(crate) fn repeat_ids(n: u32, init: Vec<Id>, body: impl FnOnce(Vec<Id>) -> Vec<Id>) -> Vec<Id> {
    assert!(n >= 2, "a recorded loop runs at least twice");
    region_ids(n, None, init, |v| (body(v), None))
}

/// What a region is: a loop of `n` (with an exit of `min`), or a branch.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Region {
    /// A loop of at most `n` iterations, leaving after `min` where its body's
    /// exit mask holds.
    Loop { min: u32 },
    /// A branch taken where the mask holds.
    Branch(Id),
}

/// A region on node ids: `body` gets the carried values and returns the
/// next ones (and a loop's exit mask, `None` for none).
pub(crate) fn region_ids(
    n: u32,
    guard: Option<Id>,
    init: Vec<Id>,
    body: impl FnOnce(Vec<Id>) -> (Vec<Id>, Option<Id>),
) -> Vec<Id> {
    let (kind, n) = match guard {
        Some(m) => (Region::Branch(m), 1),
        None => (Region::Loop { min: 0 }, n),
    };
    region_of(kind, n, init, body)
}

/// [`region_ids`] with the loop's minimum count.
pub(crate) fn region_of(
    kind: Region,
    n: u32,
    init: Vec<Id>,
    body: impl FnOnce(Vec<Id>) -> (Vec<Id>, Option<Id>),
) -> Vec<Id> {
    let k_n = init.len();
    let (guard, min) = match kind {
        Region::Branch(m) => (Some(m), 0),
        Region::Loop { min, .. } => (None, min),
    };
    let l = with(|g| {
        let l = g.loops.len() as u32;
        g.loops.push(Loop {
            n,
            exit: None,
            guard,
            init: init.clone(),
            vars: vec![],
            next: vec![],
            outs: vec![],
            parent: g.open.last().copied(),
        });
        g.open.push(l);
        assert!(k_n <= 255, "at most 255 carried values in one loop");
        let vars: Vec<Id> = (0..k_n).map(|k| g.node(Op::LoopVar(l, k as u8))).collect();
        g.loops[l as usize].vars = vars.clone();
        l
    });
    let vars = with(|g| g.loops[l as usize].vars.clone());
    let (next, exit) = body(vars);
    assert_eq!(next.len(), k_n);
    with(|g| {
        assert_eq!(g.open.pop(), Some(l), "loops close in order");
        g.loops[l as usize].next = next;
        // an exit that is constant false is none; constant true, one pass
        g.loops[l as usize].exit = match exit.map(|e| (e, g.boolean(e))) {
            None | Some((_, Some(false))) => None,
            Some((e, _)) => Some((e, min)),
        };
        let outs: Vec<Id> = (0..k_n).map(|k| g.node(Op::LoopOut(l, k as u8))).collect();
        g.loops[l as usize].outs = outs.clone();
        outs
    })
}

/// A branch on a trace: constant guards take their side; otherwise a
/// region whose carried values start at `other`.
fn branch<const K: usize>(
    cond: SymMask,
    then: impl FnOnce() -> [Sym; K],
    other: [Sym; K],
) -> [Sym; K] {
    match with(|g| g.boolean(cond.0)) {
        Some(true) => return then(),
        Some(false) => return other,
        None => {}
    }
    let outs = region_ids(
        1,
        Some(cond.0),
        other.iter().map(|s| s.0).collect(),
        |_vars| (then().iter().map(|s| s.0).collect(), None),
    );
    std::array::from_fn(|k| Sym(outs[k]))
}

/// Runs `f` with a fresh graph whose [`Real::held`] reads `model_held`.
pub fn trace_held<R>(f: impl FnOnce() -> R) -> (Graph, R) {
    trace(|| {
        with(|g| g.held_on = true);
        f()
    })
}

/// A traced number: a node of the running trace's graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Sym(pub Id);

/// A traced mask: a node of mask type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SymMask(pub Id);

fn node(op: Op) -> Id {
    with(|g| g.node(op))
}

impl Sym {
    /// An argument of the traced function.
    pub fn input(i: Input) -> Sym {
        Sym(node(Op::Input(i)))
    }
    fn un(self, u: Un) -> Sym {
        Sym(node(Op::Un(u, self.0)))
    }
    fn bin(self, b: Bin, o: Sym) -> Sym {
        Sym(node(Op::Bin(b, self.0, o.0)))
    }
    fn cmp(self, b: Bin, o: Sym) -> SymMask {
        SymMask(node(Op::Bin(b, self.0, o.0)))
    }
}

impl SymMask {
    /// An argument of mask type (`has_given`).
    pub fn input(i: Input) -> SymMask {
        SymMask(node(Op::Input(i)))
    }
}

fn lane_lookup() -> ! {
    panic!(
        "a lane-by-lane lookup (extract / lane / from_fn) on a trace: it has no WGSL form yet \
         (issue 25: make it a lookup primitive with a hand-written WGSL function)"
    )
}

impl BitAnd for SymMask {
    type Output = SymMask;
    fn bitand(self, o: SymMask) -> SymMask {
        SymMask(node(Op::Bin(Bin::And, self.0, o.0)))
    }
}
impl BitOr for SymMask {
    type Output = SymMask;
    fn bitor(self, o: SymMask) -> SymMask {
        SymMask(node(Op::Bin(Bin::Or, self.0, o.0)))
    }
}
impl Not for SymMask {
    type Output = SymMask;
    fn not(self) -> SymMask {
        SymMask(node(Op::Un(Un::Not, self.0)))
    }
}

/// More `any`/`all` calls than this in one trace: a `while mask.any()` loop.
const MAX_REDUCTIONS: u32 = 10_000;

fn reduction() {
    with(|g| {
        g.reductions += 1;
        assert!(
            g.reductions <= MAX_REDUCTIONS,
            "{MAX_REDUCTIONS} Mask::any/all calls in one trace: a `while mask.any()` loop? \
             Write it as Real::repeat with a maximum count"
        );
    })
}

impl Mask for SymMask {
    /// True on a trace: the branch it guards is recorded (its results are
    /// selected by the mask anyway).
    fn any(self) -> bool {
        reduction();
        true
    }
    /// False on a trace: the general path is recorded.
    fn all(self) -> bool {
        reduction();
        false
    }
    fn splat(b: bool) -> Self {
        SymMask(node(Op::Bool(b)))
    }
    fn lane(self, _i: usize) -> bool {
        lane_lookup()
    }
    fn from_fn(_f: impl FnMut(usize) -> bool) -> Self {
        lane_lookup()
    }
}

macro_rules! sym_ops {
    ($($tr:ident $m:ident $atr:ident $am:ident $b:ident),*) => {
        $(
            impl $tr for Sym {
                type Output = Sym;
                fn $m(self, o: Sym) -> Sym {
                    self.bin(Bin::$b, o)
                }
            }
            impl $atr for Sym {
                fn $am(&mut self, o: Sym) {
                    *self = self.bin(Bin::$b, o);
                }
            }
        )*
    };
}
sym_ops!(Add add AddAssign add_assign Add, Sub sub SubAssign sub_assign Sub,
         Mul mul MulAssign mul_assign Mul, Div div DivAssign div_assign Div);

impl Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        self.un(Un::Neg)
    }
}

macro_rules! sym_un {
    ($($m:ident $u:ident),*) => {
        $( fn $m(self) -> Sym { self.un(Un::$u) } )*
    };
}

impl Real for Sym {
    type Mask = SymMask;
    type Scalar = f32;
    const LANES: usize = 1;

    fn c(x: f64) -> Sym {
        Sym(node(Op::Const((x as f32).to_bits())))
    }
    fn splat(x: f32) -> Sym {
        Sym(node(Op::Const(x.to_bits())))
    }
    fn extract(self, _i: usize) -> f32 {
        lane_lookup()
    }
    fn from_fn(_f: impl FnMut(usize) -> f32) -> Sym {
        lane_lookup()
    }

    sym_un!(exp Exp, ln Log, sqrt Sqrt, abs Abs, tanh Tanh, sinh Sinh, cosh Cosh,
            asinh Asinh, tan Tan, atan Atan, sin Sin, cos Cos, asin Asin, acos Acos,
            floor Floor, ceil Ceil, trunc Trunc, signum Signum);

    fn powf(self, y: Sym) -> Sym {
        self.bin(Bin::Pow, y)
    }
    fn powi(self, n: i32) -> Sym {
        // std's algorithm, as the lane types (square and multiply)
        crate::real::powi_lanes(self, n)
    }
    fn cbrt(self) -> Sym {
        // WGSL has no cbrt: sign(x) |x|^(1/3); ±0, ±inf and NaN as they are
        // (llvmpipe's pow(NaN, 1/3) is 0)
        let r = self.abs().powf(Sym::c(1.0 / 3.0));
        let r = Sym::select(r, -r, self.cmp_lt(Sym::zero()));
        Sym::select(r, self, self.cmp_eq(Sym::zero()) | !self.is_finite())
    }
    fn max(self, o: Sym) -> Sym {
        self.bin(Bin::Max, o)
    }
    fn min(self, o: Sym) -> Sym {
        self.bin(Bin::Min, o)
    }
    fn atan2(self, x: Sym) -> Sym {
        self.bin(Bin::Atan2, x)
    }
    fn round(self) -> Sym {
        // half-way cases away from zero (WGSL's round goes to even)
        let t = self.trunc();
        let step = Sym::select(Sym::one(), -Sym::one(), self.cmp_lt(Sym::zero()));
        Sym::select(t, t + step, (self - t).abs().cmp_ge(Sym::c(0.5)))
    }
    fn fract(self) -> Sym {
        // Rust's: x − trunc(x) (WGSL's fract is x − floor(x))
        self - self.trunc()
    }
    fn exp_m1(self) -> Sym {
        // WGSL has none: the crate's GPU form (a series near 0)
        crate::real::expm1(self)
    }
    fn ln_1p(self) -> Sym {
        // WGSL has none: a seven-term series for |x| < 0.1 (relative error
        // < 2e-8), else log(1 + x) (the classic log(u) x/(u − 1) needs an
        // accurate log near 1, which llvmpipe's is not)
        let x = self;
        let c = Sym::c;
        let series = x
            * (Sym::one()
                + x * (c(-0.5)
                    + x * (c(1.0 / 3.0)
                        + x * (c(-0.25) + x * (c(0.2) + x * (c(-1.0 / 6.0) + x * c(1.0 / 7.0)))))));
        Sym::select((Sym::one() + x).ln(), series, x.abs().cmp_lt(c(0.1)))
    }
    fn recip(self) -> Sym {
        Sym::one() / self
    }
    fn mul_add(self, a: Sym, b: Sym) -> Sym {
        Sym(node(Op::Fma(self.0, a.0, b.0)))
    }

    fn cmp_lt(self, o: Sym) -> SymMask {
        self.cmp(Bin::Lt, o)
    }
    fn cmp_le(self, o: Sym) -> SymMask {
        self.cmp(Bin::Le, o)
    }
    fn cmp_gt(self, o: Sym) -> SymMask {
        self.cmp(Bin::Gt, o)
    }
    fn cmp_ge(self, o: Sym) -> SymMask {
        self.cmp(Bin::Ge, o)
    }
    fn cmp_eq(self, o: Sym) -> SymMask {
        self.cmp(Bin::Eq, o)
    }
    fn cmp_ne(self, o: Sym) -> SymMask {
        self.cmp(Bin::Ne, o)
    }
    fn is_finite(self) -> SymMask {
        SymMask(node(Op::Un(Un::IsFinite, self.0)))
    }
    fn is_nan(self) -> SymMask {
        SymMask(node(Op::Un(Un::IsNan, self.0)))
    }

    fn select(f: Sym, t: Sym, cond: SymMask) -> Sym {
        Sym(node(Op::Select(f.0, t.0, cond.0)))
    }
    fn clampr(self, lo: Sym, hi: Sym) -> Sym {
        // WGSL clamp is min(max(x, lo), hi), as Real's default
        Sym(node(Op::Clamp(self.0, lo.0, hi.0)))
    }

    fn repeat<const K: usize>(
        n: u32,
        init: [Sym; K],
        mut body: impl FnMut([Sym; K]) -> [Sym; K],
    ) -> [Sym; K] {
        match n {
            0 => return init,
            1 => return body(init),
            _ => {}
        }
        // open the loop, record the body once on its carried values
        let outs = repeat_ids(n, init.iter().map(|s| s.0).collect(), |vars| {
            let next = body(std::array::from_fn(|k| Sym(vars[k])));
            next.iter().map(|s| s.0).collect()
        });
        std::array::from_fn(|k| Sym(outs[k]))
    }

    const TRACED: bool = true;

    fn held(n: usize) -> Option<Vec<Sym>> {
        if !with(|g| g.held_on) {
            return None;
        }
        Some((0..n).map(|k| Sym::input(Input::Held(k as u16))).collect())
    }
    fn held_store(v: &[Sym]) {
        with(|g| {
            if g.held_on {
                g.held_out = v.iter().map(|s| s.0).collect();
            }
        })
    }

    fn when_all<const K: usize>(
        cond: SymMask,
        then: impl FnOnce() -> [Sym; K],
        other: [Sym; K],
    ) -> [Sym; K] {
        branch(cond, then, other)
    }
    fn when_any<const K: usize>(
        cond: SymMask,
        then: impl FnOnce() -> [Sym; K],
        other: [Sym; K],
    ) -> [Sym; K] {
        branch(cond, then, other)
    }

    fn repeat_until<const K: usize>(
        n: u32,
        min: u32,
        init: [Sym; K],
        mut body: impl FnMut([Sym; K]) -> ([Sym; K], SymMask),
    ) -> [Sym; K] {
        if n == 0 {
            return init;
        }
        let outs = region_of(
            Region::Loop { min },
            n,
            init.iter().map(|s| s.0).collect(),
            |vars| {
                let (next, done) = body(std::array::from_fn(|k| Sym(vars[k])));
                (next.iter().map(|s| s.0).collect(), Some(done.0))
            },
        );
        std::array::from_fn(|k| Sym(outs[k]))
    }

    fn traced_slot(k: usize, x: Sym) -> Sym {
        Sym(node(Op::Slot(k as u8, x.0)))
    }
    fn traced_slot_is(k: usize, mode: u32) -> SymMask {
        SymMask(node(Op::SlotIs(k as u8, mode as u8)))
    }

    fn implicit(x: Sym, g: impl Fn(Sym) -> Sym) -> Sym {
        // the residual at a probe that stands for the root (a value without
        // tangent), kept beside the graph for the forward mode
        // (the slot taken first: a residual may hold roots of its own)
        let k = with(|g| {
            g.implicits.push((x.0, Id::MAX, Id::MAX));
            g.implicits.len() - 1
        });
        assert!(k < 256, "at most 256 implicit roots in one trace");
        let probe = Sym::input(Input::Probe(k as u8));
        let r = g(probe);
        with(|g| g.implicits[k] = (x.0, probe.0, r.0));
        x
    }
}
