//! S4: linear Hill model of the gastrocnemius in COMSOL (seed
//! `002_23d445579cfea286.txt`, eq. 3.4, table 4.2; docs/models/linear_hill.md).
//!
//! `dF/dt = (K_se/p)(K_pe ΔL + p dL/dt − (1 + K_pe/K_se) F + A)`, with
//! `ΔL = L − L_rest` and the active force `A(t) = A_max · a(t)`, `a(t)` the
//! prescribed activation path in [0, 1] (**choice**: the seed gives A as a
//! force column of its table; we scale it by an activation path).
//! For constant ΔL and A the force relaxes with `τ = p/(K_se + K_pe)` to
//! `F∞ = K_se (K_pe ΔL + A)/(K_se + K_pe)`.
//! WGSL twin: `shaders/linear_hill.wgsl`.

use crate::model::*;
use crate::real::Real;

crate::model_card!("linear_hill");

/// The model.
pub struct LinearHill;

/// Steady force `F∞ = K_se (K_pe ΔL + A)/(K_se + K_pe)` \[N\]; 0 where
/// `K_se + K_pe = 0` (no steady state).
#[inline(always)]
pub fn linear_steady_force<T: Real>(k_se: T, k_pe: T, delta_l: T, a_force: T) -> T {
    let den = k_se + k_pe;
    T::select(
        T::zero(),
        k_se * (k_pe * delta_l + a_force) / den,
        den.cmp_ne(T::zero()),
    )
}

/// Force rate of seed 002 eq. 3.4 [N/s].
#[inline(always)]
pub fn linear_force_rate<T: Real>(
    k_se: T,
    k_pe: T,
    p: T,
    delta_l: T,
    l_dot: T,
    f: T,
    a_force: T,
) -> T {
    (k_se / p) * (k_pe * delta_l + p * l_dot - (T::one() + k_pe / k_se) * f + a_force)
}

/// The linear Hill model at one instant: the stretch, the active force and
/// the force rate.
#[derive(Debug, Clone, Copy)]
pub struct LinearHillEval<T> {
    /// The force state F \[N\].
    f: T,
    /// Stretch ΔL = L − L_rest \[m\].
    delta_l: T,
    /// Active force A = A_max a \[N\].
    a_force: T,
    /// dF/dt [N/s] (eq. 3.4).
    rate: T,
}

impl<T: Real> Evaluation<T> for LinearHillEval<T> {
    #[inline(always)]
    fn deriv(&self) -> State<T> {
        padded([self.rate])
    }

    #[inline(always)]
    fn outputs(&self) -> Outputs<T> {
        let f = self.f;
        Outputs {
            force: f,
            channels: padded([f, self.a_force, self.delta_l, self.rate]),
            state: padded([f]),
        }
    }
}

impl Model for LinearHill {
    type Eval<'a, T: Real> = LinearHillEval<T>;

    fn init_at<T: Real>(at: At<'_, T>, given: Option<&State<T>>) -> State<T> {
        let At { p, inp, .. } = at;
        let p = Params::from_slice(p);
        if let Some(g) = given {
            return padded([g[0]]);
        }
        // steady force for the inputs at t = 0
        let delta_l = inp.length - p.l_rest;
        padded([linear_steady_force(p.k_se, p.k_pe, delta_l, p.a_max * inp.drive)])
    }
    #[inline(always)]
    fn eval<'a, T: Real>(at: At<'a, T>) -> LinearHillEval<T> {
        let At { p, inp, x, .. } = at;
        let p = Params::from_slice(p);
        // stretch and active force
        let delta_l = inp.length - p.l_rest;
        let a_force = p.a_max * inp.drive;
        // force rate (eq. 3.4)
        let rate = linear_force_rate(p.k_se, p.k_pe, p.p, delta_l, inp.velocity, x[0], a_force);
        LinearHillEval {
            f: x[0],
            delta_l,
            a_force,
            rate,
        }
    }

    fn force_scale<T: Real>(p: &[T]) -> T {
        // the largest of the active force and the two springs at one rest length
        let p = Params::from_slice(p);
        (p.a_max.abs())
            .max((p.k_se * p.l_rest).abs())
            .max((p.k_pe * p.l_rest).abs())
    }

    fn curve(name: &str, x: f64, p: &[f64], _cv: &Curves<f64>) -> Option<f64> {
        let p = Params::from_slice(p);
        Some(match name {
            "steady-force-length" => linear_steady_force(p.k_se, p.k_pe, x, 0.0),
            "steady-force-activation" => linear_steady_force(p.k_se, p.k_pe, 0.0, p.a_max * x),
            _ => return None,
        })
    }

    fn info() -> &'static ModelInfo {
        &INFO
    }
}
