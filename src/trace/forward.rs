//! Forward-mode derivatives of a recorded [`Graph`] (issue 25, item 3):
//! the graph is replayed into the running trace, each node as its value and
//! one tangent per direction, by the rules the dual numbers follow
//! (`session/dual.rs`: a comparison looks at the value, a `select`'s
//! tangent is the select of the tangents, `max`/`min`/`clamp` take the
//! tangent of the side they return, `floor`-like steps have none).
//!
//! - **Sparsity.** A tangent is recorded only where it can be nonzero (the
//!   node depends on a seeded input: `dep`, a bit per direction) and where a
//!   result's tangent reads it (`tlive`); everything else is no node at all,
//!   and the constant folding of the graph removes the rest (a parameter
//!   seeded with 1 multiplies nothing).
//! - **Loops.** A [`crate::real::Real::repeat`] loop is replayed as one
//!   loop that carries its values and the tangents of the carried values
//!   that need one, so Newton iterations carry their derivatives.
//! - **Implicit roots.** A root handed to
//!   [`crate::real::Real::implicit`] gets `−(∂g/∂p)/(∂g/∂x)`: the residual
//!   `g` at the root's probe gives `∂g/∂p` (the probe carries no tangent),
//!   and its derivative along the probe alone gives `∂g/∂x`. The
//!   iterations that found the root carry no tangents.

use super::graph::{push, region_of, Bin, Graph, Id, Input, Op, Region, Un};
use std::collections::HashMap;

/// A replayed node: its value in the running trace, and its tangent per
/// direction (`None`: zero).
#[derive(Debug, Clone)]
pub struct Tan {
    /// The value's node.
    pub v: Id,
    /// The tangents' nodes.
    pub t: Vec<Option<Id>>,
}

/// True for the operations whose derivative is zero everywhere it exists
/// (rounding steps, sign, masks).
fn flat(op: &Op) -> bool {
    match op {
        Op::Const(_) | Op::Bool(_) | Op::SlotIs(..) | Op::SlotSlope(..) => true,
        Op::Un(u, _) => matches!(
            u,
            Un::Floor | Un::Ceil | Un::Trunc | Un::Signum | Un::IsNan | Un::IsFinite | Un::Not
        ),
        Op::Bin(b, ..) => matches!(
            b,
            Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::Eq | Bin::Ne | Bin::And | Bin::Or
        ),
        _ => false,
    }
}

/// The arguments through which a node's tangent flows (a select's
/// condition carries none).
fn float_args(op: &Op) -> Vec<Id> {
    if flat(op) {
        return vec![];
    }
    match *op {
        Op::Select(f, t, _) => vec![f, t],
        _ => op.args(),
    }
}

// the arithmetic of tangents (None: zero)
fn k(v: f32) -> Id {
    push(Op::Const(v.to_bits()))
}
fn add(a: Option<Id>, b: Option<Id>) -> Option<Id> {
    match (a, b) {
        (Some(a), Some(b)) => Some(push(Op::Bin(Bin::Add, a, b))),
        (a, None) => a,
        (None, b) => b,
    }
}
fn neg(a: Option<Id>) -> Option<Id> {
    a.map(|a| push(Op::Un(Un::Neg, a)))
}
fn sub(a: Option<Id>, b: Option<Id>) -> Option<Id> {
    add(a, neg(b))
}
/// `a · s` for a tangent `a` and a value `s`.
fn scale(a: Option<Id>, s: Id) -> Option<Id> {
    a.map(|a| push(Op::Bin(Bin::Mul, a, s)))
}
/// `a / s` for a tangent `a` and a value `s`.
fn divide(a: Option<Id>, s: Id) -> Option<Id> {
    a.map(|a| push(Op::Bin(Bin::Div, a, s)))
}
fn bin(b: Bin, x: Id, y: Id) -> Id {
    push(Op::Bin(b, x, y))
}
fn un(u: Un, x: Id) -> Id {
    push(Op::Un(u, x))
}
/// `select(f, t, m)` of two tangents.
fn sel(f: Option<Id>, t: Option<Id>, m: Id) -> Option<Id> {
    if f.is_none() && t.is_none() {
        return None;
    }
    let z = k(0.0);
    Some(push(Op::Select(f.unwrap_or(z), t.unwrap_or(z), m)))
}

/// The tangent of `op` (old arguments replaced by their replayed values
/// `av`, the node's replayed value `v`) from its arguments' tangents `at`.
fn rule(op: &Op, v: Id, av: &[Id], at: &[Option<Id>]) -> Option<Id> {
    let one = || k(1.0);
    match *op {
        Op::Un(u, _) => {
            let (a, ta) = (av[0], at[0]);
            ta?;
            match u {
                Un::Neg => neg(ta),
                Un::Exp => scale(ta, v),
                Un::Log => divide(ta, a),
                Un::Sqrt => scale(ta, bin(Bin::Div, k(0.5), v)),
                Un::Abs => sel(ta, neg(ta), bin(Bin::Lt, a, k(0.0))),
                Un::Tanh => scale(ta, bin(Bin::Sub, one(), bin(Bin::Mul, v, v))),
                Un::Sinh => scale(ta, un(Un::Cosh, a)),
                Un::Cosh => scale(ta, un(Un::Sinh, a)),
                Un::Asinh => divide(ta, un(Un::Sqrt, bin(Bin::Add, bin(Bin::Mul, a, a), one()))),
                Un::Tan => scale(ta, bin(Bin::Add, one(), bin(Bin::Mul, v, v))),
                Un::Atan => divide(ta, bin(Bin::Add, one(), bin(Bin::Mul, a, a))),
                Un::Sin => scale(ta, un(Un::Cos, a)),
                Un::Cos => neg(scale(ta, un(Un::Sin, a))),
                Un::Asin => divide(ta, un(Un::Sqrt, bin(Bin::Sub, one(), bin(Bin::Mul, a, a)))),
                Un::Acos => neg(divide(
                    ta,
                    un(Un::Sqrt, bin(Bin::Sub, one(), bin(Bin::Mul, a, a))),
                )),
                Un::Floor
                | Un::Ceil
                | Un::Trunc
                | Un::Signum
                | Un::IsNan
                | Un::IsFinite
                | Un::Not => None,
            }
        }
        Op::Bin(b, ..) => {
            let (x, y, tx, ty) = (av[0], av[1], at[0], at[1]);
            match b {
                Bin::Add => add(tx, ty),
                Bin::Sub => sub(tx, ty),
                Bin::Mul => add(scale(tx, y), scale(ty, x)),
                Bin::Div => divide(sub(tx, scale(ty, v)), y),
                Bin::Pow => {
                    // y x^(y−1) where x carries a tangent; x^y ln x where y
                    // does and x > 0 (so 0^y stays finite), as the duals
                    let a = tx.map(|_| bin(Bin::Mul, y, bin(Bin::Pow, x, bin(Bin::Sub, y, one()))));
                    let ta = match a {
                        Some(a) => scale(tx, a),
                        None => None,
                    };
                    let tb = ty.map(|ty| {
                        let l = push(Op::Select(
                            k(0.0),
                            bin(Bin::Mul, v, un(Un::Log, x)),
                            bin(Bin::Gt, x, k(0.0)),
                        ));
                        bin(Bin::Mul, ty, l)
                    });
                    add(ta, tb)
                }
                // the side returned: o where o > self (the duals' max)
                Bin::Max => sel(tx, ty, bin(Bin::Gt, y, x)),
                Bin::Min => sel(tx, ty, bin(Bin::Lt, y, x)),
                Bin::Atan2 => {
                    let d = bin(Bin::Add, bin(Bin::Mul, x, x), bin(Bin::Mul, y, y));
                    divide(sub(scale(tx, y), scale(ty, x)), d)
                }
                _ => None,
            }
        }
        Op::Select(..) => sel(at[0], at[1], av[2]),
        Op::Clamp(..) => {
            // max(x, lo) then min(hi), as Real's clampr on the duals
            let (x, lo, hi) = (av[0], av[1], av[2]);
            let m = bin(Bin::Max, x, lo);
            let tm = sel(at[0], at[1], bin(Bin::Gt, lo, x));
            sel(tm, at[2], bin(Bin::Lt, hi, m))
        }
        Op::Fma(..) => add(add(scale(at[0], av[1]), scale(at[1], av[0])), at[2]),
        // a load curve: its slope (piecewise linear tables)
        Op::Slot(k, _) => scale(at[0], push(Op::SlotSlope(k, av[0]))),
        _ => None,
    }
}

/// The replay of a graph (see the module docs).
struct Forward<'a> {
    g: &'a Graph,
    nt: usize,
    /// Per node: the directions its tangent may be nonzero in (a bit each).
    dep: Vec<u64>,
    /// Per node: its value is needed.
    vlive: Vec<bool>,
    /// Per node: its tangent is needed.
    tlive: Vec<bool>,
    /// The seeds of the inputs (per direction).
    seeds: HashMap<Input, Vec<Option<Id>>>,
    memo: Vec<Option<Tan>>,
    /// Implicit roots by root: (probe, residual).
    roots: HashMap<Id, (Id, Id)>,
    /// Implicit roots by residual.
    by_residual: HashMap<Id, Vec<Id>>,
}

impl Forward<'_> {
    /// `dep`, `vlive` and `tlive` by fixed points (loops feed back).
    fn analyse(&mut self, results: &[Id]) {
        let g = self.g;
        let n = g.nodes.len();
        let bits = |t: &Vec<Option<Id>>| {
            t.iter()
                .enumerate()
                .fold(0u64, |m, (q, s)| if s.is_some() { m | (1 << q) } else { m })
        };
        loop {
            let mut changed = false;
            for id in 0..n {
                let op = &g.nodes[id];
                let mut d = match *op {
                    Op::Input(Input::Probe(_)) => 0,
                    Op::Input(i) => self.seeds.get(&i).map_or(0, bits),
                    Op::LoopVar(l, kk) => {
                        let lp = &g.loops[l as usize];
                        self.dep[lp.init[kk as usize] as usize]
                            | self.dep[lp.next[kk as usize] as usize]
                    }
                    Op::LoopOut(l, kk) => {
                        let lp = &g.loops[l as usize];
                        self.dep[lp.vars[kk as usize] as usize]
                            | self.dep[lp.next[kk as usize] as usize]
                    }
                    _ => float_args(op)
                        .iter()
                        .fold(0, |m, &a| m | self.dep[a as usize]),
                };
                if let Some(&(_, r)) = self.roots.get(&(id as Id)) {
                    d = self.dep[r as usize];
                }
                if d != self.dep[id] {
                    self.dep[id] = d;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        for &r in results {
            self.vlive[r as usize] = true;
            self.tlive[r as usize] = true;
        }
        loop {
            let mut changed = false;
            let mut set = |v: &mut Vec<bool>, a: Id| {
                if !v[a as usize] {
                    v[a as usize] = true;
                    changed = true;
                }
            };
            for id in (0..n).rev() {
                let op = g.nodes[id];
                let t = self.tlive[id] && self.dep[id] != 0;
                if t {
                    set(&mut self.vlive, id as Id);
                }
                if let Some(&(probe, r)) = self.roots.get(&(id as Id)) {
                    // the root's tangent reads the residual, not the iterations
                    if t {
                        set(&mut self.tlive, r);
                        set(&mut self.vlive, r);
                        set(&mut self.vlive, probe);
                    }
                } else if t {
                    for a in float_args(&op) {
                        set(&mut self.tlive, a);
                    }
                }
                match op {
                    Op::LoopOut(l, kk) => {
                        let lp = &g.loops[l as usize];
                        if self.vlive[id] {
                            // a loop is replayed whole
                            for &a in lp
                                .outs
                                .iter()
                                .chain(&lp.init)
                                .chain(&lp.next)
                                .chain(&lp.vars)
                                .chain(lp.exit.as_ref().map(|e| &e.0))
                                .chain(lp.guard.as_ref())
                            {
                                set(&mut self.vlive, a);
                            }
                        }
                        // (an implicit root's tangent is not the loop's)
                        if t && !self.roots.contains_key(&(id as Id)) {
                            set(&mut self.tlive, lp.vars[kk as usize]);
                            set(&mut self.tlive, lp.next[kk as usize]);
                        }
                    }
                    Op::LoopVar(l, kk) if t => {
                        let lp = &g.loops[l as usize];
                        set(&mut self.tlive, lp.init[kk as usize]);
                        set(&mut self.tlive, lp.next[kk as usize]);
                    }
                    Op::Input(Input::Probe(_)) if self.vlive[id] => {
                        // the probe's value is its root's
                        if let Some((&root, _)) =
                            self.roots.iter().find(|(_, &(p, _))| p == id as Id)
                        {
                            set(&mut self.vlive, root);
                        }
                    }
                    _ => {}
                }
                if self.vlive[id] {
                    for a in op.args() {
                        set(&mut self.vlive, a);
                    }
                    // a root in another root's residual: the derivative along
                    // that residual's probe reads this one's residual too
                    if let Some(&(probe, r)) = self.roots.get(&(id as Id)) {
                        set(&mut self.vlive, r);
                        set(&mut self.vlive, probe);
                    }
                }
            }
            if !changed {
                break;
            }
        }
    }

    /// The directions of node `id` whose tangent is recorded.
    fn wanted(&self, id: usize) -> u64 {
        if self.tlive[id] {
            self.dep[id]
        } else {
            0
        }
    }

    fn get(&self, id: Id) -> &Tan {
        self.memo[id as usize]
            .as_ref()
            .unwrap_or_else(|| panic!("node {id} replayed before its arguments"))
    }

    /// Replays the live nodes of `scope` in creation order.
    fn scope(&mut self, scope: Option<u32>) {
        for id in 0..self.g.nodes.len() {
            if self.vlive[id] && self.g.scope[id] == scope && self.memo[id].is_none() {
                self.node(id);
            }
        }
    }

    fn node(&mut self, id: usize) {
        let g = self.g;
        let op = g.nodes[id];
        let nt = self.nt;
        let want = self.wanted(id);
        let tan = match op {
            Op::Const(_) | Op::Bool(_) | Op::SlotIs(..) => Tan {
                v: push(op),
                t: vec![None; nt],
            },
            Op::Input(Input::Probe(_)) => {
                let root = self
                    .roots
                    .iter()
                    .find(|(_, &(p, _))| p == id as Id)
                    .map(|(&r, _)| r)
                    .expect("a probe's root");
                Tan {
                    v: self.get(root).v,
                    t: vec![None; nt],
                }
            }
            Op::Input(i) => {
                let s = self.seeds.get(&i);
                Tan {
                    v: push(op),
                    t: (0..nt)
                        .map(|q| {
                            if want & (1 << q) != 0 {
                                s.and_then(|s| s[q])
                            } else {
                                None
                            }
                        })
                        .collect(),
                }
            }
            Op::LoopOut(l, _) => {
                self.replay_loop(l);
                return;
            }
            Op::LoopVar(..) => unreachable!("a loop's carried values are set by its replay"),
            _ => {
                let args = op.args();
                let av: Vec<Id> = args.iter().map(|&a| self.get(a).v).collect();
                let v = push(remap(op, &av));
                let t = (0..nt)
                    .map(|q| {
                        if want & (1 << q) == 0 {
                            return None;
                        }
                        let at: Vec<Option<Id>> = args.iter().map(|&a| self.get(a).t[q]).collect();
                        rule(&op, v, &av, &at)
                    })
                    .collect();
                Tan { v, t }
            }
        };
        self.memo[id] = Some(tan);
        // a residual replayed: the tangents of its roots
        if let Some(roots) = self.by_residual.get(&(id as Id)).cloned() {
            for root in roots {
                self.implicit_tangent(root);
            }
        }
    }

    /// The tangents of implicit root `root` from its residual (replayed).
    fn implicit_tangent(&mut self, root: Id) {
        let (probe, r) = self.roots[&root];
        let want = self.wanted(root as usize);
        if self.memo[root as usize].is_none() || want == 0 {
            return;
        }
        let mut memo = HashMap::new();
        let gx = self.along(r, probe, &mut memo);
        let rt = self.get(r).t.clone();
        let t: Vec<Option<Id>> = (0..self.nt)
            .map(|q| {
                let tq = rt[q]?;
                if want & (1 << q) == 0 {
                    return None;
                }
                let gx = gx?;
                // −g_p / g_x, zero where g_x is zero or not finite
                let zero = bin(Bin::Eq, gx, k(0.0));
                let bad = bin(Bin::Or, zero, un(Un::Not, un(Un::IsFinite, gx)));
                let safe = push(Op::Select(gx, k(1.0), bad));
                let d = un(Un::Neg, bin(Bin::Div, tq, safe));
                Some(push(Op::Select(d, k(0.0), bad)))
            })
            .collect();
        self.memo[root as usize].as_mut().unwrap().t = t;
    }

    /// The derivative of old node `id` along the probe `probe` alone (the
    /// nodes are replayed already).
    fn along(&self, id: Id, probe: Id, memo: &mut HashMap<Id, Option<Id>>) -> Option<Id> {
        if id == probe {
            return Some(k(1.0));
        }
        // made before the probe: cannot read it
        if id < probe {
            return None;
        }
        if let Some(&d) = memo.get(&id) {
            return d;
        }
        let op = self.g.nodes[id as usize];
        // a root inside the residual (a curve's parameter solved by Newton):
        // its own implicit function, −(∂g/∂probe)/(∂g/∂root)
        if let Some(&(p_i, r_i)) = self.roots.get(&id) {
            let num = self.along(r_i, probe, memo);
            let d = num.and_then(|num| {
                let den = self.along(r_i, p_i, &mut HashMap::new())?;
                let zero = bin(Bin::Eq, den, k(0.0));
                let bad = bin(Bin::Or, zero, un(Un::Not, un(Un::IsFinite, den)));
                let safe = push(Op::Select(den, k(1.0), bad));
                let d = un(Un::Neg, bin(Bin::Div, num, safe));
                Some(push(Op::Select(d, k(0.0), bad)))
            });
            memo.insert(id, d);
            return d;
        }
        let d = match op {
            Op::LoopVar(..) | Op::LoopOut(..) => panic!(
                "an implicit root's residual runs a loop on its root: write the residual without one"
            ),
            _ if flat(&op) => None,
            Op::Input(_) => None,
            _ => {
                let args = op.args();
                let at: Vec<Option<Id>> = args
                    .iter()
                    .map(|&a| {
                        if float_args(&op).contains(&a) {
                            self.along(a, probe, memo)
                        } else {
                            None
                        }
                    })
                    .collect();
                if at.iter().all(Option::is_none) {
                    None
                } else {
                    let av: Vec<Id> = args.iter().map(|&a| self.get(a).v).collect();
                    rule(&op, self.get(id).v, &av, &at)
                }
            }
        };
        memo.insert(id, d);
        d
    }

    /// Replays loop `l` as one loop carrying its values and the tangents
    /// that are needed.
    fn replay_loop(&mut self, l: u32) {
        let g = self.g;
        let lp = &g.loops[l as usize];
        let nt = self.nt;
        // (carried value, direction) of each carried tangent
        let mut layout = vec![];
        for (kk, &var) in lp.vars.iter().enumerate() {
            let w = self.wanted(var as usize);
            for q in 0..nt {
                if w & (1 << q) != 0 {
                    layout.push((kk, q));
                }
            }
        }
        let mut init: Vec<Id> = lp.init.iter().map(|&a| self.get(a).v).collect();
        for &(kk, q) in &layout {
            init.push(self.get(lp.init[kk]).t[q].unwrap_or_else(|| k(0.0)));
        }
        let kn = lp.vars.len();
        // carried value kk of `ids` (values, then the layout's tangents)
        let unpack = |ids: &[Id], kk: usize| {
            let mut t = vec![None; nt];
            for (j, &(kj, q)) in layout.iter().enumerate() {
                if kj == kk {
                    t[q] = Some(ids[kn + j]);
                }
            }
            Tan { v: ids[kk], t }
        };
        let kind = match (lp.guard, lp.exit) {
            (Some(m), _) => Region::Branch(self.get(m).v),
            (None, e) => Region::Loop {
                min: e.map_or(0, |e| e.1),
            },
        };
        let outs = region_of(kind, lp.n, init, |vars| {
            for (kk, &var) in lp.vars.iter().enumerate() {
                self.memo[var as usize] = Some(unpack(&vars, kk));
            }
            self.scope(Some(l));
            let mut next: Vec<Id> = lp.next.iter().map(|&a| self.get(a).v).collect();
            for &(kk, q) in &layout {
                next.push(self.get(lp.next[kk]).t[q].unwrap_or_else(|| k(0.0)));
            }
            (next, lp.exit.map(|e| self.get(e.0).v))
        });
        for (kk, &out) in lp.outs.iter().enumerate() {
            self.memo[out as usize] = Some(unpack(&outs, kk));
        }
    }
}

/// `op` with its arguments replaced by `av` (in [`Op::args`] order).
fn remap(op: Op, av: &[Id]) -> Op {
    match op {
        Op::Un(u, _) => Op::Un(u, av[0]),
        Op::Slot(k, _) => Op::Slot(k, av[0]),
        Op::SlotSlope(k, _) => Op::SlotSlope(k, av[0]),
        Op::Bin(b, ..) => Op::Bin(b, av[0], av[1]),
        Op::Select(..) => Op::Select(av[0], av[1], av[2]),
        Op::Clamp(..) => Op::Clamp(av[0], av[1], av[2]),
        Op::Fma(..) => Op::Fma(av[0], av[1], av[2]),
        other => other,
    }
}

/// Replays `results` of graph `g` into the running trace with `nt`
/// tangents per node: `seeds` gives each input's tangent node per
/// direction (`None`: zero; an input not in it has none). Call inside
/// [`super::trace`] (a new graph).
pub fn forward(
    g: &Graph,
    results: &[Id],
    nt: usize,
    seeds: HashMap<Input, Vec<Option<Id>>>,
) -> Vec<Tan> {
    assert!(nt <= 64, "at most 64 tangent directions");
    let n = g.nodes.len();
    let mut roots = HashMap::new();
    let mut by_residual: HashMap<Id, Vec<Id>> = HashMap::new();
    for &(root, probe, r) in &g.implicits {
        roots.insert(root, (probe, r));
        by_residual.entry(r).or_default().push(root);
    }
    let mut f = Forward {
        g,
        nt,
        dep: vec![0; n],
        vlive: vec![false; n],
        tlive: vec![false; n],
        seeds,
        memo: vec![None; n],
        roots,
        by_residual,
    };
    f.analyse(results);
    f.scope(None);
    results.iter().map(|&r| f.get(r).clone()).collect()
}
