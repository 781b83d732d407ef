//! A model's WGSL generated from its Rust (issue 25, item 1): the model
//! code runs once on [`Sym`], a [`Real`] that records each operation into
//! an expression graph ([`graph`]) instead of computing it, and the graph
//! is printed as the model's WGSL entry points ([`emit`]): `model_init`,
//! `model_deriv`, `model_outputs`, `model_force_scale` and
//! `model_clamped`, with the hand-written files' signatures, so the
//! generated text replaces the model's own part of the module that
//! [`crate::shader::module_source`] assembles (the prelude, `paths.wgsl`,
//! `integrate.wgsl` and `driver.wgsl` stay hand-written).
//!
//! Every model is generated: there is no hand-written model WGSL.
//! `tests/all/traced.rs` checks the generated functions against the Rust
//! at `f32` point by point on llvmpipe, and `hillbatch shader MODEL` prints
//! the generated text. The design is in `docs/design.md` ("Generated WGSL:
//! the tracer").

pub mod emit;
pub mod forward;
pub mod gradient;
pub mod graph;

pub use emit::{block, f32_literal, Ret};
pub use graph::{trace, trace_held, Graph, Input, Sym, SymMask};

use crate::model::{
    At, CurveSlot, Curves, Inputs, Model, ModelId, MAX_CHANNELS, MAX_CURVE_SLOTS, MAX_STATE,
};
use crate::real::Real;
use std::fmt::Write as _;

/// The traced arguments of a model function: parameter slots, inputs and
/// state, each an [`Input`] node of the running trace.
struct Args {
    p: Vec<Sym>,
    inp: Inputs<Sym>,
    x: [Sym; MAX_STATE],
}

fn args(n_params: usize) -> Args {
    Args {
        p: (0..n_params)
            .map(|k| Sym::input(Input::Param(k as u16)))
            .collect(),
        inp: Inputs {
            t: Sym::input(Input::T),
            length: Sym::input(Input::Length),
            velocity: Sym::input(Input::Velocity),
            drive: Sym::input(Input::Drive),
        },
        x: std::array::from_fn(|k| Sym::input(Input::State(k as u8))),
    }
}

/// The curves a traced model reads: every slot traced (the generated WGSL
/// reads the run's slots through `slot_eval` and `slot_mode`).
fn traced_curves() -> Curves<'static, Sym> {
    Curves {
        slots: [CurveSlot {
            mode: crate::model::CURVE_TRACED,
            off: 0,
            len: 0,
            value: Sym::zero(),
        }; MAX_CURVE_SLOTS],
        tables: &[],
    }
}

fn outputs_ret(o: crate::model::Outputs<Sym>) -> Ret {
    Ret::Outputs {
        force: o.force.0,
        ch: o.channels.iter().map(|s| s.0).collect(),
        state: o.state.map(|s| s.0),
    }
}

/// The trace of `M::init_at`: with a given state (`Input::Given`) or the
/// model's own initialisation; the four state entries.
pub(crate) fn traced_init<M: Model>(with_given: bool) -> (Graph, [graph::Id; 4]) {
    let np = M::info().params.len();
    trace(|| {
        let a = args(np);
        let given: [Sym; MAX_STATE] = std::array::from_fn(|k| Sym::input(Input::Given(k as u8)));
        let cv = traced_curves();
        let at = At {
            p: &a.p,
            cv: &cv,
            inp: &a.inp,
            x: &a.x,
        };
        M::init_at(at, with_given.then_some(&given)).map(|v| v.0)
    })
}

/// The trace of `M::deriv`: the four state rates; with `held`, the
/// model's held values read from and stored to `model_held` (the values'
/// trace; the gradient's holds nothing, [`Real::held`]).
pub(crate) fn traced_deriv<M: Model>(held: bool) -> (Graph, [graph::Id; 4]) {
    let np = M::info().params.len();
    let f = || {
        let a = args(np);
        M::deriv(&a.p, &traced_curves(), &a.inp, &a.x).map(|v| v.0)
    };
    if held {
        trace_held(f)
    } else {
        trace(f)
    }
}

/// The trace of the force `M::outputs` reports.
pub(crate) fn traced_force<M: Model>() -> (Graph, graph::Id) {
    let np = M::info().params.len();
    trace(|| {
        let a = args(np);
        M::outputs(&a.p, &traced_curves(), &a.inp, &a.x).force.0
    })
}

/// The generated WGSL of model `M`: its five entry points.
pub fn model_wgsl<M: Model>() -> String {
    let info = M::info();
    let np = info.params.len();
    let names: Vec<String> = info
        .params
        .iter()
        .map(|p| crate::wgsl::param_field_name(p.name))
        .collect();
    let mut s = format!(
        "// model {id}: generated from src/models/{file}.rs by src/trace (`hillbatch shader {id}`): \
         do not edit\n",
        id = info.id,
        file = info.id.replace('-', "_"),
    );
    let sig = "p: Params, inp: Inputs, x: vec4<f32>";

    // model_init: the given state's block, then the model's own
    let (g_given, r_given) = traced_init::<M>(true);
    let (g_init, r_init) = traced_init::<M>(false);
    let _ = writeln!(
        s,
        "\nfn model_init(p: Params, inp: Inputs, given: vec4<f32>, has_given: bool) -> vec4<f32> {{\n    \
         if (has_given) {{\n{}    }}\n{}}}",
        block(&g_given, &names, &Ret::Vec4(r_given), "g", 8),
        block(&g_init, &names, &Ret::Vec4(r_init), "", 4),
    );

    // what the model keeps between evaluations: model_held, set by model_reset
    let (g, n_held) = trace_held(|| {
        let w = M::held_reset(&args(np).p);
        Sym::held_store(&w);
        w.len()
    });
    if n_held > 0 {
        let _ = writeln!(
            s,
            "\n// what the evaluations of this invocation hand on (Model::held_reset), set by \
             model_reset before every step's outputs\nvar<private> model_held: array<f32, {n_held}>;\n\
             \nfn model_reset(p: Params) {{\n{}}}",
            block(&g, &names, &Ret::Unit, "", 4)
        );
    }

    // model_deriv, model_outputs, model_clamped: one evaluation each
    let (g, r) = traced_deriv::<M>(true);
    let _ = writeln!(
        s,
        "\nfn model_deriv({sig}) -> vec4<f32> {{\n{}}}",
        block(&g, &names, &Ret::Vec4(r), "", 4)
    );
    let (g, r) = trace_held(|| {
        let a = args(np);
        outputs_ret(M::outputs(&a.p, &traced_curves(), &a.inp, &a.x))
    });
    debug_assert!(matches!(&r, Ret::Outputs { ch, .. } if ch.len() == MAX_CHANNELS));
    let _ = writeln!(
        s,
        "\nfn model_outputs({sig}) -> Outputs {{\n{}}}",
        block(&g, &names, &r, "", 4)
    );
    // (held values are starting points: the clamped test keeps none)
    let (g, r) = trace(|| {
        let a = args(np);
        M::clamped(&a.p, &traced_curves(), &a.inp, &a.x).0
    });
    let _ = writeln!(
        s,
        "\nfn model_clamped({sig}) -> bool {{\n{}}}",
        block(&g, &names, &Ret::Bool(r), "", 4)
    );

    // model_force_scale
    let (g, r) = trace(|| M::force_scale(&args(np).p).0);
    let _ = writeln!(
        s,
        "\nfn model_force_scale(p: Params) -> f32 {{\n{}}}",
        block(&g, &names, &Ret::F32(r), "", 4)
    );
    s
}

/// The generated WGSL of `model`'s own part (what
/// [`crate::shader::module_source`] assembles the module around).
pub fn generated_wgsl(model: ModelId) -> String {
    use crate::models::*;
    match model {
        ModelId::Martins1998 => model_wgsl::<martins1998::Martins1998>(),
        ModelId::LinearHill => model_wgsl::<linear_hill::LinearHill>(),
        ModelId::DeGroote2016 => model_wgsl::<degroote2016::DeGroote2016>(),
        ModelId::Mujoco => model_wgsl::<mujoco::Mujoco>(),
        ModelId::LifemodSimple => model_wgsl::<lifemod_simple::LifemodSimple>(),
        ModelId::LifemodHill => model_wgsl::<lifemod_hill::LifemodHill>(),
        ModelId::Thelen2003 => model_wgsl::<thelen2003::Thelen2003>(),
        ModelId::Haeufle2014 => model_wgsl::<haeufle2014::Haeufle2014>(),
        ModelId::LifemodPid => model_wgsl::<lifemod_pid::LifemodPid>(),
        ModelId::LsdynaMat15 => model_wgsl::<lsdyna_mat15::LsdynaMat15>(),
        ModelId::Millard2012 => model_wgsl::<millard2012::Millard2012>(),
    }
}
