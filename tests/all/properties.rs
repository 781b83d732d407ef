//! properties tests: proptest over the f64 functions of the models, the
//! load-curve lookup and the input paths.

use approx::relative_eq;
use hillbatch::curves::{curve_lookup, Tables};
use hillbatch::models::linear_hill::linear_steady_force;
use hillbatch::models::lsdyna_mat15::lsdyna_fpe_exp;
use hillbatch::models::martins1998::{
    martins_ce_rate, martins_fl, martins_fpe, martins_fse, martins_fv,
};
use hillbatch::paths::{eval_path, to_clock, Path};
use proptest::prelude::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------- martins1998

proptest! {
    #![proptest_config(config())]

    #[test]
    fn martins_fl_bounded_peaked_and_symmetric(d in -1.0f64..1.0) {
        let f = martins_fl(1.0 + d);
        prop_assert!((0.0..=1.0).contains(&f), "f_L({}) = {f} outside [0, 1]", 1.0 + d);
        prop_assert!(f <= martins_fl(1.0), "f_L({}) = {f} above f_L(1) = {}", 1.0 + d, martins_fl(1.0));
        prop_assert!(relative_eq!(martins_fl(1.0), 1.0, max_relative = 1e-15));
        // symmetric around 1 (to the rounding of 1 ± d)
        let g = martins_fl(1.0 - d);
        // away from the edges 0.5 and 1.5, where rounding of 1 ± d can flip the branch
        prop_assume!((d.abs() - 0.5).abs() > 1e-12);
        prop_assert!(relative_eq!(f, g, epsilon = 1e-12), "f_L(1 + {d}) = {f}, f_L(1 - {d}) = {g}");
        // the formula inside the support
        if d.abs() < 0.5 {
            prop_assert!(relative_eq!(f, 1.0 - 4.0 * d * d, epsilon = 1e-12), "f_L(1 + {d}) = {f}");
        } else {
            prop_assert_eq!(f, 0.0);
        }
    }

    #[test]
    fn martins_fv_non_decreasing(x in -20.0f64..10.0, dx in 0.0f64..10.0) {
        let (a, b) = (martins_fv(x), martins_fv(x + dx));
        prop_assert!(a <= b, "f_V({x}) = {a} > f_V({}) = {b}", x + dx);
        let top = 1.0 + std::f64::consts::PI / (4.0 * 5.0f64.atan());
        prop_assert!((0.0..=top * (1.0 + 1e-15)).contains(&a), "f_V({x}) = {a} outside [0, {top}]");
    }

    #[test]
    fn martins_fv_and_fl_continuous_at_break_points(eps in 1e-15f64..1e-9) {
        // |f(x0 + ε) − f(x0 − ε)| ≤ 2 ε max|f'| (+ rounding): f_V' ≤ 0.5/atan 5 < 0.4, f_L' ≤ 4
        for x0 in [-10.0, 2.0] {
            let (lo, hi) = (martins_fv(x0 - eps), martins_fv(x0 + eps));
            prop_assert!((hi - lo).abs() <= 2.0 * 0.4 * eps + 1e-14, "f_V jumps at {x0}: {lo} -> {hi} (eps {eps})");
            let at = martins_fv(x0);
            prop_assert!((at - lo).abs() <= 0.4 * eps + 1e-14 && (hi - at).abs() <= 0.4 * eps + 1e-14,
                "f_V({x0}) = {at} between {lo} and {hi}");
        }
        for x0 in [0.5, 1.5] {
            let (lo, hi) = (martins_fl(x0 - eps), martins_fl(x0 + eps));
            prop_assert!((hi - lo).abs() <= 2.0 * 4.0 * eps + 1e-14, "f_L jumps at {x0}: {lo} -> {hi} (eps {eps})");
            prop_assert!(martins_fl(x0).abs() <= 1e-14, "f_L({x0}) = {}", martins_fl(x0));
        }
    }

    #[test]
    fn martins_fpe_fse_non_negative_and_monotone(
        x in 0.0f64..2.0, dx in 0.0f64..0.5, c in 0.0f64..10.0, a in 0.0f64..2.0,
        e in -0.1f64..0.15, de in 0.0f64..0.05,
    ) {
        let (p1, p2) = (martins_fpe(x, c, a), martins_fpe(x + dx, c, a));
        prop_assert!(p1 >= 0.0, "f_PE({x}; c {c}, A {a}) = {p1}");
        prop_assert!(p1 <= p2, "f_PE({x}) = {p1} > f_PE({}) = {p2} (c {c}, A {a})", x + dx);
        let (s1, s2) = (martins_fse(e), martins_fse(e + de));
        prop_assert!(s1 >= 0.0, "f_SE({e}) = {s1}");
        prop_assert!(s1 <= s2, "f_SE({e}) = {s1} > f_SE({}) = {s2}", e + de);
    }

    #[test]
    fn martins_ce_rate_inverts_fv(y in 1e-6f64..1.57, af_l in 0.01f64..1.0, e_se in 0.0f64..0.05, lfd in -1.0f64..1.0) {
        let f_se = y * af_l;
        let rate = martins_ce_rate(f_se, af_l, e_se, lfd);
        prop_assert!((-10.0..=2.0).contains(&rate), "rate {rate} outside [-10, 2] /s");
        let back = martins_fv(rate) * af_l;
        prop_assert!(relative_eq!(back, f_se, epsilon = 1e-12, max_relative = 1e-10),
            "y {y} a f_L {af_l}: rate {rate}, f_V(rate) a f_L = {back}, f_SE = {f_se}");
    }
}

// --------------------------------------------------------------- lsdyna-mat15

proptest! {
    #![proptest_config(config())]

    #[test]
    fn lsdyna_fpe_exp_monotone(l in 0.0f64..3.0, dl in 0.0f64..1.0, lmax in 0.05f64..2.0, ksh in 0.1f64..20.0) {
        let (a, b) = (lsdyna_fpe_exp(l, lmax, ksh), lsdyna_fpe_exp(l + dl, lmax, ksh));
        prop_assert!(a >= 0.0, "f_PE({l}) = {a}");
        prop_assert!(a <= b, "f_PE({l}) = {a} > f_PE({}) = {b} (LMAX {lmax}, KSH {ksh})", l + dl);
    }

    #[test]
    fn lsdyna_fpe_exp_continuous_at_one(eps in 0.0f64..1e-9, lmax in 0.05f64..2.0, ksh in 0.1f64..20.0) {
        // slope at L = 1+ is (KSH/LMAX)/(exp(KSH) − 1)
        let slope = ksh / lmax / (ksh.exp() - 1.0);
        let right = lsdyna_fpe_exp(1.0 + eps, lmax, ksh);
        prop_assert!(right >= 0.0 && right <= 2.0 * slope * eps + 1e-15,
            "f_PE(1 + {eps}) = {right} (LMAX {lmax}, KSH {ksh}, slope {slope})");
        prop_assert_eq!(lsdyna_fpe_exp(1.0 - eps, lmax, ksh), 0.0);
    }
}

/// A strictly increasing table of 1..=16 points.
fn table() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (1usize..=16).prop_flat_map(|n| {
        (
            -10.0f64..10.0,
            prop::collection::vec(1e-3f64..5.0, n - 1),
            prop::collection::vec(-100.0f64..100.0, n),
        )
            .prop_map(|(x0, dxs, ys)| {
                let mut xs = vec![x0];
                for d in dxs {
                    let last = *xs.last().unwrap();
                    xs.push(last + d);
                }
                (xs, ys)
            })
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn curve_lookup_knots_bounds_and_holds((xs, ys) in table(), u in -0.2f64..1.2, junk in 0usize..3) {
        // the table sits behind `junk` other tables in the flat array
        let mut t = Tables::default();
        for k in 0..junk {
            t.push(&[0.0, 1.0 + k as f64], &[7.0, -7.0]);
        }
        let off = t.push(&xs, &ys);
        let n = xs.len();
        for k in 0..n {
            let (y, _) = curve_lookup(&t.data, off, n, xs[k]);
            prop_assert!(relative_eq!(y, ys[k], epsilon = 1e-12 * ys[k].abs().max(1.0)), "knot {k}: x {} got {y}, want {}", xs[k], ys[k]);
        }
        let (x0, x1) = (xs[0], xs[n - 1]);
        let xq = x0 + u * (x1 - x0 + 1.0);
        let (y, slope) = curve_lookup(&t.data, off, n, xq);
        let lo = ys.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let pad = 1e-12 * lo.abs().max(hi.abs()).max(1.0);
        prop_assert!(y >= lo - pad && y <= hi + pad, "x {xq}: y {y} outside [{lo}, {hi}]");
        if xq <= x0 {
            prop_assert_eq!(y, ys[0]);
            prop_assert_eq!(slope, 0.0);
        }
        if xq >= x1 {
            prop_assert_eq!(y, ys[n - 1]);
            prop_assert_eq!(slope, 0.0);
        }
        // far beyond the ends
        prop_assert_eq!(curve_lookup(&t.data, off, n, x0 - 1e6).0, ys[0]);
        prop_assert_eq!(curve_lookup(&t.data, off, n, x1 + 1e6).0, ys[n - 1]);
        // inside a segment: the straight line through its end points
        if n > 1 && xq > x0 && xq < x1 {
            let k = xs.iter().rposition(|&x| x <= xq).unwrap();
            let want = ys[k] + (ys[k + 1] - ys[k]) * (xq - xs[k]) / (xs[k + 1] - xs[k]);
            prop_assert!(relative_eq!(y, want, epsilon = 1e-9 * lo.abs().max(hi.abs()).max(1.0)), "x {xq}: got {y}, want {want}");
        }
    }
}

// ---------------------------------------------------------------------- paths

/// Random paths with times in [0, 2] s and values in [-2, 2].
fn path() -> impl Strategy<Value = Path> {
    let v = -2.0f64..2.0;
    let t = 0.0f64..2.0;
    prop_oneof![
        v.clone().prop_map(|value| Path::Constant { value }),
        (v.clone(), v.clone(), t.clone()).prop_map(|(before, after, t0)| Path::Step {
            before,
            after,
            t0
        }),
        (v.clone(), v.clone(), t.clone(), 0.0f64..1.0).prop_map(|(low, high, t_on, w)| {
            Path::Pulse {
                low,
                high,
                t_on,
                t_off: t_on + w,
            }
        }),
        (
            v.clone(),
            v.clone(),
            t.clone(),
            0.01f64..0.5,
            0.0f64..1.0,
            0u32..5
        )
            .prop_map(|(low, high, start, period, fw, count)| {
                Path::PulseTrain {
                    low,
                    high,
                    start,
                    period,
                    width: fw * period,
                    count,
                }
            }),
        (v.clone(), -5.0f64..5.0, t.clone(), 0.0f64..1.0).prop_map(|(start_value, rate, t0, w)| {
            Path::Ramp {
                start_value,
                rate,
                t0,
                t1: t0 + w,
            }
        }),
        (v.clone(), v.clone(), 0.0f64..20.0, -3.0f64..3.0).prop_map(
            |(offset, amplitude, frequency, phase)| Path::Sine {
                offset,
                amplitude,
                frequency,
                phase
            }
        ),
        (1usize..8, 0.0f64..1.0).prop_flat_map(|(n, t0)| {
            (
                prop::collection::vec(0.01f64..0.5, n),
                prop::collection::vec(-2.0f64..2.0, n),
            )
                .prop_map(move |(dts, values)| {
                    let mut ts = Vec::with_capacity(n);
                    let mut acc = t0;
                    for d in dts {
                        ts.push(acc);
                        acc += d;
                    }
                    Path::Table {
                        t: ts,
                        values,
                        interpolation: Default::default(),
                    }
                })
        }),
    ]
}

/// Times [s] where the path switches, or its slope does.
fn edges(p: &Path, until: f64) -> Vec<f64> {
    match p {
        Path::Constant { .. } | Path::Sine { .. } => vec![],
        Path::Step { t0, .. } => vec![*t0],
        Path::Pulse { t_on, t_off, .. } => vec![*t_on, *t_off],
        Path::Ramp { t0, t1, .. } => vec![*t0, *t1],
        Path::Table { t, .. } => t.clone(),
        Path::PulseTrain {
            start,
            period,
            width,
            count,
            ..
        } => {
            let mut v = Vec::new();
            let mut k = 0u32;
            while start + k as f64 * period <= until + period && (*count == 0 || k <= *count) {
                v.push(start + k as f64 * period);
                v.push(start + k as f64 * period + width);
                k += 1;
            }
            v
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn packed_path_agrees_with_value_at(p in path(), t in 0.0f64..3.0, h in prop::sample::select(vec![1e-4, 2.5e-4, 1e-3, 5e-3])) {
        // away from the edges (snapping moves an edge by at most a quarter substep)
        let edge_times = edges(&p, 3.0);
        prop_assume!(edge_times.iter().all(|&e| (t - e).abs() > 1e-4));
        let mut tables = Tables::default();
        let packed = p.pack(h, &mut tables);
        let (v_ref, d_ref) = p.value_at(t);
        let (v, d) = eval_path(&packed, &tables.data, t / h, t / h, 1.0 / h);
        // how far snapping onto half-substeps moved the ramp ends or table knots [s]
        let shift = edge_times.iter().map(|&e| (to_clock(e, h) * h - e).abs()).fold(0.0, f64::max);
        prop_assert!(shift <= 0.25 * h + 1e-15, "{p:?}: an edge moved by {shift} s with h = {h}");
        // slope bound of the value, and the smallest table segment
        let (slope, min_seg) = match &p {
            Path::Ramp { rate, .. } => (rate.abs(), f64::INFINITY),
            Path::Table { t: ts, values, .. } => {
                let mut sl = 0.0f64;
                let mut seg = f64::INFINITY;
                for k in 1..ts.len() {
                    sl = sl.max(((values[k] - values[k - 1]) / (ts[k] - ts[k - 1])).abs());
                    seg = seg.min(ts[k] - ts[k - 1]);
                }
                (sl, seg)
            }
            _ => (0.0, f64::INFINITY),
        };
        // value: rounding (for a sine, of its phase ωt), plus the snapped edges
        let round = match &p {
            Path::Sine { amplitude, frequency, .. } => 1e-9 * amplitude.abs() * (1.0 + frequency),
            _ => 1e-9,
        };
        let v_tol = round + 2.0 * slope * shift;
        prop_assert!((v - v_ref).abs() <= v_tol, "{p:?} at t = {t} (h {h}): packed {v}, value_at {v_ref} (tolerance {v_tol})");
        let d_round = match &p {
            Path::Sine { amplitude, frequency, .. } => 1e-9 * amplitude.abs() * (1.0 + frequency).powi(2) * 10.0,
            _ => 1e-9 * (1.0 + d_ref.abs()),
        };
        let d_tol = d_round + d_ref.abs() * 4.0 * shift / min_seg;
        prop_assert!((d - d_ref).abs() <= d_tol, "{p:?} at t = {t} (h {h}): packed rate {d}, value_at rate {d_ref} (tolerance {d_tol})");
    }

    #[test]
    fn to_clock_snaps_near_half_substeps(k in 0u32..100_000, frac in -1.0f64..1.0, h in 1e-6f64..1e-2) {
        let half = k as f64 / 2.0;
        let tol = 1e-6 * half.max(1.0);
        // well inside the snapping band: exactly the half-substep
        let near = (half + 0.5 * tol * frac) * h;
        prop_assert_eq!(to_clock(near, h), half, "t = {} h = {} (k/2 = {})", near, h, half);
        // well outside it (but not near the next half-substep): t/h unchanged
        // (tol <= 0.05 here, so off lies in [3 tol, 0.2])
        let off = 3.0 * tol + (0.2 - 3.0 * tol) * frac.abs();
        let far = (half + off) * h;
        let got = to_clock(far, h);
        prop_assert_eq!(got, far / h, "t = {} h = {}: not snapped", far, h);
        prop_assert!((got - half).abs() > tol, "t = {far} h = {h}: snapped to {got}");
    }
}

// ---------------------------------------------------------------- linear-hill

proptest! {
    #![proptest_config(config())]

    #[test]
    fn linear_hill_steady_force_is_linear(
        kse in prop_oneof![1.0f64..500.0, -500.0f64..-1.0],
        kpe in -500.0f64..500.0,
        dl1 in -0.01f64..0.01, dl2 in -0.01f64..0.01,
        a1 in -5.0f64..5.0, a2 in -5.0f64..5.0,
        c in -3.0f64..3.0,
    ) {
        prop_assume!((kse + kpe).abs() > 0.05 * kse.abs().max(kpe.abs()));
        let f = |dl: f64, a: f64| linear_steady_force(kse, kpe, dl, a);
        // scale of the terms, for the rounding of the cancelling sums
        let scale = kse.abs() * (kpe.abs() * 0.02 + 10.0) / (kse + kpe).abs();
        let sum = f(dl1 + dl2, a1 + a2);
        let parts = f(dl1, a1) + f(dl2, a2);
        prop_assert!(relative_eq!(sum, parts, epsilon = 1e-12 * scale), "superposition: {sum} vs {parts}");
        let scaled = f(c * dl1, c * a1);
        prop_assert!(relative_eq!(scaled, c * f(dl1, a1), epsilon = 1e-12 * scale), "homogeneity: {scaled} vs {}", c * f(dl1, a1));
        prop_assert!(relative_eq!(f(0.0, 0.0), 0.0, epsilon = 0.0));
        // the closed form F∞ = K_se (K_pe ΔL + A)/(K_se + K_pe)
        let want = kse * (kpe * dl1 + a1) / (kse + kpe);
        prop_assert!(relative_eq!(f(dl1, a1), want, epsilon = 1e-12 * scale, max_relative = 1e-12));
    }
}
