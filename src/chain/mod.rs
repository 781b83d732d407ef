//! The Günther et al. 2012 Hill-type CE chain with distributed mass
//! (seed `003_445530c3b5c0eda2.txt`, section 2, section 3 and appendix A;
//! docs/models/gunther2012_chain.md), model id `gunther2012-chain`.
//!
//! `I_M` contractile elements (CEs) alternate with `I_M + 1` point masses of
//! `M/(I_M + 1)` each. Mass 0 is fixed at x = 0, mass `I_M` is free; no
//! elasticity, no gravity, constant activity `q`; every CE starts at its
//! optimal length `l_opt = l_M_opt/I_M`, at rest, pulling with `q F_max`.
//! This is its own engine: the chain carries `2 I_M` states (up to 64), more
//! than the `Model` trait's `MAX_STATE`.
//!
//! State (per muscle): `d_k = l_k − l_opt` \[m\], the CE length deviations, and
//! `w_k` [m/s], the velocities of the movable masses `k + 1` (k = 0 … I_M−1).
//! CE k joins mass k and mass k + 1, its velocity is `v_k = w_k − w_{k−1}`
//! (`w_{−1} = 0`), positive when lengthening. Equations of motion:
//! `d_k' = v_k`, `m w_k' = F_{k+1} − F_k` (`F_{I_M} = 0`: the free end).
//!
//! CE force (each from its own length and velocity):
//! - `f_isom(l) = exp(−|(l/l_opt − 1)/ΔW|^ν)`, ascending (`l < l_opt`) and
//!   descending branch parameters (our choice 0.35/3.0 and 0.35/1.5, docs/models/gunther2012_chain.md §CE force).
//! - concentric (`v ≤ 0`): `F = F_max ((q f_isom + A_rel)/(1 − v/(l_opt B_rel)) − A_rel)`,
//!   extrapolated beyond v_max (compressive down to `−A_rel F_max`, as the seed allows).
//! - eccentric (`v > 0`), **our choice** (the seed is silent: its CEs only
//!   shorten): the Haeufle et al. 2014 eccentric hyperbola of the same group,
//!   the same formula with `A_e = −F_ecc q f_isom`,
//!   `B_e = q f_isom (1 − F_ecc)/(q f_isom + A_rel) · B_rel/S_ecc`: continuous in F
//!   at v = 0, slope ratio `S_ecc` (default 2), asymptote `F_ecc q f_isom F_max` (1.5).
//! - `fv_linear = 1` replaces both by the linearisation at v = 0 (seed eq. A.1),
//!   `F = F0 + (F0 + A) v/B`, `F0 = q f_isom F_max`, `A = A_rel F_max`, `B = B_rel l_opt`.
//!
//! Integrators (see [`chain_ros2_step`]): the system is stiff (τ ≈ 3e-6 s at v = 0 for
//! the small muscle with I_M = 1, down to ≈ 3e-9 s for I_M = 32), so all
//! paths use the L-stable two-stage Rosenbrock–W method ROS2 (γ = 1 + 1/√2,
//! Verwer et al. 1999) with the exact Jacobian; its linear system reduces to
//! one tridiagonal (Thomas) solve of size I_M. The `cpu-f64` reference steps
//! adaptively (embedded first-order estimate, weighted RMS error ≤ 1 with
//! `rtol`, `atol` relative to the muscle's length and velocity scales,
//! default 1e-9); `cpu-f32` and `gpu` take `substeps` fixed steps per output
//! step, the same code (`cpu-f32` is the Rust twin of
//! `shaders/gunther2012_chain.wgsl`).

pub mod card;
pub mod gpu;
pub mod output;
pub mod spec;

// the card (id, parameters, presets, states, channels, checks) under the
// chain's own paths: `chain::PARAMS`, `chain::CHAIN_ID`, …
pub use card::*;

use crate::error::{Error, Result};
use crate::model::DIVERGENCE_FACTOR;
// the chain stays scalar (f64 reference, f32 twin): ordered, one lane
use crate::real::RealScalar as Real;
use crate::results::{Status, Summary, Trajectories};
use rayon::prelude::*;

/// Largest population.
pub const MAX_MUSCLES: usize = 1 << 24;
/// Floor of magnitudes that are divided by (sign kept).
pub const TINY: f64 = 1.0e-30;
/// ROS2's γ = 1 + 1/√2.
pub const ROS2_GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

/// A population of chains: one parameter row per muscle.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainPopulation {
    rows: Vec<[f64; N_PARAMS]>,
}

impl ChainPopulation {
    /// A population from its parameter rows (in [`PARAMS`] order; checked by
    /// [`ChainPopulation::validate`] before a run).
    pub fn from_rows(rows: Vec<[f64; N_PARAMS]>) -> Self {
        ChainPopulation { rows }
    }
    /// `n` muscles with the default parameters (preset `small`, I_M = 1).
    pub fn new(n: usize) -> Self {
        ChainPopulation {
            rows: vec![defaults(); n],
        }
    }
    /// `n` muscles with a preset.
    pub fn with_preset(n: usize, name: &str) -> Result<Self> {
        let mut p = Self::new(n);
        p.apply_preset(name)?;
        Ok(p)
    }
    /// Applies a preset to every muscle.
    pub fn apply_preset(&mut self, name: &str) -> Result<()> {
        let pr = preset(name)?;
        for &(k, v) in pr.values {
            self.set(k, &[v])?;
        }
        Ok(())
    }
    /// Sets a parameter: one value for all muscles, or one per muscle.
    pub fn set(&mut self, name: &str, values: &[f64]) -> Result<()> {
        let k = param_index(name).ok_or_else(|| {
            Error::unknown_param(format!("params.{name}"), CHAIN_ID, name, &PARAMS)
        })?;
        match values.len() {
            1 => self.rows.iter_mut().for_each(|r| r[k] = values[0]),
            m if m == self.rows.len() => {
                for (r, v) in self.rows.iter_mut().zip(values) {
                    r[k] = *v;
                }
            }
            m => {
                return Err(Error::setting(
                    format!("params.{name}"),
                    format!(
                        "give 1 value or {} (one per muscle), got {m}",
                        self.rows.len()
                    ),
                ))
            }
        }
        Ok(())
    }
    /// Sets one muscle's parameter.
    pub fn set_muscle(&mut self, i: usize, name: &str, v: f64) -> Result<()> {
        let k = param_index(name)
            .ok_or_else(|| Error::field(i, name, "is not a parameter of the chain"))?;
        let row = self
            .rows
            .get_mut(i)
            .ok_or_else(|| Error::setting("muscle", format!("no muscle {i}")))?;
        row[k] = v;
        Ok(())
    }
    /// Number of muscles.
    pub fn len(&self) -> usize {
        self.rows.len()
    }
    /// True if there are no muscles.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
    /// Parameters of muscle `i`, in [`PARAMS`] order.
    pub fn params(&self, i: usize) -> &[f64; N_PARAMS] {
        &self.rows[i]
    }
    /// Number of CEs of muscle `i`.
    pub fn n_ce(&self, i: usize) -> usize {
        self.rows[i][P_I_M] as usize
    }
    /// Largest I_M in the population.
    pub fn max_ce(&self) -> usize {
        (0..self.len()).map(|i| self.n_ce(i)).max().unwrap_or(1)
    }
    /// Checks every muscle; the first bad field is an error naming the
    /// muscle and the field.
    pub fn validate(&self) -> Result<()> {
        if self.rows.is_empty() {
            return Err(Error::EmptyPopulation);
        }
        if self.rows.len() > MAX_MUSCLES {
            return Err(Error::TooLarge(format!(
                "{} chains, at most {MAX_MUSCLES}",
                self.rows.len()
            )));
        }
        for (i, r) in self.rows.iter().enumerate() {
            check_row(r).map_err(|(f, why)| Error::field(i, f, why))?;
        }
        Ok(())
    }
}

/// The protocol of a chain run: the force step at t = 0 (the seed's only
/// load case), observed for `duration`.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainProtocol {
    /// Simulated time \[s\].
    pub duration: f64,
    /// Output step \[s\]: summaries are taken and records may be written here.
    pub dt: f64,
    /// Record every `every`-th output step (≥ 1), starting at t = 0.
    pub every: u32,
    /// Fixed ROS2 steps per output step (`cpu-f32`, `gpu`, [`run_fixed`]).
    pub substeps: u32,
    /// Relative tolerance of the adaptive reference (`cpu-f64`).
    pub rtol: f64,
    /// Absolute tolerance of the adaptive reference, as a fraction of the
    /// muscle's length scale `l_M_opt` and velocity scale `v_M_max`.
    pub atol: f64,
    /// Channels to record (names from [`CHANNELS`] and [`CE_CHANNELS`]); empty: none.
    pub channels: Vec<String>,
}

impl ChainProtocol {
    /// A protocol of `duration` with output step `dt`, 8 substeps, tolerances 1e-9, no records.
    pub fn new(duration: f64, dt: f64) -> Self {
        ChainProtocol {
            duration,
            dt,
            every: 1,
            substeps: 8,
            rtol: 1e-9,
            atol: 1e-9,
            channels: vec![],
        }
    }
    /// Records these channels every `every` output steps.
    pub fn record(mut self, channels: &[&str], every: u32) -> Self {
        self.channels = channels.iter().map(|s| s.to_string()).collect();
        self.every = every;
        self
    }
    /// Number of output steps.
    pub fn steps(&self) -> u32 {
        (self.duration / self.dt).round().max(1.0) as u32
    }
    /// Number of records (0 without channels).
    pub fn n_records(&self) -> usize {
        if self.channels.is_empty() {
            0
        } else {
            (self.steps() / self.every) as usize + 1
        }
    }
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        let pos = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::setting(
                    format!("protocol.{f}"),
                    format!("must be finite and > 0, got {v}"),
                ))
            }
        };
        pos("duration", self.duration)?;
        pos("dt", self.dt)?;
        pos("rtol", self.rtol)?;
        pos("atol", self.atol)?;
        if self.dt > self.duration {
            return Err(Error::setting(
                "protocol.dt",
                format!(
                    "must not exceed duration {}, got {}",
                    self.duration, self.dt
                ),
            ));
        }
        if self.duration / self.dt > 1e8 {
            return Err(Error::TooLarge(format!(
                "protocol: {} output steps, at most 1e8",
                self.duration / self.dt
            )));
        }
        if self.rtol > 0.1 {
            return Err(Error::setting("protocol.rtol", "must be <= 0.1"));
        }
        if self.every == 0 {
            return Err(Error::setting("protocol.record.every", "must be >= 1"));
        }
        if self.substeps == 0 || self.substeps > 100_000 {
            return Err(Error::setting(
                "protocol.substeps",
                format!("must lie in [1, 100000], got {}", self.substeps),
            ));
        }
        for c in expand_channels(&self.channels, MAX_CE) {
            channel_code(&c, MAX_CE)?;
        }
        Ok(())
    }
}

/// Channel id of a record name: `CHANNELS` index, or
/// `CHANNELS.len() + family × MAX_CE + (k − 1)` for `l_ce_k`, `f_ce_k`, `v_ce_k`.
pub fn channel_code(name: &str, max_ce: usize) -> Result<u32> {
    if let Some(k) = CHANNELS.iter().position(|c| c.name == name) {
        return Ok(k as u32);
    }
    for (fam, c) in CE_CHANNELS.iter().enumerate() {
        if let Some(rest) = name.strip_prefix(c.name).and_then(|r| r.strip_prefix('_')) {
            if let Ok(k) = rest.parse::<usize>() {
                if (1..=max_ce).contains(&k) {
                    return Ok((CHANNELS.len() + fam * MAX_CE + k - 1) as u32);
                }
            }
        }
    }
    Err(Error::UnknownChannel {
        model: CHAIN_ID.into(),
        channel: name.into(),
        known: CHANNELS
            .iter()
            .map(|c| c.name.to_string())
            .chain(
                CE_CHANNELS
                    .iter()
                    .map(|c| format!("{} (= {0}_1 … {0}_I_M)", c.name)),
            )
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// Expands channel families (`l_ce` → `l_ce_1 … l_ce_K`) with `K = max_ce`.
pub fn expand_channels(channels: &[String], max_ce: usize) -> Vec<String> {
    let mut out = vec![];
    for c in channels {
        if CE_CHANNELS.iter().any(|f| f.name == c) {
            out.extend((1..=max_ce).map(|k| format!("{c}_{k}")));
        } else {
            out.push(c.clone());
        }
    }
    out
}

/// Results of a chain run: the shared [`crate::results::Results`], with
/// `model` [`crate::results::EngineId::Chain`] and the chain's extras
/// (`chain`: integrator steps, I_M); `peak_force`, `final_force`, `impulse`
/// are of the fixed-end force, final states `v_free` [m/s] and `l_m` \[m\].
pub type ChainResults = crate::results::Results;

// ---------------------------------------------------------------------------
// the math (twins of shaders/gunther2012_chain.wgsl, function for function)

/// One chain's constants in the float type of a path.
#[derive(Debug, Clone, Copy)]
pub struct ChainConsts<T> {
    /// Number of CEs.
    pub n: usize,
    /// Point mass M/(I_M + 1) \[kg\].
    pub m: T,
    /// F_max \[N\].
    pub f_max: T,
    /// CE optimal length l_M_opt/I_M \[m\].
    pub l_opt: T,
    /// A_rel \[1\].
    pub a_rel: T,
    /// B_rel [1/s].
    pub b_rel: T,
    /// ΔW_asc.
    pub dw_asc: T,
    /// ν_asc.
    pub nu_asc: T,
    /// ΔW_des.
    pub dw_des: T,
    /// ν_des.
    pub nu_des: T,
    /// q.
    pub q: T,
    /// S_ecc.
    pub s_ecc: T,
    /// F_ecc.
    pub f_ecc: T,
    /// 1 for the linearised force–velocity relation.
    pub fv_linear: T,
}

impl<T: Real> ChainConsts<T> {
    /// From a validated parameter row whose entries are `T` (the chain
    /// session's gradient: dual numbers, each varied parameter seeded), the
    /// derived constants computed in `T` so that they carry its tangents;
    /// the CE count from the value of `i_m`.
    pub fn from_row_t(r: &[T; N_PARAMS]) -> Self {
        let r = Params::from_slice(r);
        let n = r.i_m.f() as usize;
        ChainConsts {
            n,
            m: r.m / T::c(n as f64 + 1.0),
            f_max: r.f_max,
            l_opt: r.l_m_opt / T::c(n as f64),
            a_rel: r.a_rel,
            b_rel: r.b_rel,
            dw_asc: r.dw_asc,
            nu_asc: r.nu_asc,
            dw_des: r.dw_des,
            nu_des: r.nu_des,
            q: r.q,
            s_ecc: r.s_ecc,
            f_ecc: r.f_ecc,
            fv_linear: r.fv_linear,
        }
    }

    /// From a validated parameter row.
    pub fn from_row(r: &[f64; N_PARAMS]) -> Self {
        let r = Params::from_slice(r);
        let n = r.i_m as usize;
        ChainConsts {
            n,
            m: T::c(r.m / (n as f64 + 1.0)),
            f_max: T::c(r.f_max),
            l_opt: T::c(r.l_m_opt / n as f64),
            a_rel: T::c(r.a_rel),
            b_rel: T::c(r.b_rel),
            dw_asc: T::c(r.dw_asc),
            nu_asc: T::c(r.nu_asc),
            dw_des: T::c(r.dw_des),
            nu_des: T::c(r.nu_des),
            q: T::c(r.q),
            s_ecc: T::c(r.s_ecc),
            f_ecc: T::c(r.f_ecc),
            fv_linear: T::c(r.fv_linear),
        }
    }
}

/// Per-muscle working arrays (WGSL: `var<private>` arrays of the same names).
#[derive(Debug, Clone)]
pub struct ChainWork<T> {
    /// State: CE length deviations d = l − l_opt \[m\].
    pub d: [T; MAX_CE],
    /// State: velocities of the movable masses [m/s].
    pub w: [T; MAX_CE],
    /// Argument state of an evaluation (and the step's result).
    pub td: [T; MAX_CE],
    /// Argument velocities of an evaluation (and the step's result).
    pub tw: [T; MAX_CE],
    /// CE forces at the last evaluation \[N\].
    pub f: [T; MAX_CE],
    /// dF/dl at the last evaluation [N/m].
    pub kap: [T; MAX_CE],
    /// dF/dv at the last evaluation [N s/m].
    pub del: [T; MAX_CE],
    /// Right-hand side / solution, length part.
    pub rd: [T; MAX_CE],
    /// Right-hand side / solution, velocity part.
    pub rw: [T; MAX_CE],
    /// Stage 1, length part.
    pub k1d: [T; MAX_CE],
    /// Stage 1, velocity part.
    pub k1w: [T; MAX_CE],
    /// Factorisation: dF/dl at the step's start.
    pub sk: [T; MAX_CE],
    /// Factorisation: the coefficients c_k = dF/dv + γ h dF/dl.
    pub cc: [T; MAX_CE],
    /// Factorisation: Thomas super-diagonal ratios.
    pub cp: [T; MAX_CE],
    /// Factorisation: Thomas inverse pivots.
    pub den: [T; MAX_CE],
    /// Error estimate, length part.
    pub ed: [T; MAX_CE],
    /// Error estimate, velocity part.
    pub ew: [T; MAX_CE],
}

impl<T: Real> ChainWork<T> {
    /// Zeroed arrays: every CE at l_opt, at rest.
    pub fn new() -> Self {
        let z = [T::zero(); MAX_CE];
        ChainWork {
            d: z,
            w: z,
            td: z,
            tw: z,
            f: z,
            kap: z,
            del: z,
            rd: z,
            rw: z,
            k1d: z,
            k1w: z,
            sk: z,
            cc: z,
            cp: z,
            den: z,
            ed: z,
            ew: z,
        }
    }
}

impl<T: Real> Default for ChainWork<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// `x` with its magnitude floored at [`TINY`], sign kept (0 counts as +).
#[inline(always)]
pub fn chain_guard<T: Real>(x: T) -> T {
    let tiny = T::c(TINY);
    T::select(x, T::select(tiny, -tiny, x < T::zero()), x.abs() < tiny)
}

/// Isometric force–length `f_isom(l_rel)` \[1\] and its slope d f/d l_rel.
#[inline(always)]
pub fn chain_f_isom<T: Real>(l_rel: T, dw_asc: T, nu_asc: T, dw_des: T, nu_des: T) -> (T, T) {
    let x = l_rel - T::one();
    let asc = x < T::zero();
    let dw = T::select(dw_des, dw_asc, asc);
    let nu = T::select(nu_des, nu_asc, asc);
    // |x|/dw floored (pow(0, nu) is undefined in wgsl)
    let z = (x.abs() / dw).max(T::c(TINY));
    let zn = z.powf(nu);
    let f = (-zn).exp();
    // slope: -f nu z^(nu-1) sign(x) / dw
    let sgn = T::select(T::one(), -T::one(), asc);
    let df = -f * nu * zn / z * sgn / dw;
    (f, df)
}

/// Hill constants `(A_rel, B_rel)` \[1\], [1/s] of the CE at `qf = q F_isom`
/// and velocity `v` [m/s]: the concentric ones, Haeufle's eccentric ones
/// (doi:10.1016/j.jbiomech.2013.12.007) where `v > 0`.
#[inline(always)]
pub fn chain_hill_consts<T: Real>(c: &ChainConsts<T>, qf: T, v: T) -> (T, T) {
    let a_ecc = -c.f_ecc * qf;
    let b_ecc = (qf * (T::one() - c.f_ecc) / chain_guard(qf + c.a_rel) * c.b_rel / c.s_ecc)
        .min(-T::c(TINY));
    let ecc = v > T::zero();
    (
        T::select(c.a_rel, a_ecc, ecc),
        T::select(c.b_rel, b_ecc, ecc),
    )
}

/// The hyperbola `F = F_max ((qf + A)/(1 − v/(l_opt B)) − A)` \[N\] at
/// `qf`, its length slope `dqf` [1/m] and velocity `v` [m/s]:
/// `[F, dF/dl, dF/dv]`.
#[inline(always)]
pub fn chain_hyperbola<T: Real>(c: &ChainConsts<T>, qf: T, dqf: T, v: T) -> [T; 3] {
    let (a, b) = chain_hill_consts(c, qf, v);
    let lb = c.l_opt * b;
    let u = chain_guard(T::one() - v / lb);
    let num = qf + a;
    [
        c.f_max * (num / u - a),
        c.f_max * dqf / u,
        c.f_max * num / (u * u * lb),
    ]
}

/// The force-velocity relation linearised at `v = 0`:
/// `F = F_max (qf + (qf + A) v/(l_opt B))` \[N\], `[F, dF/dl, dF/dv]`.
#[inline(always)]
pub fn chain_linearised<T: Real>(c: &ChainConsts<T>, qf: T, dqf: T, v: T) -> [T; 3] {
    let lb0 = c.l_opt * c.b_rel;
    let f = c.f_max * (qf + (qf + c.a_rel) * v / lb0);
    [
        f,
        c.f_max * dqf * (T::one() + v / lb0),
        c.f_max * (qf + c.a_rel) / lb0,
    ]
}

/// CE force \[N\] of length deviation `d` \[m\] and velocity `v` [m/s], with
/// dF/dl [N/m] and dF/dv [N s/m]: `[F, dF/dl, dF/dv]`, from the hyperbola
/// or (`fv_linear`) its linearisation.
#[inline(always)]
pub fn chain_ce_force<T: Real>(c: &ChainConsts<T>, d: T, v: T) -> [T; 3] {
    let (fi, dfi) = chain_f_isom(
        T::one() + d / c.l_opt,
        c.dw_asc,
        c.nu_asc,
        c.dw_des,
        c.nu_des,
    );
    let qf = c.q * fi;
    let dqf = c.q * dfi / c.l_opt;
    let hyp = chain_hyperbola(c, qf, dqf, v);
    let lin = chain_linearised(c, qf, dqf, v);
    let linear = c.fv_linear > T::c(0.5);
    std::array::from_fn(|k| T::select(hyp[k], lin[k], linear))
}

/// Evaluates the chain at the state in `td`, `tw`: forces and their slopes
/// into `f`, `kap`, `del`, the derivative into `rd`, `rw`.
#[inline(always)]
pub fn chain_eval<T: Real>(c: &ChainConsts<T>, s: &mut ChainWork<T>) {
    let n = c.n;
    // forces of every CE from its own length and velocity
    let mut w_prev = T::zero();
    for k in 0..n {
        let v = s.tw[k] - w_prev;
        let r = chain_ce_force(c, s.td[k], v);
        s.f[k] = r[0];
        s.kap[k] = r[1];
        s.del[k] = r[2];
        s.rd[k] = v;
        w_prev = s.tw[k];
    }
    // mass k+1 is pulled back by CE k and forward by CE k+1
    let inv_m = T::one() / chain_guard(c.m);
    for k in 0..n {
        let f_next = if k + 1 < n { s.f[k + 1] } else { T::zero() };
        s.rw[k] = (f_next - s.f[k]) * inv_m;
    }
}

/// The step's scales `(γ h, γ h/m)` that the factorisation and the solve of
/// `I − γ h J` share.
#[inline(always)]
pub fn chain_step_scales<T: Real>(c: &ChainConsts<T>, h: T) -> (T, T) {
    let gh = T::c(ROS2_GAMMA) * h;
    (gh, gh / chain_guard(c.m))
}

/// Factorises `I − γ h J` from the slopes in `kap`, `del`: the velocity
/// Schur complement `I + (γ h/m) Dᵀ diag(del + γ h kap) D` is tridiagonal.
#[inline(always)]
pub fn chain_factor<T: Real>(c: &ChainConsts<T>, s: &mut ChainWork<T>, h: T) {
    let n = c.n;
    let (gh, sm) = chain_step_scales(c, h);
    // coefficients of the weighted laplacian
    for k in 0..n {
        s.sk[k] = s.kap[k];
        s.cc[k] = s.del[k] + gh * s.kap[k];
    }
    // thomas forward sweep on the matrix
    let mut cp_prev = T::zero();
    for j in 0..n {
        let c_next = if j + 1 < n { s.cc[j + 1] } else { T::zero() };
        let diag = T::one() + sm * (s.cc[j] + c_next);
        let sub = -sm * s.cc[j];
        let piv = chain_guard(diag - T::select(T::zero(), sub * cp_prev, j > 0));
        s.den[j] = T::one() / piv;
        s.cp[j] = -sm * c_next * s.den[j];
        cp_prev = s.cp[j];
    }
}

/// Solves `(I − γ h J) k = r` in place on `rd`, `rw` with the factorisation.
#[inline(always)]
pub fn chain_solve<T: Real>(c: &ChainConsts<T>, s: &mut ChainWork<T>, h: T) {
    let n = c.n;
    let (gh, sm) = chain_step_scales(c, h);
    // reduced right-hand side: rw - (γh/m) Dᵀ(kap rd)
    for j in 0..n {
        let g_next = if j + 1 < n {
            s.sk[j + 1] * s.rd[j + 1]
        } else {
            T::zero()
        };
        s.rw[j] = s.rw[j] - sm * (s.sk[j] * s.rd[j] - g_next);
    }
    // forward substitution
    let mut y_prev = T::zero();
    for j in 0..n {
        let sub = -sm * s.cc[j];
        let y = (s.rw[j] - T::select(T::zero(), sub * y_prev, j > 0)) * s.den[j];
        s.rw[j] = y;
        y_prev = y;
    }
    // back substitution
    let mut x_next = T::zero();
    for jj in 0..n {
        let j = n - 1 - jj;
        let x = s.rw[j] - T::select(T::zero(), s.cp[j] * x_next, j + 1 < n);
        s.rw[j] = x;
        x_next = x;
    }
    // lengths: kd = rd + γh D kw
    let mut kw_prev = T::zero();
    for j in 0..n {
        s.rd[j] = s.rd[j] + gh * (s.rw[j] - kw_prev);
        kw_prev = s.rw[j];
    }
}

/// One ROS2 step of size `h` from (`d`, `w`): the new state into `td`, `tw`,
/// the embedded error estimate `h/2 (k1 + k2)` into `ed`, `ew`.
///
/// ROS2: `(I − γhJ) k1 = f(y)`, `(I − γhJ) k2 = f(y + h k1) − 2 k1`,
/// `y⁺ = y + 3/2 h k1 + 1/2 h k2`; L-stable, order 2 for any J (a W-method).
#[inline(always)]
pub fn chain_ros2_step<T: Real>(c: &ChainConsts<T>, s: &mut ChainWork<T>, h: T) {
    let n = c.n;
    let two = T::c(2.0);
    let half = T::c(0.5);
    // stage 1 at the step's start
    for k in 0..n {
        s.td[k] = s.d[k];
        s.tw[k] = s.w[k];
    }
    chain_eval(c, s);
    chain_factor(c, s, h);
    chain_solve(c, s, h);
    for k in 0..n {
        s.k1d[k] = s.rd[k];
        s.k1w[k] = s.rw[k];
        s.td[k] = s.d[k] + h * s.rd[k];
        s.tw[k] = s.w[k] + h * s.rw[k];
    }
    // stage 2 at y + h k1
    chain_eval(c, s);
    for k in 0..n {
        s.rd[k] = s.rd[k] - two * s.k1d[k];
        s.rw[k] = s.rw[k] - two * s.k1w[k];
    }
    chain_solve(c, s, h);
    // new state and error estimate
    for k in 0..n {
        s.td[k] = s.d[k] + h * (T::c(1.5) * s.k1d[k] + half * s.rd[k]);
        s.tw[k] = s.w[k] + h * (T::c(1.5) * s.k1w[k] + half * s.rw[k]);
        s.ed[k] = half * h * (s.k1d[k] + s.rd[k]);
        s.ew[k] = half * h * (s.k1w[k] + s.rw[k]);
    }
}

/// Checks the candidate state `td`, `tw`: finite, every CE longer than 0.
#[inline(always)]
pub fn chain_state_ok<T: Real>(c: &ChainConsts<T>, s: &ChainWork<T>) -> bool {
    let mut ok = true;
    for k in 0..c.n {
        ok = ok && s.td[k].is_finite() && s.tw[k].is_finite() && c.l_opt + s.td[k] > T::zero();
    }
    ok
}

/// Outputs at the state (`d`, `w`): evaluates the forces (into `f`) and
/// returns `[v_free, f_fixed, mu_eff, a_free, l_m]`.
#[inline(always)]
pub fn chain_outputs<T: Real>(c: &ChainConsts<T>, s: &mut ChainWork<T>) -> [T; 5] {
    let n = c.n;
    let mut l_m = T::zero();
    for k in 0..n {
        s.td[k] = s.d[k];
        s.tw[k] = s.w[k];
        l_m = l_m + c.l_opt + s.d[k];
    }
    chain_eval(c, s);
    // free end: pulled back by the last CE only
    let a_free = s.rw[n - 1];
    let mu_eff = s.f[0] / chain_guard(-a_free);
    [s.w[n - 1], s.f[0], mu_eff, a_free, l_m]
}

/// Value of channel `code` (see [`channel_code`]) after [`chain_outputs`].
pub fn chain_channel<T: Real>(
    c: &ChainConsts<T>,
    s: &ChainWork<T>,
    out: &[T; 5],
    code: u32,
) -> f64 {
    let code = code as usize;
    if code < CHANNELS.len() {
        return out[code].f();
    }
    let fam = (code - CHANNELS.len()) / MAX_CE;
    let k = (code - CHANNELS.len()) % MAX_CE;
    if k >= c.n {
        return f64::NAN;
    }
    match fam {
        0 => (c.l_opt + s.d[k]).f(),
        1 => s.f[k].f(),
        _ => (s.w[k] - if k > 0 { s.w[k - 1] } else { T::zero() }).f(),
    }
}

// ---------------------------------------------------------------------------
// the time loops

/// How a muscle is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stepping {
    /// Adaptive ROS2 (reference) with relative and scaled absolute tolerance.
    Adaptive {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (fraction of l_M_opt and v_M_max).
        atol: f64,
    },
    /// `substeps` fixed ROS2 steps per output step.
    Fixed {
        /// Steps per output step.
        substeps: u32,
    },
}

/// One muscle's run: summary values, status, records `[record][channel]`, steps.
#[derive(Debug, Clone)]
pub struct MuscleRun {
    /// `[peak_force, time_of_peak, final_force, impulse, v_free, l_m]`.
    pub summary: [f64; 6],
    /// Status.
    pub status: Status,
    /// Records, `[record * n_channels + channel]`.
    pub records: Vec<f64>,
    /// Accepted integrator steps.
    pub steps: u64,
}

/// The fixed-end force of a run in `T` besides its `f64` figures (the
/// chain session's gradient runs on dual numbers): at every output step
/// (t = 0 included), and its peak, impulse and final value, each with the
/// tangents of `T` (the adaptive steps' sizes, chosen on the values, are
/// constants).
#[derive(Debug, Clone)]
pub struct ForceTrace<T> {
    /// `f_fixed` \[N\] at every output step.
    pub force: Vec<T>,
    /// The peak (the sample the `f64` peak is).
    pub peak: T,
    /// The impulse \[N s\] (trapezoids, as the `f64` one).
    pub impulse: T,
    /// The last force.
    pub final_force: T,
}

/// Runs one chain on the float type `T`.
pub fn run_muscle<T: Real>(
    row: &[f64; N_PARAMS],
    proto: &ChainProtocol,
    codes: &[u32],
    stepping: Stepping,
) -> MuscleRun {
    run_muscle_from(
        &ChainConsts::<T>::from_row(row),
        row,
        proto,
        codes,
        stepping,
        None,
    )
}

/// [`run_muscle`] from the chain's constants `c` (of the validated row
/// `row`), filling `trace` with the fixed-end force in `T` where given.
pub fn run_muscle_from<T: Real>(
    c: &ChainConsts<T>,
    row: &[f64; N_PARAMS],
    proto: &ChainProtocol,
    codes: &[u32],
    stepping: Stepping,
    mut trace: Option<&mut ForceTrace<T>>,
) -> MuscleRun {
    let c = *c;
    let mut s = ChainWork::<T>::new();
    let steps = proto.steps();
    let dt = proto.dt;
    let n_rec = proto.n_records();
    let mut records = vec![f64::NAN; n_rec * codes.len()];
    let f_scale = row[P_F_MAX];
    let l_scale = row[P_L_M_OPT];
    let v_scale = row[P_B_REL] / row[P_A_REL] * row[P_L_M_OPT];
    let mut out = chain_outputs(&c, &mut s);
    let write = |records: &mut Vec<f64>, r: usize, s: &ChainWork<T>, out: &[T; 5]| {
        for (q, &code) in codes.iter().enumerate() {
            records[r * codes.len() + q] = chain_channel(&c, s, out, code);
        }
    };
    if n_rec > 0 {
        write(&mut records, 0, &s, &out);
    }
    let mut peak = out[1].f();
    let mut t_peak = 0.0;
    let mut f_prev = peak;
    let mut impulse = 0.0;
    let mut f_prev_t = out[1];
    if let Some(t) = trace.as_deref_mut() {
        t.force.clear();
        t.force.push(out[1]);
        t.peak = out[1];
        t.impulse = T::zero();
    }
    let mut status = Status::Ok;
    let mut n_steps = 0u64;
    let mut h_ad = dt * 1e-6;
    'outer: for k in 0..steps {
        match stepping {
            Stepping::Fixed { substeps } => {
                let h = T::c(dt / substeps as f64);
                for _ in 0..substeps {
                    chain_ros2_step(&c, &mut s, h);
                    if !chain_state_ok(&c, &s) {
                        status = Status::Diverged { step: k + 1 };
                        break 'outer;
                    }
                    s.d = s.td;
                    s.w = s.tw;
                    n_steps += 1;
                }
            }
            Stepping::Adaptive { rtol, atol } => {
                let mut t = 0.0;
                let mut rejects = 0u32;
                while t < dt * (1.0 - 1e-12) {
                    let h = h_ad.min(dt - t);
                    chain_ros2_step(&c, &mut s, T::c(h));
                    let mut e2 = 0.0;
                    for q in 0..c.n {
                        let sd = atol * l_scale + rtol * s.d[q].f().abs().max(s.td[q].f().abs());
                        let sw = atol * v_scale + rtol * s.w[q].f().abs().max(s.tw[q].f().abs());
                        e2 += (s.ed[q].f() / sd).powi(2) + (s.ew[q].f() / sw).powi(2);
                    }
                    let err = (e2 / (2 * c.n) as f64).sqrt();
                    let ok = chain_state_ok(&c, &s) && err.is_finite();
                    let fac = if ok && err > 0.0 {
                        (0.9 * err.powf(-0.5)).clamp(0.2, 4.0)
                    } else if ok {
                        4.0
                    } else {
                        0.2
                    };
                    if ok && err <= 1.0 {
                        s.d = s.td;
                        s.w = s.tw;
                        t += h;
                        n_steps += 1;
                        rejects = 0;
                        // a step cut short by the output time keeps the old size
                        if h == h_ad {
                            h_ad = h * fac;
                        }
                    } else {
                        h_ad = h * fac;
                        rejects += 1;
                        if rejects > 60 || h_ad < dt * 1e-14 {
                            status = Status::Diverged { step: k + 1 };
                            break 'outer;
                        }
                    }
                }
            }
        }
        out = chain_outputs(&c, &mut s);
        let f_now = out[1].f();
        let mut bad = !f_now.is_finite() || f_now.abs() > DIVERGENCE_FACTOR * f_scale;
        for q in 0..c.n {
            bad = bad || !(s.f[q].f().is_finite());
        }
        if bad {
            status = Status::Diverged { step: k + 1 };
            break;
        }
        impulse += 0.5 * (f_prev + f_now) * dt;
        f_prev = f_now;
        let at_peak = f_now > peak;
        if at_peak {
            peak = f_now;
            t_peak = (k + 1) as f64 * dt;
        }
        let record = n_rec > 0 && (k + 1) % proto.every == 0;
        if record {
            write(&mut records, ((k + 1) / proto.every) as usize, &s, &out);
        }
        if let Some(t) = trace.as_deref_mut() {
            t.impulse = t.impulse + T::c(0.5) * (f_prev_t + out[1]) * T::c(dt);
            f_prev_t = out[1];
            if at_peak {
                t.peak = out[1];
            }
            if record {
                t.force.push(out[1]);
            }
        }
    }
    if status != Status::Ok {
        // frozen at the last good output step
        out = chain_outputs(&c, &mut s);
    }
    if let Some(t) = trace {
        t.final_force = out[1];
    }
    MuscleRun {
        summary: [peak, t_peak, out[1].f(), impulse, out[0].f(), out[4].f()],
        status,
        records,
        steps: n_steps,
    }
}

/// Assembles per-muscle runs into [`ChainResults`].
pub fn assemble(
    runs: Vec<MuscleRun>,
    pop: &ChainPopulation,
    proto: &ChainProtocol,
    names: Vec<String>,
    backend: &str,
    device: String,
    seconds: f64,
) -> ChainResults {
    let n = runs.len();
    let n_rec = proto.n_records();
    let nc = names.len();
    // no algebraic solve: clamped_steps stay 0
    let mut summary = Summary::zeros(n, 2);
    let mut status = vec![];
    let mut data = vec![vec![0.0; n_rec * n]; nc];
    let mut isteps = vec![];
    for (i, r) in runs.into_iter().enumerate() {
        // r.summary starts with the scalars in Summary::SCALARS order
        for (q, (_, col)) in summary.scalars_mut().into_iter().enumerate() {
            col[i] = r.summary[q];
        }
        summary.final_state[0][i] = r.summary[4];
        summary.final_state[1][i] = r.summary[5];
        status.push(r.status);
        isteps.push(r.steps);
        for rec in 0..n_rec {
            for (c, col) in data.iter_mut().enumerate() {
                col[rec * n + i] = r.records[rec * nc + c];
            }
        }
    }
    let trajectories = (n_rec > 0).then(|| Trajectories {
        channels: names,
        times: (0..n_rec)
            .map(|r| (r as u64 * proto.every as u64) as f64 * proto.dt)
            .collect(),
        data,
    });
    ChainResults {
        model: crate::results::EngineId::Chain,
        n,
        steps: proto.steps(),
        dt: proto.dt,
        backend: backend.into(),
        device,
        seconds,
        state_names: STATES.iter().map(|s| s.name.to_string()).collect(),
        summary,
        status,
        trajectories,
        names: None,
        chain: Some(crate::results::ChainExtras {
            integrator_steps: isteps,
            n_ce: (0..pop.len()).map(|i| pop.n_ce(i)).collect(),
        }),
    }
}

/// Validates and prepares a run: the expanded channel names and their codes.
pub fn prepare(pop: &ChainPopulation, proto: &ChainProtocol) -> Result<(Vec<String>, Vec<u32>)> {
    pop.validate()?;
    proto.validate()?;
    let names = expand_channels(&proto.channels, pop.max_ce());
    let codes = names
        .iter()
        .map(|c| channel_code(c, MAX_CE))
        .collect::<Result<Vec<_>>>()?;
    Ok((names, codes))
}

/// Runs every chain on the CPU in `T` with the given stepping (rayon over muscles).
pub fn run_cpu<T: Real>(
    pop: &ChainPopulation,
    proto: &ChainProtocol,
    stepping: Stepping,
    backend: &str,
) -> Result<ChainResults> {
    let t0 = std::time::Instant::now();
    let (names, codes) = prepare(pop, proto)?;
    let runs: Vec<MuscleRun> = (0..pop.len())
        .into_par_iter()
        .map(|i| run_muscle::<T>(pop.params(i), proto, &codes, stepping))
        .collect();
    Ok(assemble(
        runs,
        pop,
        proto,
        names,
        backend,
        crate::backend::cpu::cpu_name(),
        t0.elapsed().as_secs_f64(),
    ))
}

/// The `cpu-f64` reference: adaptive ROS2 with the protocol's tolerances.
pub fn run_reference(pop: &ChainPopulation, proto: &ChainProtocol) -> Result<ChainResults> {
    run_cpu::<f64>(
        pop,
        proto,
        Stepping::Adaptive {
            rtol: proto.rtol,
            atol: proto.atol,
        },
        "cpu-f64",
    )
}

/// Fixed-step ROS2 in `T` (`f32`: the `cpu-f32` path, twin of the GPU;
/// `f64`: the same scheme without round-off, to separate the two errors).
pub fn run_fixed<T: Real>(pop: &ChainPopulation, proto: &ChainProtocol) -> Result<ChainResults> {
    let name = if std::mem::size_of::<T>() == 4 {
        "cpu-f32"
    } else {
        "cpu-f64-fixed"
    };
    run_cpu::<T>(
        pop,
        proto,
        Stepping::Fixed {
            substeps: proto.substeps,
        },
        name,
    )
}

/// The chain's path on a backend (a chain runs on the muscles' one backend
/// choice, [`crate::BackendKind`]; `Auto`, which [`crate::backend::open`]
/// resolves before a run, takes the GPU path): its name and integrator.
pub fn describe(b: crate::BackendKind) -> &'static str {
    match b {
        crate::BackendKind::CpuF64 => "cpu-f64 (adaptive ROS2 reference)",
        crate::BackendKind::CpuF32 => "cpu-f32 (fixed-step ROS2)",
        crate::BackendKind::Gpu | crate::BackendKind::Auto => "gpu (fixed-step ROS2)",
    }
}

/// Runs on a backend with an open GPU context (`gpu`, needed for
/// [`crate::BackendKind::Gpu`], which `Auto` means here): the command's one
/// context, from [`crate::backend::open`].
pub fn run_on(
    pop: &ChainPopulation,
    proto: &ChainProtocol,
    b: crate::BackendKind,
    gpu: Option<&crate::backend::gpu::GpuContext>,
) -> Result<ChainResults> {
    use crate::BackendKind::*;
    match (b, gpu) {
        (CpuF64, _) => run_reference(pop, proto),
        (CpuF32, _) => run_fixed::<f32>(pop, proto),
        (Gpu | Auto, Some(ctx)) => gpu::run_gpu(ctx, pop, proto),
        (Gpu | Auto, None) => Err(Error::NoAdapter(
            "the chain's gpu path needs an open GPU context".into(),
        )),
    }
}

/// Runs on what [`crate::backend::open`] opened (its kind, its GPU context).
pub fn run_opened(
    pop: &ChainPopulation,
    proto: &ChainProtocol,
    o: &crate::backend::Opened,
) -> Result<ChainResults> {
    run_on(pop, proto, o.kind, o.gpu.as_deref())
}

/// Runs on a backend (`Gpu` and `Auto` open their own context; [`run_on`]
/// shares one).
pub fn run(
    pop: &ChainPopulation,
    proto: &ChainProtocol,
    b: crate::BackendKind,
) -> Result<ChainResults> {
    use crate::BackendKind::*;
    match b {
        CpuF64 => run_reference(pop, proto),
        CpuF32 => run_fixed::<f32>(pop, proto),
        Gpu | Auto => {
            let ctx = crate::backend::gpu::GpuContext::new()?;
            gpu::run_gpu(&ctx, pop, proto)
        }
    }
}

/// Model time constants of the seed's appendix A for the whole muscle mass:
/// `(τ(v=0), τ(v=−v_max))` \[s\], eqs. A.11 and A.12 with F0 = q F_max.
pub fn time_constants(row: &[f64; N_PARAMS]) -> (f64, f64) {
    let (m, f0, l) = (row[P_M], row[P_Q] * row[P_F_MAX], row[P_L_M_OPT]);
    let (a, b) = (row[P_A_REL], row[P_B_REL]);
    let t0 = m * l / f0 * b / (1.0 + a);
    (t0, m * l / f0 * b / a * (1.0 + a) / a)
}
