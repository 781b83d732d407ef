//! MuJoCo muscle: reference, parity and bad-input tests.
//!
//! Reference values come from MuJoCo's own tests
//! (`test/engine/engine_util_misc_test.cc`: `Sigmoid`, `SmoothMuscleDynamics`,
//! `MuscleGainLength`) and from the piecewise definitions of
//! `src/engine/engine_util_misc.c` worked by hand (never from this crate's
//! output).

use crate::common::*;
use approx::relative_eq;
use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::models::mujoco::*;
use hillbatch::{
    workload, Error, ModelId, Path, PathSet, Population, Protocol, Record, Results, Status, Values,
};
use proptest::prelude::*;

const M: ModelId = ModelId::Mujoco;

/// Asserts `got ≈ want` (approx: within `epsilon` absolute or `max_relative`).
fn check(what: &str, got: f64, want: f64, max_relative: f64, epsilon: f64) {
    assert!(
        relative_eq!(got, want, max_relative = max_relative, epsilon = epsilon),
        "{what}: got {got}, want {want} (max_relative {max_relative}, epsilon {epsilon})"
    );
}

/// (relative, absolute) tolerance of a backend for run checks (the
/// isometric and ramp checks below scale it). Measured on AMD EPYC at
/// 907e87c, as the worst check's share of the former bounds (1e-6, 1e-9)
/// and (1e-4, 1e-5): cpu-f64 1.7e-9 (2.3e-12 N of the force, a few ulps),
/// cpu-f32 and gpu 8.3e-3 (gpu f_L, 4.2e-7). The f32 paths are held at 5x
/// (another CPU's lanes or GPU may round differently); cpu-f64 not at 3x
/// (5e-15, a few ulps, where another libm or compiler could decide) but at
/// 1e-13 relative, 1e-16 absolute.
fn tol(backend: &str) -> (f64, f64) {
    if backend == "cpu-f64" {
        (1e-13, 1e-16)
    } else {
        (4.2e-6, 4.2e-7)
    }
}

fn traj(res: &Results, name: &str, r: usize, i: usize) -> f64 {
    let t = res.trajectories.as_ref().expect("trajectories recorded");
    let c = t
        .channels
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("channel {name} not recorded"));
    t.get(c, r, i)
}

/// The MJCF defaults, by name.
fn default(name: &str) -> f64 {
    let info = M.info();
    info.params[info.param_index(name).unwrap()].default
}

// W-mujoco's muscle (the defaults): L0 = 0.1/0.3 m, L = 0.75 + (len - 0.25)/L0.
const L0: f64 = 0.1 / 0.3;
fn len_at(l_norm: f64) -> f64 {
    0.25 + (l_norm - 0.75) * L0
}

// ------------------------------------------------------- MuJoCo's own tests

/// `TEST_F(MujocoTest, MuscleGainLength)`: lmin 0.5, lmax 1.5.
#[test]
fn mujoco_gain_length_matches_mujoco_test() {
    let cases = [
        (0.0, 0.0),
        (0.5, 0.0),
        (0.75, 0.5),
        (1.0, 1.0),
        (1.25, 0.5),
        (1.5, 0.0),
        (2.0, 0.0),
    ];
    for (l, want) in cases {
        let got = mju_muscle_gain_length(l, 0.5, 1.5);
        assert_eq!(got, want, "mju_muscleGainLength({l}, 0.5, 1.5)");
        let got32 = mju_muscle_gain_length(l as f32, 0.5, 1.5);
        assert_eq!(
            got32 as f64, want,
            "f32 mju_muscleGainLength({l}, 0.5, 1.5)"
        );
    }
}

/// `TEST_F(MujocoTest, Sigmoid)`: values and finite-difference derivatives.
#[test]
fn mujoco_sigmoid_matches_mujoco_test() {
    for (x, want) in [(-1.0, 0.0), (0.0, 0.0), (0.5, 0.5), (1.0, 1.0), (2.0, 1.0)] {
        assert_eq!(mju_sigmoid(x), want, "mju_sigmoid({x})");
    }
    let dx: f64 = 1e-7;
    let d0 = (mju_sigmoid(0.0 + dx) - mju_sigmoid(0.0)) / dx;
    assert!(d0.abs() <= dx, "sigmoid'(0) = {d0}");
    let d1 = (mju_sigmoid(1.0) - mju_sigmoid(1.0 - dx)) / dx;
    assert!(d1.abs() <= dx, "sigmoid'(1) = {d1}");
    let x: f64 = 0.5;
    let d = (mju_sigmoid(x + dx) - mju_sigmoid(x - dx)) / (2.0 * dx);
    let want = 30.0 * x * x * x * x - 60.0 * x * x * x + 30.0 * x * x;
    assert!((d - want).abs() <= dx, "sigmoid'(0.5) = {d}, want {want}");
}

/// The test's `muscleDynamicsMillard` (MuJoCo's pre-smoothing dynamics).
fn millard(ctrl: f64, act: f64, tau_act: f64, tau_deact: f64) -> f64 {
    let ctrlclamp = ctrl.clamp(0.0, 1.0);
    let actclamp = act.clamp(0.0, 1.0);
    let tau = if ctrlclamp > act {
        tau_act * (0.5 + 1.5 * actclamp)
    } else {
        tau_deact / (0.5 + 1.5 * actclamp)
    };
    (ctrlclamp - act) / tau.max(1e-15)
}

/// `TEST_F(MujocoTest, SmoothMuscleDynamics)`.
#[test]
fn mujoco_smooth_dynamics_matches_mujoco_test() {
    let (ta, td) = (0.01, 0.04);
    // exact equality if tau_smooth = 0
    let grid = [-0.1, 0.0, 0.4, 0.5, 1.0, 1.1];
    for ctrl in grid {
        for act in grid {
            let want = millard(ctrl, act, ta, td);
            let got = mju_muscle_dynamics(ctrl, act, ta, td, 0.0);
            assert_eq!(got, want, "ctrl {ctrl}, act {act}");
        }
    }
    // positive tau_smooth: beyond half the width from act, the hard switch
    let tau_smooth = 0.2;
    let act = 0.5;
    let eps = 1e-6;
    for ctrl in [0.4 - eps, 0.6 + eps] {
        let want = millard(ctrl, act, ta, td);
        let got = mju_muscle_dynamics(ctrl, act, ta, td, tau_smooth);
        assert_eq!(got, want, "smooth: ctrl {ctrl}, act {act}");
    }
    // right in the middle: the average of the time constants
    let (tau_act, tau_deact) = (0.2, 0.3);
    for dctrl in [0.0, 0.1, 0.2, 1.0, 1.1] {
        let lower = mju_muscle_dynamics_timescale(-dctrl, tau_act, tau_deact, tau_smooth);
        let upper = mju_muscle_dynamics_timescale(dctrl, tau_act, tau_deact, tau_smooth);
        check(
            &format!("timescale symmetry at dctrl {dctrl}"),
            0.5 * (upper + lower),
            0.5 * (tau_act + tau_deact),
            1e-15,
            1e-16,
        );
    }
}

// ------------------------------------------- hand-derived curve breakpoints
// Tolerances of the breakpoint and normalisation checks below are deliberate
// statements, not 3x a measurement: each compares the model's f64 function
// with values worked out by hand from MuJoCo's formulas; measured on AMD
// EPYC at 907e87c they agree to a few ulps (at most 1.7e-3 of the bound,
// 1e-12 absolute on the bias in N). 1e-12 to 1e-15 relative says "the same
// formula to f64 round-off", with room for another libm's exp/pow (an ulp or
// more a call); MuJoCo's own tests above are compared exactly (assert_eq),
// as MuJoCo's are.

#[test]
fn mujoco_curves_at_breakpoints() {
    let (lmin, lmax, fpmax, fvmax) = (0.5, 1.6, 1.3, 1.2);
    let (a, b) = (0.75, 1.3); // (lmin + 1)/2, (1 + lmax)/2
    let fl = |l: f64| mju_muscle_gain_length(l, lmin, lmax);
    for (l, want) in [
        (0.3, 0.0),
        (lmin, 0.0),
        (0.5 * (lmin + a), 0.125), // x = 1/2 on the rising half-quadratic
        (a, 0.5),
        (0.875, 0.875), // 1 - 0.5 (1/2)^2
        (1.0, 1.0),
        (1.15, 0.875),
        (b, 0.5),
        (1.45, 0.125),
        (lmax, 0.0),
        (2.0, 0.0),
    ] {
        check(&format!("FL({l})"), fl(l), want, 1e-12, 1e-14);
    }
    let y = fvmax - 1.0;
    let fv = |v: f64| mju_muscle_gain_velocity(v, fvmax);
    for (v, want) in [
        (-3.0, 0.0),
        (-1.0, 0.0),
        (-0.5, 0.25),
        (0.0, 1.0),
        (0.5 * y, fvmax - 0.25 * y), // fvmax - (y/2)^2/y
        (y, fvmax),
        (5.0, fvmax),
    ] {
        check(&format!("FV({v})"), fv(v), want, 1e-12, 1e-14);
    }
    let fp = |l: f64| mju_muscle_bias_length(l, lmax, fpmax);
    for (l, want) in [
        (0.6, 0.0),
        (1.0, 0.0),
        (1.15, fpmax / 8.0), // x = 1/2: fpmax (1/2)(1/4)
        (b, 0.5 * fpmax),
        (lmax, 1.5 * fpmax), // linear: (lmax - b)/(b - 1) = 1
        (b + 2.0 * (b - 1.0), 2.5 * fpmax),
    ] {
        check(&format!("FP({l})"), fp(l), want, 1e-12, 1e-14);
    }
    // the same through Model::curve with the default parameters
    let p = M.info().defaults();
    let cv = hillbatch::model::Curves {
        slots: [hillbatch::model::CurveSlot {
            mode: 3,
            off: 0,
            len: 0,
            value: 0.0,
        }; hillbatch::model::MAX_CURVE_SLOTS],
        tables: &[],
    };
    for c in M.info().curves {
        let x = 1.15;
        let got = M.curve(c.name, x, &p, &cv).unwrap();
        let want = match c.name {
            "active-force-length" => 0.875,
            "force-velocity" => fvmax,
            "passive-force-length" => fpmax / 8.0,
            "sigmoid" => 1.0,
            other => panic!("unexpected curve {other}"),
        };
        check(&format!("curve {} at {x}", c.name), got, want, 1e-12, 1e-14);
    }
    assert!(M.curve("tendon-force-length", 1.0, &p, &cv).is_err());
}

/// `mju_muscleGain`/`mju_muscleBias` on W-mujoco's muscle (lengthrange
/// 0.25–0.35 m, range 0.75–1.05 → L0 = 1/3 m; vmax 1.5 → V = vel/0.5 m/s).
#[test]
fn mujoco_gain_and_bias_normalise_like_mujoco() {
    // gainprm = biasprm: range, force, scale (not read), lmin, lmax, vmax, fpmax, fvmax
    const PRM: [f64; 9] = [0.75, 1.05, 1000.0, 0.0, 0.5, 1.6, 1.5, 1.3, 1.2];
    let g = |len: f64, vel: f64| mju_muscle_gain(len, vel, [0.25, 0.35], PRM);
    let bias = |len: f64| mju_muscle_bias(len, [0.25, 0.35], PRM);
    let cases = [
        ("len 0.25 (L = range[0] = 0.75 = a)", g(0.25, 0.0), -500.0),
        ("optimal len 1/3", g(1.0 / 3.0, 0.0), -1000.0),
        (
            "len 0.35 (L = 1.05)",
            g(0.35, 0.0),
            -1000.0 * (1.0 - 1.0 / 72.0),
        ),
        ("vel -0.25 (V = -0.5)", g(1.0 / 3.0, -0.25), -250.0),
        ("vel -0.5 (V = -1)", g(1.0 / 3.0, -0.5), 0.0),
        ("vel 0.05 (V = 0.1)", g(1.0 / 3.0, 0.05), -1150.0),
        ("vel 1.0 (V = 2)", g(1.0 / 3.0, 1.0), -1200.0),
        ("bias at len 0.3", bias(0.3), 0.0),
        ("bias at len 0.35", bias(0.35), -1000.0 * 1.3 * 0.5 / 36.0),
        ("bias at L = b = 1.3", bias(0.25 + 0.55 * L0), -650.0),
    ];
    for (what, got, want) in cases {
        check(what, got, want, 1e-12, 1e-9);
    }
    // the reference length is the length at L = 1
    let p = M.info().defaults();
    check(
        "reference length",
        M.reference_length(&p),
        1.0 / 3.0,
        1e-14,
        0.0,
    );
}

#[test]
fn mujoco_dynamics_timescale_at_act_0_and_1() {
    let (ta, td) = (0.01, 0.04);
    let cases = [
        // act 0: tau_act/2 rising, nothing to fall to
        (1.0, 0.0, 1.0 / (0.5 * ta)),
        (0.5, 0.0, 0.5 / (0.5 * ta)),
        (0.0, 0.0, 0.0),
        // act 1: tau_deact/2 falling
        (0.0, 1.0, -1.0 / (0.5 * td)),
        (0.5, 1.0, -0.5 / (0.5 * td)),
        (1.0, 1.0, 0.0),
        // ctrl clamped to [0, 1]; act clamped in tau only
        (1.5, 0.0, 1.0 / (0.5 * ta)),
        (-0.5, 1.0, -1.0 / (0.5 * td)),
        (1.0, 1.1, -0.1 / (0.5 * td)),
        // act 0.5: tau_act 1.25 / tau_deact 0.8
        (1.0, 0.5, 0.5 / (1.25 * ta)),
        (0.0, 0.5, -0.5 / (td / 1.25)),
    ];
    for (ctrl, act, want) in cases {
        let got = mju_muscle_dynamics(ctrl, act, ta, td, 0.0);
        check(
            &format!("act_dot(ctrl {ctrl}, act {act})"),
            got,
            want,
            1e-12,
            1e-12,
        );
        let got32 = mju_muscle_dynamics(ctrl as f32, act as f32, ta as f32, td as f32, 0.0);
        check(
            &format!("f32 act_dot(ctrl {ctrl}, act {act})"),
            got32 as f64,
            want,
            // measured on AMD EPYC at 907e87c: 0.14 of the former (1e-6,
            // 1e-5) (3.8e-6 of act_dot ~ 27 1/s); held at 5x (another CPU's
            // f32 may round differently)
            7.2e-7,
            7.2e-6,
        );
    }
    // the timescale itself, hard and at the centre of the smooth switch
    assert_eq!(mju_muscle_dynamics_timescale(0.1, ta, td, 0.0), ta);
    assert_eq!(mju_muscle_dynamics_timescale(0.0, ta, td, 0.0), td);
    assert_eq!(mju_muscle_dynamics_timescale(-0.1, ta, td, 0.0), td);
    check(
        "smooth centre",
        mju_muscle_dynamics_timescale(0.0, ta, td, 0.3),
        0.5 * (ta + td),
        1e-15,
        0.0,
    );
}

// ---------------------------------------------------------------- properties

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        ..ProptestConfig::default()
    }
}

/// One-sided slopes either side of `x0` and the value jump there.
fn jump_and_kink(f: &dyn Fn(f64) -> f64, x0: f64, h: f64) -> (f64, f64) {
    let (l, c, r) = (f(x0 - h), f(x0), f(x0 + h));
    let jump = (r - l).abs();
    let kink = ((r - c) / h - (c - l) / h).abs();
    (jump, kink)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mujoco_fl_bounded_and_peaked(lmin in 0.05f64..0.95, lmax in 1.05f64..3.0, l in -1.0f64..4.0) {
        let f = mju_muscle_gain_length(l, lmin, lmax);
        prop_assert!((0.0..=1.0).contains(&f), "FL({l}) = {f}");
        prop_assert_eq!(mju_muscle_gain_length(1.0, lmin, lmax), 1.0);
        // non-decreasing to 1, non-increasing beyond
        let g = mju_muscle_gain_length(l + 1e-3, lmin, lmax);
        if l + 1e-3 <= 1.0 {
            prop_assert!(g >= f - 1e-15, "FL not rising at {l}: {f} -> {g}");
        } else if l >= 1.0 {
            prop_assert!(g <= f + 1e-15, "FL not falling at {l}: {f} -> {g}");
        }
    }

    #[test]
    fn mujoco_fv_non_decreasing_and_bounded(fvmax in 1.01f64..2.0, v in -3.0f64..3.0, dv in 0.0f64..2.0) {
        let (a, b) = (mju_muscle_gain_velocity(v, fvmax), mju_muscle_gain_velocity(v + dv, fvmax));
        prop_assert!(a <= b + 1e-15, "FV({v}) = {a} > FV({}) = {b}", v + dv);
        prop_assert!((0.0..=fvmax).contains(&a), "FV({v}) = {a} outside [0, {fvmax}]");
    }

    #[test]
    fn mujoco_fp_non_decreasing(lmax in 1.05f64..3.0, fpmax in 0.1f64..3.0, l in 0.0f64..5.0, dl in 0.0f64..1.0) {
        let (a, b) = (mju_muscle_bias_length(l, lmax, fpmax), mju_muscle_bias_length(l + dl, lmax, fpmax));
        prop_assert!(a >= 0.0 && a <= b + 1e-15, "FP({l}) = {a}, FP({}) = {b}", l + dl);
    }

    #[test]
    fn mujoco_curves_c1_at_every_breakpoint(
        lmin in 0.1f64..0.9, lmax in 1.1f64..3.0, fvmax in 1.05f64..2.0, fpmax in 0.1f64..3.0,
    ) {
        let h = 1e-6;
        let (a, b) = (0.5 * (lmin + 1.0), 0.5 * (1.0 + lmax));
        // FL: slope at most 2/(1 - lmin), 2/(lmax - 1); curvature the square over 2... bounded by
        // 1/(a - lmin)^2 = 4/(1 - lmin)^2 and 4/(lmax - 1)^2
        let fl = |l: f64| mju_muscle_gain_length(l, lmin, lmax);
        let slope = 2.0 / (1.0 - lmin) + 2.0 / (lmax - 1.0);
        let curv = 4.0 / (1.0 - lmin).powi(2) + 4.0 / (lmax - 1.0).powi(2);
        for x0 in [lmin, a, 1.0, b, lmax] {
            let (jump, kink) = jump_and_kink(&fl, x0, h);
            prop_assert!(jump <= 2.0 * slope * h + 1e-12, "FL jumps {jump:e} at {x0}");
            prop_assert!(kink <= 2.0 * curv * h + 1e-8, "FL kinks {kink:e} at {x0}");
        }
        // FV: slope <= 2, curvature <= max(2, 2/y)
        let y = fvmax - 1.0;
        let fv = |v: f64| mju_muscle_gain_velocity(v, fvmax);
        for x0 in [-1.0, 0.0, y] {
            let (jump, kink) = jump_and_kink(&fv, x0, h);
            prop_assert!(jump <= 4.0 * h + 1e-12, "FV jumps {jump:e} at {x0}");
            prop_assert!(kink <= 2.0 * (2.0 + 2.0 / y) * h + 1e-8, "FV kinks {kink:e} at {x0}");
        }
        // FP: slope <= fpmax/(b - 1), curvature fpmax/(b - 1)^2
        let fp = |l: f64| mju_muscle_bias_length(l, lmax, fpmax);
        for x0 in [1.0, b] {
            let (jump, kink) = jump_and_kink(&fp, x0, h);
            prop_assert!(jump <= 2.0 * fpmax / (b - 1.0) * h + 1e-12, "FP jumps {jump:e} at {x0}");
            prop_assert!(kink <= 2.0 * fpmax / (b - 1.0).powi(2) * h + 1e-8, "FP kinks {kink:e} at {x0}");
        }
    }

    #[test]
    fn mujoco_timescale_between_the_two(dctrl in -1.0f64..1.0, w in 0.0f64..1.0, ta in 0.001f64..0.1, td in 0.001f64..0.1) {
        let tau = mju_muscle_dynamics_timescale(dctrl, ta, td, w);
        let slack = 1e-15 * ta.max(td);
        prop_assert!(tau >= ta.min(td) - slack && tau <= ta.max(td) + slack, "tau {tau} outside [{ta}, {td}]");
        let s = mju_sigmoid(dctrl + 0.5);
        prop_assert!((0.0..=1.0).contains(&s));
        prop_assert!(mju_sigmoid(dctrl + 0.5 + 1e-3) >= s);
    }
}

// ---------------------------------------------------------------- runs

/// Bisection of the rise time `t(a) = tau_act (−1.5 a − 2 ln(1 − a))`, the
/// solution of `da/dt = (1 − a)/(tau_act (0.5 + 1.5 a))` from a = 0.
fn rise_exact(t: f64, tau_act: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let tm = tau_act * (-1.5 * mid - 2.0 * (1.0 - mid).ln());
        if tm < t {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Closed-form fall `a(t) = 0.5/(2 exp(t/(2 tau_deact)) − 1.5)` of
/// `da/dt = −a (0.5 + 1.5 a)/tau_deact` from a = 1.
fn fall_exact(t: f64, tau_deact: f64) -> f64 {
    0.5 / (2.0 * (t / (2.0 * tau_deact)).exp() - 1.5)
}

/// Isometric tetanus: activation rises as the closed form from 0 (and falls
/// from 1), and the force settles at F0 (FL + FP) at L = a, 1, b, lmax.
#[test]
fn mujoco_isometric_activation_and_tetanus() {
    let l_norms = [0.75, 1.0, 1.3, 1.6];
    let (fl, fp) = ([0.5, 1.0, 0.5, 0.0], [0.0, 0.0, 0.65, 1.95]);
    let n = l_norms.len();
    let lengths: Vec<Path> = l_norms
        .iter()
        .map(|&l| Path::Constant { value: len_at(l) })
        .collect();
    let (ta, td, f0) = (default("tau_act"), default("tau_deact"), default("F0"));
    for (rising, a0, u) in [(true, 0.0, 1.0), (false, 1.0, 0.0)] {
        let pop = Population::builder(M, n)
            .initial_state(vec![Values::Scalar(a0)])
            .build()
            .unwrap();
        let mut proto = Protocol::new(
            0.3,
            1e-3,
            Path::Constant { value: 0.3 },
            Path::Constant { value: u },
        );
        proto.length = PathSet::PerMuscle(lengths.clone());
        // 4 substeps: the RK4 error (2e-4 at h/tau = 0.2, first step) drops to ~1e-6
        proto.substeps = Some(4);
        proto.record = Record {
            channels: vec![
                "force".into(),
                "activation".into(),
                "length_norm".into(),
                "fl".into(),
                "bias".into(),
            ],
            every: 1,
        };
        each_backend(|be, b| {
            let r = b.run(&pop, &proto).unwrap();
            let (rtol, atol) = tol(be);
            let times = r.trajectories.as_ref().unwrap().times.clone();
            for i in 0..n {
                assert_eq!(r.status[i], Status::Ok, "{be}: muscle {i}");
                for (k, &t) in times.iter().enumerate() {
                    let a = traj(&r, "activation", k, i);
                    let want = if rising {
                        rise_exact(t, ta)
                    } else {
                        fall_exact(t, td)
                    };
                    check(
                        &format!("{be} rising {rising} muscle {i} act(t = {t})"),
                        a,
                        want,
                        0.0,
                        // measured 6.5e-7 (AMD EPYC, 907e87c; the RK4 error
                        // at the first record, alike on every backend): 3x
                        2e-6 + atol,
                    );
                    let f = traj(&r, "force", k, i);
                    check(
                        &format!("{be} muscle {i} force(t = {t})"),
                        f,
                        f0 * (fl[i] * a + fp[i]),
                        rtol,
                        atol * f0,
                    );
                    check(
                        &format!("{be} muscle {i} L"),
                        traj(&r, "length_norm", k, i),
                        l_norms[i],
                        rtol,
                        atol,
                    );
                    check(
                        &format!("{be} muscle {i} fl"),
                        traj(&r, "fl", k, i),
                        fl[i],
                        rtol,
                        atol,
                    );
                    check(
                        &format!("{be} muscle {i} bias"),
                        traj(&r, "bias", k, i),
                        f0 * fp[i],
                        rtol,
                        atol * f0,
                    );
                }
                // tetanus at the end of the rise: act = 1 - 2e-5 at 30 tau_act
                if rising {
                    let end = times.len() - 1;
                    check(
                        &format!("{be} muscle {i} tetanic force"),
                        traj(&r, "force", end, i),
                        f0 * (fl[i] + fp[i]),
                        // measured 5.0e-3 of the former (1e-4, 1e-4 F0)
                        // (gpu, 9.8e-4 N; cpu 1.4e-3; AMD EPYC, 907e87c): 3x
                        1.5e-6,
                        1.5e-6 * f0,
                    );
                }
            }
        });
    }
}

/// Constant-velocity shortening and lengthening at full activation: the
/// force is F0 (FL(L(t)) FV(V) + FP(L(t))) with V = rate/(L0 vmax).
#[test]
fn mujoco_force_velocity_on_ramps() {
    let f0 = default("F0");
    let v_norms = [-0.5, -0.25, 0.1, 0.5];
    let n = v_norms.len();
    let dur = 0.2;
    let paths: Vec<Path> = v_norms
        .iter()
        .map(|&v| {
            // start so that L sweeps around the optimum: L(0) = 1 - V vmax dur / 2
            let rate = v * L0 * 1.5;
            Path::Ramp {
                start_value: len_at(1.0) - 0.5 * rate * dur,
                rate,
                t0: 0.0,
                t1: dur,
            }
        })
        .collect();
    let pop = Population::builder(M, n)
        .initial_state(vec![Values::Scalar(1.0)])
        .build()
        .unwrap();
    let mut proto = Protocol::new(
        dur,
        1e-3,
        Path::Constant { value: 0.3 },
        Path::Constant { value: 1.0 },
    );
    proto.length = PathSet::PerMuscle(paths.clone());
    proto.record = Record {
        channels: vec![
            "force".into(),
            "velocity_norm".into(),
            "fv".into(),
            "gain".into(),
        ],
        every: 10,
    };
    each_backend(|be, b| {
        let r = b.run(&pop, &proto).unwrap();
        let (rtol, atol) = tol(be);
        let times = r.trajectories.as_ref().unwrap().times.clone();
        for (i, &v) in v_norms.iter().enumerate() {
            let fv = mju_muscle_gain_velocity(v, 1.2);
            // the ramp's velocity holds on [t0, t1): skip the last record
            for (k, &t) in times.iter().enumerate().take(times.len() - 1) {
                let rate = v * L0 * 1.5;
                let len = len_at(1.0) - 0.5 * rate * dur + rate * t;
                let l = 0.75 + (len - 0.25) / L0;
                let (fl, fp) = (
                    mju_muscle_gain_length(l, 0.5, 1.6),
                    mju_muscle_bias_length(l, 1.6, 1.3),
                );
                let what = format!("{be} muscle {i} (V = {v}) at t = {t}");
                check(
                    &format!("{what}: V"),
                    traj(&r, "velocity_norm", k, i),
                    v,
                    rtol,
                    atol,
                );
                check(&format!("{what}: fv"), traj(&r, "fv", k, i), fv, rtol, atol);
                check(
                    &format!("{what}: gain"),
                    traj(&r, "gain", k, i),
                    f0 * fl * fv,
                    rtol,
                    atol * f0,
                );
                check(
                    &format!("{what}: force"),
                    traj(&r, "force", k, i),
                    f0 * (fl * fv + fp),
                    rtol,
                    atol * f0,
                );
            }
        }
    });
}

/// force = gain act + bias on every backend, every record (W1).
#[test]
fn mujoco_force_is_gain_times_act_plus_bias() {
    let (pop, mut proto) = workload::w1(M, 64, 400, 7).unwrap();
    proto.record = Record {
        channels: vec![
            "force".into(),
            "activation".into(),
            "gain".into(),
            "bias".into(),
            "length_norm".into(),
        ],
        every: 4,
    };
    let lmin = pop.param("lmin").unwrap().to_vec();
    let lmax = pop.param("lmax").unwrap().to_vec();
    each_backend(|be, b| {
        let r = b.run(&pop, &proto).unwrap();
        let t = r.trajectories.as_ref().unwrap();
        for i in 0..r.n {
            for k in 0..t.times.len() {
                let f = traj(&r, "force", k, i);
                let parts =
                    traj(&r, "gain", k, i) * traj(&r, "activation", k, i) + traj(&r, "bias", k, i);
                // why not 3x measured: an identity of recorded channels, whose
                // f32 channels are each rounded once (1e-5 covers three f32
                // roundings of terms up to ~F0 with margin on any CPU); the
                // sum of parts is held at 3x measured in parity::parts
                assert!(
                    (f - parts).abs() <= 1e-5 * f.abs().max(1.0),
                    "{be}: muscle {i} record {k}: force {f} != gain act + bias {parts}"
                );
                // W1's lengths stay well inside [lmin, lmax] (the reference length is L = 1)
                let l = traj(&r, "length_norm", k, i);
                assert!(
                    l > lmin[i] + 0.2 && l < lmax[i] - 0.1 && (0.8..=1.2).contains(&l),
                    "{be}: muscle {i}: L = {l} (lmin {}, lmax {})",
                    lmin[i],
                    lmax[i]
                );
            }
        }
    });
}

/// Largest `|F − F_ref|/F0` over all records and muscles, and the largest
/// peak-force (`/F0`) and relative impulse differences.
fn deviation(pop: &Population, a: &Results, b: &Results) -> (f64, f64, f64) {
    let f0 = pop.param("F0").unwrap();
    let (t, tb) = (
        a.trajectories.as_ref().unwrap(),
        b.trajectories.as_ref().unwrap(),
    );
    let (mut traj_dev, mut peak_dev, mut imp_dev) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..pop.len() {
        for k in 0..t.times.len() {
            traj_dev = traj_dev.max((t.get(0, k, i) - tb.get(0, k, i)).abs() / f0[i]);
        }
        peak_dev = peak_dev.max((a.summary.peak_force[i] - b.summary.peak_force[i]).abs() / f0[i]);
        imp_dev = imp_dev
            .max((a.summary.impulse[i] - b.summary.impulse[i]).abs() / b.summary.impulse[i].abs());
    }
    (traj_dev, peak_dev, imp_dev)
}

/// default_substeps is 2 (issue 10: within 1e-4 F0 of a converged
/// reference, BENCHMARKS.md); here RK4 at 1 substep against 4 (cpu-f64) on W1,
/// and on W1 with a smooth drive. W1's largest sample difference sits at the
/// pulse edge (RK4's last stage reads the drive at the step's end, so an
/// edge leaks k4/6 into the step before it): first order in h for any
/// substep count, hence only bounded loosely and checked to shrink 4x.
#[test]
fn mujoco_default_substeps_are_accurate() {
    assert_eq!(M.info().default_substeps, 2);
    let (pop, mut proto) = workload::w1(M, 300, 1000, 11).unwrap();
    proto.record = Record {
        channels: vec!["force".into()],
        every: 1,
    };
    let run = |proto: &Protocol, sub: u32| {
        let mut p = proto.clone();
        p.substeps = Some(sub);
        CpuBackend::<f64>::new().run(&pop, &p).unwrap()
    };
    let (w1, w4, w16) = (run(&proto, 1), run(&proto, 4), run(&proto, 16));
    let (tr, peak, imp) = deviation(&pop, &w1, &w4);
    let (tr4, _, _) = deviation(&pop, &w4, &w16);
    eprintln!(
        "mujoco W1 substeps 1 vs 4: max |dF|/F0 {tr:e} (4 vs 16: {tr4:e}), peak {peak:e} F0, impulse {imp:e}"
    );
    // why not 3x measured: these four bounds are the design targets issue 10
    // set for mujoco's default substeps (work-precision), not measured errors
    assert!(peak < 5e-6, "W1 peak force, substeps 1 vs 4: {peak:e} F0");
    assert!(imp < 5e-4, "W1 impulse, substeps 1 vs 4: {imp:e} relative");
    assert!(tr < 5e-2, "W1 force, substeps 1 vs 4: {tr:e} F0");
    assert!(
        tr4 < 0.35 * tr,
        "the pulse-edge error is first order: 1 vs 4 {tr:e}, 4 vs 16 {tr4:e}"
    );
    // a smooth drive: the integration error itself
    proto.drive = PathSet::Shared(Path::Sine {
        offset: 0.5,
        amplitude: 0.5,
        frequency: 5.0,
        phase: -std::f64::consts::FRAC_PI_2,
    });
    let (s1, s4) = (run(&proto, 1), run(&proto, 4));
    let (tr, _, _) = deviation(&pop, &s1, &s4);
    eprintln!("mujoco W1, 5 Hz sine drive, substeps 1 vs 4: max |dF|/F0 {tr:e}");
    assert!(tr < 2e-4, "smooth drive, substeps 1 vs 4: {tr:e} F0");
}

#[test]
fn parity_mujoco() {
    crate::parity::parity_body(
        M,
        &[
            "force",
            "activation",
            "length_norm",
            "velocity_norm",
            "gain",
            "bias",
            "fl",
            "fv",
        ],
    );
}

// ---------------------------------------------------------------- bad input

#[test]
fn mujoco_bad_parameters_name_muscle_and_field() {
    let n = 6;
    let bad = 4;
    let cases: &[(&str, f64)] = &[
        ("F0", -1.0), // MuJoCo's force = -1 (scale/acc0) needs a body
        ("F0", 0.0),
        ("F0", f64::NAN),
        ("lengthrange_lo", -0.1),
        ("lengthrange_lo", f64::INFINITY),
        ("lengthrange_span", 0.0),
        ("lengthrange_span", -0.1),
        ("range_lo", -0.5),
        ("range_span", 0.0),
        ("range_span", f64::NAN),
        ("lmin", 1.0), // MuJoCo: lmin < 1 < lmax
        ("lmin", -0.1),
        ("lmax", 1.0),
        ("lmax", 0.9),
        ("vmax", 0.0), // MuJoCo: vmax, fpmax, fvmax > 0
        ("fpmax", 0.0),
        ("fvmax", 0.0),
        ("fvmax", -1.2),
        ("tau_act", 0.0),
        ("tau_deact", -0.04),
        ("tausmooth", -0.1),
        ("tausmooth", f64::NAN),
    ];
    for &(name, value) in cases {
        let mut v = vec![default(name); n];
        v[bad] = value;
        let r = Population::builder(M, n).set_each(name, v).build();
        match r {
            Err(Error::InvalidField {
                muscle, ref field, ..
            }) => {
                assert_eq!(muscle, bad, "{name} = {value}: {:?}", r);
                assert_eq!(field, name, "{name} = {value}");
            }
            other => panic!("{name} = {value}: expected InvalidField, got {other:?}"),
        }
    }
    // a non-finite initial activation names its field
    let mut a0 = vec![0.0; n];
    a0[bad] = f64::NAN;
    let r = Population::builder(M, n)
        .initial_state(vec![Values::PerMuscle(a0)])
        .build();
    match r {
        Err(Error::InvalidField { muscle, field, .. }) => {
            assert_eq!((muscle, field.as_str()), (bad, "initial_state.act"));
        }
        other => panic!("initial act NaN: expected InvalidField, got {other:?}"),
    }
}

/// Lengths far outside the length range and a fast full-range control give
/// finite forces (FL zero outside [lmin, lmax]; FP linear), never NaN.
#[test]
fn mujoco_extreme_inputs_stay_finite() {
    let lengths = [0.06, 0.1, 0.25, 0.5, 1.0];
    let n = lengths.len();
    let pop = Population::builder(M, n).build().unwrap();
    let mut proto = Protocol::new(
        0.05,
        1e-3,
        Path::Constant { value: 0.3 },
        Path::Sine {
            offset: 0.5,
            amplitude: 0.5,
            frequency: 40.0,
            phase: 0.0,
        },
    );
    proto.length = PathSet::PerMuscle(
        lengths
            .iter()
            .map(|&l| Path::Sine {
                offset: l,
                amplitude: 0.05,
                frequency: 30.0,
                phase: 0.0,
            })
            .collect(),
    );
    proto.record = Record {
        channels: vec!["force".into(), "activation".into()],
        every: 1,
    };
    each_backend(|be, b| {
        let r = b.run(&pop, &proto).unwrap();
        for i in 0..n {
            assert_eq!(r.status[i], Status::Ok, "{be}: muscle {i}");
            let t = r.trajectories.as_ref().unwrap();
            for k in 0..t.times.len() {
                let (f, a) = (traj(&r, "force", k, i), traj(&r, "activation", k, i));
                assert!(f.is_finite() && f >= 0.0, "{be}: muscle {i} force {f}");
                assert!(
                    (-1e-6..=1.0 + 1e-6).contains(&a),
                    "{be}: muscle {i} act {a}"
                );
            }
        }
    });
}

/// The smooth switch (tausmooth > 0) on every backend: W1's protocol with a
/// moving length and a pulse-train drive, against cpu-f64.
#[test]
fn mujoco_smooth_switch_parity() {
    let n = 128;
    let pop = Population::builder(M, n)
        .set("tausmooth", 0.3)
        .spread(0.2, 21)
        .build()
        .unwrap();
    let (_, mut proto) = workload::w1(M, n, 400, 21).unwrap();
    let lref = pop.reference_lengths();
    proto.length = PathSet::PerMuscle(
        (0..n)
            .map(|i| Path::Sine {
                offset: lref[i],
                amplitude: 0.05 * lref[i],
                frequency: 3.0 + 0.05 * i as f64,
                phase: 0.1 * i as f64,
            })
            .collect(),
    );
    proto.drive = PathSet::Shared(Path::PulseTrain {
        low: 0.0,
        high: 1.0,
        start: 0.02,
        period: 0.1,
        width: 0.05,
        count: 0,
    });
    proto.record = Record {
        channels: vec!["force".into(), "activation".into()],
        every: 5,
    };
    let reference = crate::common::parity_reference().run(&pop, &proto).unwrap();
    let f0 = pop.param("F0").unwrap().to_vec();
    let t64 = reference.trajectories.as_ref().unwrap();
    // the switch is really smooth here: some records sit inside its width
    each_backend(|be, b| {
        let r = b.run(&pop, &proto).unwrap();
        // held at 3x the figures measured per backend against the scalar
        // cpu-f64 path (parity::PARITY_MEASURED; the cpu-f64 leg checks the
        // lanes path); the checks below keep this body's own bounds
        crate::parity::compare_measured("mujoco smooth switch", be, &pop, &r, &reference);
        let t = r.trajectories.as_ref().unwrap();
        let mut worst = [0.0f64; 2];
        for i in 0..n {
            assert_eq!(r.status[i], Status::Ok, "{be}: muscle {i}");
            for k in 0..t.times.len() {
                for (c, scale) in [(0, f0[i]), (1, 1.0)] {
                    let (got, want) = (t.get(c, k, i), t64.get(c, k, i));
                    let d = (got - want).abs();
                    worst[c] = worst[c].max(d / scale);
                    assert!(
                        d <= 1e-4 * want.abs() + 2e-5 * scale,
                        "{be}: muscle {i} {} at t = {}: got {got}, cpu-f64 {want}",
                        t.channels[c],
                        t.times[k]
                    );
                }
            }
        }
        eprintln!(
            "mujoco smooth switch on {be}: max |dF|/F0 {:e}, max |d act| {:e}",
            worst[0], worst[1]
        );
    });
}
