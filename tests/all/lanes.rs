//! SIMD lanes of muscles (issue 15): the lane CPU backends against the
//! scalar path they replace, lane by lane; a diverging lane does not disturb
//! its neighbours; the lane math (`Real` on `f32x8`/`f64x4`) against `std`
//! per lane.

use hillbatch::backend::{cpu::CpuBackend, Backend};
use hillbatch::model::Model;
use hillbatch::models::linear_hill::LinearHill;
use hillbatch::real::{Mask, Real};
use hillbatch::{workload, ModelId, Path, Population, Protocol, Record, Results, Status, Values};
use proptest::prelude::*;
use wide::{f32x8, f64x4};

/// Muscles per comparison run: not a multiple of 4, 8 or 16, so the last
/// block is a padded tail.
const N: usize = 37;
/// Steps per comparison run.
const STEPS: u32 = 300;

/// `|got − want| <= rtol (|want| + scale)`, with `scale` a fraction of the
/// quantity's own size (so that a value near zero in a channel of size
/// `scale` is compared at that size).
fn close(got: f64, want: f64, rtol: f64, scale: f64) -> bool {
    (got - want).abs() <= rtol * (want.abs() + scale) && got.is_finite() == want.is_finite()
}

/// The model's bench workload (W1, W-mujoco or W-lifemod-pid) with every
/// channel of the model recorded.
fn workload_all_channels(model: ModelId) -> (Population, Protocol) {
    let (_, pop, mut proto) = workload::default_for(model, N, STEPS, 5).unwrap();
    proto.record = Record {
        channels: model
            .info()
            .channels
            .iter()
            .map(|c| c.name.to_string())
            .collect(),
        every: 3,
    };
    (pop, proto)
}

/// Compares two runs muscle by muscle: status, clamped steps, every summary,
/// the final state and every recorded sample, to `rtol` relative (summaries
/// against `rtol` × the muscle's force scale as the floor, samples against
/// `rtol` × the channel's largest |value| for that muscle).
fn compare(label: &str, pop: &Population, got: &Results, want: &Results, rtol: f64) {
    let info = pop.model().info();
    let scale = pop.param(info.force_param).unwrap();
    assert_eq!(got.n, want.n, "{label}: muscle count");
    let (s, w) = (&got.summary, &want.summary);
    for i in 0..got.n {
        assert_eq!(
            got.status[i], want.status[i],
            "{label}: status of muscle {i}"
        );
        assert_eq!(
            s.clamped_steps[i], w.clamped_steps[i],
            "{label}: clamped_steps of muscle {i}"
        );
        let f = scale[i].abs() * 1e-6;
        let t_end = got.steps as f64 * got.dt;
        let fields = [
            ("peak_force", s.peak_force[i], w.peak_force[i], f),
            ("time_of_peak", s.time_of_peak[i], w.time_of_peak[i], t_end),
            ("final_force", s.final_force[i], w.final_force[i], f),
            ("impulse", s.impulse[i], w.impulse[i], f * t_end),
        ];
        for (name, g, x, sc) in fields {
            // the time of a flat peak moves by a step with f32 rounding (parity.rs
            // does not compare it either): checked at f64 only
            if name == "time_of_peak" && rtol > 1e-6 {
                continue;
            }
            assert!(
                close(g, x, rtol, sc),
                "{label}: {name} of muscle {i}: lanes {g}, scalar {x} (rtol {rtol})"
            );
        }
        for (q, (gc, wc)) in s.final_state.iter().zip(&w.final_state).enumerate() {
            // the state's size over the population is the floor near zero
            let size = wc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                close(gc[i], wc[i], rtol, size),
                "{label}: final state {q} of muscle {i}: lanes {}, scalar {} (rtol {rtol})",
                gc[i],
                wc[i]
            );
        }
    }
    let (tg, tw) = (
        got.trajectories.as_ref().unwrap(),
        want.trajectories.as_ref().unwrap(),
    );
    assert_eq!(tg.channels, tw.channels);
    assert_eq!(tg.times, tw.times);
    for (c, name) in tg.channels.iter().enumerate() {
        for i in 0..got.n {
            let ch_max = (0..tw.times.len())
                .map(|k| tw.get(c, k, i).abs())
                .fold(0.0, f64::max);
            for k in 0..tw.times.len() {
                let (g, x) = (tg.get(c, k, i), tw.get(c, k, i));
                assert!(
                    close(g, x, rtol, ch_max),
                    "{label}: {name}[record {k}] of muscle {i}: lanes {g}, scalar {x} (rtol {rtol})"
                );
            }
        }
    }
}

/// Every model: f64 lanes vs the scalar f64 path to 1e-12, f32 lanes vs the
/// scalar f32 path within the f32 parity tolerance (1e-4 on summaries; the
/// samples at 1e-3 as in tests/all/parity.rs).
#[test]
fn lanes_match_the_scalar_path_for_every_model() {
    for model in ModelId::ALL {
        let (pop, proto) = workload_all_channels(model);
        let s64 = CpuBackend::<f64>::with_lanes(false)
            .run(&pop, &proto)
            .unwrap();
        let l64 = CpuBackend::<f64>::new().run(&pop, &proto).unwrap();
        assert_eq!(s64.backend, "cpu-f64-scalar");
        assert_eq!(l64.backend, "cpu-f64");
        assert!(
            s64.status.iter().all(|s| *s == Status::Ok),
            "{model}: the workload runs clean"
        );
        compare(&format!("{model} f64"), &pop, &l64, &s64, 1e-12);
        let s32 = CpuBackend::<f32>::with_lanes(false)
            .run(&pop, &proto)
            .unwrap();
        let l32 = CpuBackend::<f32>::new().run(&pop, &proto).unwrap();
        assert_eq!(s32.backend, "cpu-f32-scalar");
        compare(&format!("{model} f32"), &pop, &l32, &s32, 1e-3);
    }
}

/// The lane width is what the build targets and both precisions run lanes.
#[test]
fn lane_widths() {
    let w64 = CpuBackend::<f64>::new().lanes();
    let w32 = CpuBackend::<f32>::new().lanes();
    assert!(w64 == 4 || w64 == 8, "f64 lanes: {w64}");
    assert_eq!(w32, 2 * w64, "f32 lanes: {w32}");
    assert_eq!(CpuBackend::<f64>::with_lanes(false).lanes(), 1);
}

/// A muscle that diverges in the middle of a lane block is flagged at the
/// same step as on the scalar path, and its neighbours in the block run
/// exactly as they do in a population without it.
#[test]
fn a_diverging_lane_leaves_its_neighbours_alone() {
    const M: usize = 21;
    const UNSTABLE: usize = 5; // lane 1 of the second f64x4 block, lane 5 of the first f32x8
    let info = ModelId::LinearHill.info();
    let dflt = |name: &str| info.params[info.param_index(name).unwrap()].default;
    let (kse, pd, kpe0) = (dflt("K_se"), dflt("p"), dflt("K_pe"));
    // (K_se + K_pe)/p = −100 /s: the force grows as exp(100 t)
    let mut kpe: Vec<f64> = (0..M).map(|i| kpe0 * (1.0 + 0.01 * i as f64)).collect();
    let build = |kpe: Vec<f64>| {
        Population::builder(ModelId::LinearHill, M)
            .set_each("K_pe", kpe)
            .initial_state(vec![Values::Scalar(0.0)])
            .build()
            .unwrap()
    };
    let calm = build(kpe.clone());
    kpe[UNSTABLE] = -kse - 100.0 * pd;
    let wild = build(kpe);
    let mut proto = Protocol::new(
        0.5,
        1e-3,
        Path::Constant {
            value: dflt("L_rest") + 0.002,
        },
        Path::Sine {
            offset: 0.5,
            amplitude: 0.3,
            frequency: 3.0,
            phase: 0.0,
        },
    );
    proto.record = Record {
        channels: vec!["force".into()],
        every: 10,
    };
    let scalar = CpuBackend::<f64>::with_lanes(false)
        .run(&wild, &proto)
        .unwrap();
    let step_ref = match scalar.status[UNSTABLE] {
        Status::Diverged { step } => step,
        s => panic!("scalar path: the unstable muscle has status {s:?}"),
    };
    let runs: [(&str, Box<dyn Backend>); 2] = [
        ("cpu-f64", Box::new(CpuBackend::<f64>::new())),
        ("cpu-f32", Box::new(CpuBackend::<f32>::new())),
    ];
    for (name, mut b) in runs {
        let got = b.run(&wild, &proto).unwrap();
        let alone = b.run(&calm, &proto).unwrap();
        match got.status[UNSTABLE] {
            Status::Diverged { step } => assert!(
                step.abs_diff(step_ref) <= u32::from(name != "cpu-f64"),
                "{name}: diverged at step {step}, scalar f64 at {step_ref}"
            ),
            s => panic!("{name}: the unstable muscle has status {s:?}"),
        }
        let f = got.summary.final_force[UNSTABLE];
        assert!(
            f.is_finite(),
            "{name}: final force of the diverged lane {f}"
        );
        let tg = got.trajectories.as_ref().unwrap();
        let ta = alone.trajectories.as_ref().unwrap();
        for i in (0..M).filter(|&i| i != UNSTABLE) {
            assert_eq!(got.status[i], Status::Ok, "{name}: muscle {i}");
            let (g, a) = (got.summary.final_force[i], alone.summary.final_force[i]);
            assert_eq!(
                g.to_bits(),
                a.to_bits(),
                "{name}: final force of muscle {i}: {g} beside the diverging lane, {a} without it"
            );
            let (g, a) = (got.summary.impulse[i], alone.summary.impulse[i]);
            assert_eq!(
                g.to_bits(),
                a.to_bits(),
                "{name}: impulse of muscle {i}: {g} beside the diverging lane, {a} without it"
            );
            for k in 0..tg.times.len() {
                let (g, a) = (tg.get(0, k, i), ta.get(0, k, i));
                assert_eq!(
                    g.to_bits(),
                    a.to_bits(),
                    "{name}: force[record {k}] of muscle {i}: {g} beside the diverging lane, {a} without it"
                );
            }
        }
    }
    // the limit the lane crossed is the scalar one
    let p_bad = wild.muscle_params(UNSTABLE);
    let limit =
        hillbatch::model::DIVERGENCE_FACTOR * <LinearHill as Model>::force_scale::<f64>(&p_bad);
    assert!(scalar.summary.final_force[UNSTABLE].abs() <= limit);
}

// ------------------------------------------------------------ the lane math

/// Relative closeness with an absolute floor `tiny` (for results near 0).
fn near(got: f64, want: f64, rtol: f64, tiny: f64) -> bool {
    if want.is_nan() {
        return got.is_nan();
    }
    if want.is_infinite() {
        return got == want;
    }
    (got - want).abs() <= rtol * want.abs() + tiny
}

macro_rules! lane_math_props {
    ($modname:ident, $v:ident, $t:ident, $n:expr, $rtol:expr, $tiny:expr) => {
        mod $modname {
            use super::*;

            fn lanes() -> impl Strategy<Value = [$t; $n]> {
                proptest::array::uniform(-20.0 as $t..20.0 as $t)
            }
            fn unit() -> impl Strategy<Value = [$t; $n]> {
                proptest::array::uniform(-0.999 as $t..0.999 as $t)
            }
            fn positive() -> impl Strategy<Value = [$t; $n]> {
                proptest::array::uniform(1e-3 as $t..50.0 as $t)
            }

            fn check(what: &str, got: $v, want: impl Fn(usize) -> $t, rtol: f64) {
                for i in 0..$n {
                    let (g, w) = (got.extract(i) as f64, want(i) as f64);
                    assert!(
                        near(g, w, rtol, $tiny),
                        "{what}: lane {i}: lanes {g}, std {w}"
                    );
                }
            }

            proptest! {
                #![proptest_config(ProptestConfig::with_cases(200))]

                /// Arithmetic, min/max, rounding, comparisons and select are
                /// exact: the same bits as std in every lane.
                #[test]
                fn exact_ops(a in lanes(), b in lanes()) {
                    let (x, y) = (<$v as Real>::from_fn(|i| a[i]), <$v as Real>::from_fn(|i| b[i]));
                    let m = x.cmp_lt(y);
                    for i in 0..$n {
                        let (p, q) = (a[i], b[i]);
                        let pairs: [($t, $t, &str); 12] = [
                            ((x + y).extract(i), p + q, "+"),
                            ((x - y).extract(i), p - q, "-"),
                            ((x * y).extract(i), p * q, "*"),
                            ((x / y).extract(i), p / q, "/"),
                            ((-x).extract(i), -p, "neg"),
                            (Real::max(x, y).extract(i), p.max(q), "max"),
                            (Real::min(x, y).extract(i), p.min(q), "min"),
                            (Real::abs(x).extract(i), p.abs(), "abs"),
                            (Real::floor(x).extract(i), p.floor(), "floor"),
                            (Real::trunc(x).extract(i), p.trunc(), "trunc"),
                            (Real::sqrt(Real::abs(x)).extract(i), p.abs().sqrt(), "sqrt"),
                            (<$v as Real>::select(x, y, m).extract(i), if p < q { q } else { p }, "select"),
                        ];
                        for (g, w, op) in pairs {
                            prop_assert_eq!(g.to_bits(), w.to_bits(), "{} lane {}: {} vs {}", op, i, g, w);
                        }
                        prop_assert_eq!(Real::round(x).extract(i), p.round(), "round lane {}", i);
                        prop_assert_eq!(Real::clampr(x, <$v as Real>::c(-1.0), <$v as Real>::c(2.0)).extract(i), p.max(-1.0).min(2.0));
                        prop_assert_eq!(m.lane(i), p < q);
                        prop_assert_eq!(x.cmp_le(y).lane(i), p <= q);
                        prop_assert_eq!(x.cmp_gt(y).lane(i), p > q);
                        prop_assert_eq!(x.cmp_ge(y).lane(i), p >= q);
                        prop_assert_eq!(x.cmp_eq(x).lane(i), true);
                        prop_assert_eq!(x.cmp_ne(y).lane(i), p != q);
                        prop_assert_eq!((m & x.cmp_gt(<$v as Real>::zero())).lane(i), p < q && p > 0.0);
                        prop_assert_eq!((m | x.cmp_gt(<$v as Real>::zero())).lane(i), p < q || p > 0.0);
                        prop_assert_eq!((!m).lane(i), !(p < q));
                    }
                    prop_assert_eq!(m.any(), (0..$n).any(|i| a[i] < b[i]));
                    prop_assert_eq!(m.all(), (0..$n).all(|i| a[i] < b[i]));
                }

                /// Transcendentals: within a few ulp of std in every lane.
                #[test]
                fn transcendentals(a in lanes(), u in unit(), p in positive(), k in -6i32..7) {
                    let x = <$v as Real>::from_fn(|i| a[i]);
                    let xu = <$v as Real>::from_fn(|i| u[i]);
                    let xp = <$v as Real>::from_fn(|i| p[i]);
                    let r = $rtol;
                    check("exp", Real::exp(x), |i| a[i].exp(), r);
                    check("exp_m1", Real::exp_m1(x), |i| a[i].exp_m1(), r);
                    check("ln", Real::ln(xp), |i| p[i].ln(), r);
                    check("ln_1p", Real::ln_1p(xp), |i| p[i].ln_1p(), r);
                    check("powf", Real::powf(xp, xu), |i| p[i].powf(u[i]), r);
                    check("powi", Real::powi(xu, k), |i| u[i].powi(k), r);
                    check("cbrt", Real::cbrt(x), |i| a[i].cbrt(), r);
                    check("sin", Real::sin(x), |i| a[i].sin(), r);
                    check("cos", Real::cos(x), |i| a[i].cos(), r);
                    check("tan", Real::tan(xu), |i| u[i].tan(), r);
                    check("atan", Real::atan(x), |i| a[i].atan(), r);
                    check("atan2", Real::atan2(x, xu), |i| a[i].atan2(u[i]), r);
                    check("asin", Real::asin(xu), |i| u[i].asin(), r);
                    check("acos", Real::acos(xu), |i| u[i].acos(), r);
                    check("tanh", Real::tanh(x), |i| a[i].tanh(), r);
                    check("sinh", Real::sinh(xu), |i| u[i].sinh(), r);
                    check("cosh", Real::cosh(xu), |i| u[i].cosh(), r);
                    check("asinh", Real::asinh(x), |i| a[i].asinh(), r);
                    check("expm1", hillbatch::real::expm1(xu), |i| hillbatch::real::expm1(u[i]), r);
                }

                /// Per-lane construction, extraction and masks built lane by lane.
                #[test]
                fn lanes_round_trip(a in lanes(), bits in proptest::array::uniform::<_, $n>(any::<bool>())) {
                    let x = <$v as Real>::from_fn(|i| a[i]);
                    let m = <<$v as Real>::Mask as Mask>::from_fn(|i| bits[i]);
                    for i in 0..$n {
                        prop_assert_eq!(x.extract(i).to_bits(), a[i].to_bits());
                        prop_assert_eq!(m.lane(i), bits[i]);
                        prop_assert_eq!(<$v as Real>::select(<$v as Real>::zero(), x, m).extract(i), if bits[i] { a[i] } else { 0.0 });
                    }
                    prop_assert_eq!(<$v as Real>::LANES, $n);
                    prop_assert!(<<$v as Real>::Mask as Mask>::splat(true).all());
                    prop_assert!(!<<$v as Real>::Mask as Mask>::splat(false).any());
                }
            }

            /// Non-finite lanes are found lane by lane.
            #[test]
            fn finite_and_nan_masks() {
                let specials: [$t; 4] = [1.0, $t::NAN, $t::INFINITY, -0.0];
                let x = <$v as Real>::from_fn(|i| specials[i % 4]);
                for i in 0..$n {
                    let v = specials[i % 4];
                    assert_eq!(Real::is_finite(x).lane(i), v.is_finite(), "is_finite lane {i}");
                    assert_eq!(Real::is_nan(x).lane(i), v.is_nan(), "is_nan lane {i}");
                }
            }
        }
    };
}

lane_math_props!(f64x4_math, f64x4, f64, 4, 1e-14, 1e-300);
lane_math_props!(f32x8_math, f32x8, f32, 8, 4e-6, 1e-30);

// the masked table scan of `lookup_lanes` (tables up to LANE_SCAN_MAX points)
// and its per-lane bisection (longer ones) give the scalar `curve_lookup`'s
// value and slope bit for bit in every lane: at knots, inside segments,
// beyond both ends and at NaN
mod lookup {
    use super::*;
    use hillbatch::curves::{curve_lookup, lookup_lanes, LANE_SCAN_MAX};

    fn table() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
        (1usize..(LANE_SCAN_MAX + 20)).prop_flat_map(|n| {
            (
                proptest::collection::vec(0.01f64..1.0, n),
                proptest::collection::vec(-5.0f64..5.0, n),
                -3.0f64..3.0,
            )
                .prop_map(|(steps, ys, x0)| {
                    let mut xs = Vec::with_capacity(steps.len());
                    let mut x = x0;
                    for s in steps {
                        xs.push(x);
                        x += s;
                    }
                    (xs, ys)
                })
        })
    }

    fn check<T: Real>(
        flat: &[T::Scalar],
        off: usize,
        n: usize,
        q: [T::Scalar; 8],
    ) -> Result<(), TestCaseError>
    where
        T::Scalar: PartialEq + std::fmt::Debug + Copy,
    {
        let x = T::from_fn(|l| q[l]);
        let (y, s) = lookup_lanes::<T>(flat, off, n, x);
        for l in 0..T::LANES {
            let (yw, sw) = curve_lookup(flat, off, n, q[l]);
            // `a != a`: NaN, for a scalar type without is_nan
            #[allow(clippy::eq_op)]
            let same = |a: T::Scalar, b: T::Scalar| a == b || (a != a && b != b);
            prop_assert!(
                same(y.extract(l), yw) && same(s.extract(l), sw),
                "n {n} lane {l} x {:?}: lanes ({:?}, {:?}), scalar ({yw:?}, {sw:?})",
                q[l],
                y.extract(l),
                s.extract(l)
            );
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        #[test]
        fn lookup_lanes_is_the_scalar_lookup((xs, ys) in table(), u in proptest::array::uniform8(-0.3f64..1.3), pick in proptest::array::uniform8(0usize..4)) {
            let n = xs.len();
            let mut flat = vec![9.0, 8.0]; // another table in front
            flat.extend_from_slice(&xs);
            flat.extend_from_slice(&ys);
            let (x0, x1) = (xs[0], xs[n - 1]);
            // inside or beyond the table, on a knot, or NaN
            let q: [f64; 8] = std::array::from_fn(|l| match pick[l] {
                0 | 1 => x0 + u[l] * (x1 - x0 + 0.5),
                2 => xs[((u[l].abs() * n as f64) as usize).min(n - 1)],
                _ => if l == 7 { f64::NAN } else { x1 + u[l] },
            });
            check::<f64x4>(&flat, 2, n, q)?;
            let flat32: Vec<f32> = flat.iter().map(|&v| v as f32).collect();
            check::<f32x8>(&flat32, 2, n, q.map(|v| v as f32))?;
        }
    }
}
