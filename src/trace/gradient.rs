//! A model's gradient WGSL, generated from the same traces as its values
//! (issue 25, item 3): [`super::forward`] replays the traces of
//! `init_at`, `deriv` and the force of `outputs` with one tangent per
//! varied parameter (`NT` of them, a module per set of varied parameters),
//! and this file prints them as `model_init_t`, `model_deriv_t` and
//! `model_force_t` on the structs `DState` (the state and its tangents) and
//! `DF` (a value and its tangents), with the small tangent-sized helpers
//! the hand-written session driver (`shaders/grad_driver.wgsl`) calls.
//! Every helper is straight-line code: llvmpipe counts loop iterations
//! against its limit, and a loop over the tangents in every substep would
//! shorten the time segments.

use super::emit::{block, Ret};
use super::forward::{forward, Tan};
use super::graph::{push, trace, Graph, Id, Input, Op};
use super::{traced_deriv, traced_force, traced_init};
use crate::model::{Model, ModelId, MAX_STATE};
use std::collections::HashMap;
use std::fmt::Write as _;

/// The seeds of the varied parameters (direction `q` is parameter
/// `vary[q]`, tangent 1) and, with `state`, of the state (its tangent
/// arguments `xt[q]`), and with `load` of the length and velocity inputs
/// (`lt[q]`: under a load they are the load's state).
fn seeds(vary: &[usize], np: usize, state: bool, load: bool) -> HashMap<Input, Vec<Option<Id>>> {
    let nt = vary.len();
    let one = push(Op::Const(1.0f32.to_bits()));
    let mut s = HashMap::new();
    for k in 0..np {
        let t: Vec<Option<Id>> = vary.iter().map(|&v| (v == k).then_some(one)).collect();
        if t.iter().any(Option::is_some) {
            s.insert(Input::Param(k as u16), t);
        }
    }
    if state {
        for k in 0..MAX_STATE {
            let t = (0..nt)
                .map(|q| Some(push(Op::Input(Input::StateT(k as u8, q as u8)))))
                .collect();
            s.insert(Input::State(k as u8), t);
        }
    }
    if load {
        for (k, i) in [Input::Length, Input::Velocity].into_iter().enumerate() {
            let t = (0..nt)
                .map(|q| Some(push(Op::Input(Input::InputT(k as u8, q as u8)))))
                .collect();
            s.insert(i, t);
        }
    }
    s
}

/// The tangents of `t`, zero where there is none.
fn dense(t: &Tan) -> Vec<Id> {
    let zero = push(Op::Const(0.0f32.to_bits()));
    t.t.iter().map(|d| d.unwrap_or(zero)).collect()
}

/// The forward replay of `roots` of `g` into a new graph: the graph and
/// the replayed roots.
fn replay(
    g: &Graph,
    roots: &[Id],
    vary: &[usize],
    np: usize,
    state: bool,
    load: bool,
) -> (Graph, Vec<(Id, Vec<Id>)>) {
    trace(|| {
        let s = seeds(vary, np, state, load);
        forward(g, roots, vary.len(), s)
            .iter()
            .map(|t| (t.v, dense(t)))
            .collect()
    })
}

fn dstate(r: &[(Id, Vec<Id>)], nt: usize) -> Ret {
    Ret::DState {
        v: std::array::from_fn(|k| r[k].0),
        t: (0..nt)
            .map(|q| std::array::from_fn(|k| r[k].1[q]))
            .collect(),
    }
}

/// The gradient functions of model `M` for the varied parameter slots
/// `vary` (1 to 64 of them); with `load`, the length and velocity inputs
/// carry tangents (`lt`, the load's state).
pub fn model_gradient_wgsl<M: Model>(vary: &[usize], load: bool) -> String {
    let info = M::info();
    let np = info.params.len();
    let nt = vary.len();
    assert!((1..=64).contains(&nt), "1 to 64 varied parameters");
    let names: Vec<String> = info
        .params
        .iter()
        .map(|p| crate::wgsl::param_field_name(p.name))
        .collect();
    let varied: Vec<&str> = vary.iter().map(|&k| info.params[k].name).collect();
    let mut s = format!(
        "// model {id}: forward-mode tangents generated from src/models/{file}.rs by src/trace \
         (`hillbatch shader {id} --gradient --vary {v}`): do not edit\n",
        id = info.id,
        file = info.id.replace('-', "_"),
        v = varied.join(","),
    );
    let sig =
        "p: Params, inp: Inputs, x: vec4<f32>, xt: array<vec4<f32>, NT>, lt: array<vec2<f32>, NT>";

    // model_init_t: the given state's block, then the model's own
    let mut init = vec![];
    for given in [true, false] {
        let (g, r) = traced_init::<M>(given);
        let (g1, t) = replay(&g, &r, vary, np, false, false);
        init.push((g1, dstate(&t, nt)));
    }
    let _ = writeln!(
        s,
        "\nfn model_init_t(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> DState {{\n    \
         if (has_given) {{\n{}    }}\n{}}}",
        block(&init[0].0, &names, &init[0].1, "g", 8),
        block(&init[1].0, &names, &init[1].1, "", 4),
    );
    // model_deriv_t and model_force_t: on the state and its tangents
    let (g, r) = traced_deriv::<M>(false);
    let (g1, t) = replay(&g, &r, vary, np, true, load);
    let _ = writeln!(
        s,
        "\nfn model_deriv_t({sig}) -> DState {{\n{}}}",
        block(&g1, &names, &dstate(&t, nt), "", 4)
    );
    let (g, r) = traced_force::<M>();
    let (g1, t) = replay(&g, &[r], vary, np, true, load);
    let ret = Ret::DF {
        v: t[0].0,
        t: t[0].1.clone(),
    };
    let _ = writeln!(
        s,
        "\nfn model_force_t({sig}) -> DF {{\n{}}}",
        block(&g1, &names, &ret, "", 4)
    );
    s
}

/// The gradient functions of `model` for the varied parameter slots
/// `vary`, with `load` when the protocol has a mechanical load.
pub fn gradient_wgsl(model: ModelId, vary: &[usize], load: bool) -> String {
    use crate::models::*;
    match model {
        ModelId::Martins1998 => model_gradient_wgsl::<martins1998::Martins1998>(vary, load),
        ModelId::LinearHill => model_gradient_wgsl::<linear_hill::LinearHill>(vary, load),
        ModelId::DeGroote2016 => model_gradient_wgsl::<degroote2016::DeGroote2016>(vary, load),
        ModelId::Mujoco => model_gradient_wgsl::<mujoco::Mujoco>(vary, load),
        ModelId::LifemodSimple => model_gradient_wgsl::<lifemod_simple::LifemodSimple>(vary, load),
        ModelId::LifemodHill => model_gradient_wgsl::<lifemod_hill::LifemodHill>(vary, load),
        ModelId::Thelen2003 => model_gradient_wgsl::<thelen2003::Thelen2003>(vary, load),
        ModelId::Haeufle2014 => model_gradient_wgsl::<haeufle2014::Haeufle2014>(vary, load),
        ModelId::LifemodPid => model_gradient_wgsl::<lifemod_pid::LifemodPid>(vary, load),
        ModelId::LsdynaMat15 => model_gradient_wgsl::<lsdyna_mat15::LsdynaMat15>(vary, load),
        ModelId::Millard2012 => model_gradient_wgsl::<millard2012::Millard2012>(vary, load),
    }
}

/// The words the session's gradient driver carries from one time segment
/// to the next, per candidate, for `nt` tangents (word `w` of candidate `i`
/// of `n` at `w * n + i`): the state and its tangents, then the last
/// force, the weighted SSE, the peak and the impulse (each a value and its
/// tangents), the status and the step reached.
#[derive(Debug, Clone, Copy)]
pub struct GradWords {
    /// Tangents.
    pub nt: usize,
}

impl GradWords {
    /// First word of the state (4 words), then its tangents (4 per direction).
    pub const X: usize = 0;
    /// First word of the state's tangents.
    pub fn xt(self) -> usize {
        4
    }
    fn df(self, j: usize) -> usize {
        4 + 4 * self.nt + j * (1 + self.nt)
    }
    /// Word 1 while the candidate is finite and within the divergence limit.
    pub fn ok(self) -> usize {
        self.df(4)
    }
    /// The step reached.
    pub fn reached(self) -> usize {
        self.ok() + 1
    }
    /// Words per candidate.
    pub fn count(self) -> usize {
        self.reached() + 1
    }
    /// The WGSL constants `GS_*`.
    pub fn wgsl(self) -> String {
        let mut s = String::new();
        let mut c = |name: &str, v: usize| {
            let _ = writeln!(s, "const {name}: u32 = {v}u;");
        };
        c("GS_X", Self::X);
        c("GS_XT", self.xt());
        for (j, name) in ["GS_PREV", "GS_ACC", "GS_PEAK", "GS_IMPULSE"]
            .iter()
            .enumerate()
        {
            c(name, self.df(j));
        }
        c("GS_OK", self.ok());
        c("GS_REACHED", self.reached());
        c("GS_COUNT", self.count());
        s
    }
}

/// The tangent-sized declarations and helpers of the session's gradient
/// driver for `nt` tangents: `NT`, `DState`, `DF`, their arithmetic and
/// their words in `gstate` and `out`, all written out per tangent.
pub fn helpers(nt: usize) -> String {
    let q = 0..nt;
    let each = |f: &dyn Fn(usize) -> String| q.clone().map(f).collect::<Vec<_>>().join(", ");
    let lines = |f: &dyn Fn(usize) -> String| q.clone().map(f).collect::<Vec<_>>().join("\n");
    let comps = ["x", "y", "z", "w"];
    let mut s = String::new();
    let _ = writeln!(
        s,
        "const NT: u32 = {nt}u;\nconst OUT_STRIDE: u32 = {}u;",
        nt + 1
    );
    s.push_str(&GradWords { nt }.wgsl());
    let _ = writeln!(
        s,
        "struct DState {{\n    v: vec4<f32>,\n    t: array<vec4<f32>, NT>,\n}}\n\
         struct DF {{\n    v: f32,\n    t: array<f32, NT>,\n}}\n"
    );
    let _ = writeln!(
        s,
        "// x + h k\nfn ds_axpy(x: DState, h: f32, k: DState) -> DState {{\n    \
         return DState(x.v + h * k.v, array<vec4<f32>, NT>({}));\n}}\n",
        each(&|q| format!("x.t[{q}] + h * k.t[{q}]"))
    );
    let _ = writeln!(
        s,
        "// x + sixth (k1 + 2 (k2 + k3) + k4), rk4's update\n\
         fn ds_rk4(x: DState, k1: DState, k2: DState, k3: DState, k4: DState, sixth: f32) -> DState {{\n    \
         return DState(x.v + sixth * ((k1.v + 2.0 * (k2.v + k3.v)) + k4.v), array<vec4<f32>, NT>({}));\n}}\n",
        each(&|q| format!(
            "x.t[{q}] + sixth * ((k1.t[{q}] + 2.0 * (k2.t[{q}] + k3.t[{q}])) + k4.t[{q}])"
        ))
    );
    let _ = writeln!(
        s,
        "// the tangents of the inputs length and velocity: the load's state (zero without one)\n\
         fn ds_lt(x: DState) -> array<vec2<f32>, NT> {{\n    \
         if (HAS_LOAD == 0u) {{\n        return array<vec2<f32>, NT>();\n    }}\n    \
         return array<vec2<f32>, NT>({});\n}}\n",
        each(&|q| format!("vec2<f32>(x.t[{q}][NS], x.t[{q}][NS + 1u])"))
    );
    let _ = writeln!(
        s,
        "// the load's rows of the derivative d at x: position rate = velocity, velocity rate =\n\
         // (external force - muscle force f) / mass\n\
         fn ds_load(d: DState, x: DState, f: DF, ld: Load, s: f32) -> DState {{\n    \
         var r = d;\n    r.v[NS] = x.v[NS + 1u];\n    \
         r.v[NS + 1u] = (load_force(ld, s, x.v[NS], x.v[NS + 1u]) - f.v) / ld.mass;\n{}\n    return r;\n}}\n",
        lines(&|q| format!(
            "    r.t[{q}][NS] = x.t[{q}][NS + 1u];\n    \
             r.t[{q}][NS + 1u] = (-ld.stiffness * x.t[{q}][NS] - ld.damping * x.t[{q}][NS + 1u] - f.t[{q}]) / ld.mass;"
        ))
    );
    let _ = writeln!(
        s,
        "// semi-implicit euler: x + h k, the load's position with its new velocity\n\
         fn ds_semi(x: DState, h: f32, k: DState) -> DState {{\n    var r = ds_axpy(x, h, k);\n    \
         if (HAS_LOAD == 0u) {{\n        return r;\n    }}\n    \
         r.v[NS] = x.v[NS] + h * (x.v[NS + 1u] + h * k.v[NS + 1u]);\n{}\n    return r;\n}}\n",
        lines(&|q| format!(
            "    r.t[{q}][NS] = x.t[{q}][NS] + h * (x.t[{q}][NS + 1u] + h * k.t[{q}][NS + 1u]);"
        ))
    );
    let _ = writeln!(
        s,
        "// value v with the tangents sa a + sb b\nfn df_lin(v: f32, a: DF, sa: f32, b: DF, sb: f32) -> DF {{\n    \
         return DF(v, array<f32, NT>({}));\n}}\n",
        each(&|q| format!("sa * a.t[{q}] + sb * b.t[{q}]"))
    );
    let _ = writeln!(
        s,
        "fn gs_put_ds(n: u32, i: u32, x: DState) {{\n{}\n{}\n}}\n",
        (0..4)
            .map(|c| format!(
                "    gstate[(GS_X + {c}u) * n + i] = bitcast<u32>(x.v.{});",
                comps[c]
            ))
            .collect::<Vec<_>>()
            .join("\n"),
        lines(&|q| (0..4)
            .map(|c| format!(
                "    gstate[(GS_XT + {}u) * n + i] = bitcast<u32>(x.t[{q}].{});",
                4 * q + c,
                comps[c]
            ))
            .collect::<Vec<_>>()
            .join("\n"))
    );
    let w = |k: String| format!("bitcast<f32>(gstate[({k}) * n + i])");
    let _ = writeln!(
        s,
        "fn gs_get_ds(n: u32, i: u32) -> DState {{\n    return DState(vec4<f32>({}), array<vec4<f32>, NT>({}));\n}}\n",
        (0..4).map(|c| w(format!("GS_X + {c}u"))).collect::<Vec<_>>().join(", "),
        each(&|q| format!(
            "vec4<f32>({})",
            (0..4).map(|c| w(format!("GS_XT + {}u", 4 * q + c))).collect::<Vec<_>>().join(", ")
        ))
    );
    let _ = writeln!(
        s,
        "fn gs_put_df(wd: u32, n: u32, i: u32, v: DF) {{\n    gstate[wd * n + i] = bitcast<u32>(v.v);\n{}\n}}\n",
        lines(&|q| format!("    gstate[(wd + {}u) * n + i] = bitcast<u32>(v.t[{q}]);", q + 1))
    );
    let _ = writeln!(
        s,
        "fn gs_get_df(wd: u32, n: u32, i: u32) -> DF {{\n    return DF({}, array<f32, NT>({}));\n}}\n",
        w("wd".into()),
        each(&|q| w(format!("wd + {}u", q + 1)))
    );
    let _ = writeln!(
        s,
        "// the objective and its tangents of candidate i\nfn out_put(i: u32, o: DF) {{\n    out[i * OUT_STRIDE] = o.v;\n{}\n}}",
        lines(&|q| format!("    out[i * OUT_STRIDE + {}u] = o.t[{q}];", q + 1))
    );
    s
}
