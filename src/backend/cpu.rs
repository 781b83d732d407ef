//! The CPU backends: one generic implementation, run in `f64` (the
//! reference) or `f32` (GPU precision), parallel over muscles with rayon and,
//! within a thread, over [`CpuFloat::Lanes`] muscles at once in SIMD lanes
//! (`f64x4` / `f32x8` on AVX2, `f64x8` / `f32x16` where the build targets
//! AVX-512). The scalar path ([`CpuBackend::with_lanes`]`(false)`) runs the
//! same code one muscle at a time.

use super::{Backend, Progress};
use crate::error::Result;
use crate::integrate::{run_block, MuscleSummary, PlanT};
use crate::model::Model;
use crate::plan::Plan;
use crate::real::{Real, RealScalar, MAX_LANES};
use crate::results::{Results, Status, Summary, Trajectories};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Muscles per rayon task.
const BLOCK: usize = 256;

/// A scalar precision of the CPU backends and the SIMD lane type it runs in.
pub trait CpuFloat: RealScalar {
    /// `LANES` muscles of this precision in one SIMD value.
    type Lanes: Real<Scalar = Self>;
    /// Backend name with lanes (`cpu-f64`, `cpu-f32`).
    const NAME: &'static str;
    /// Backend name of the scalar path (`cpu-f64-scalar`, `cpu-f32-scalar`).
    const SCALAR_NAME: &'static str;
}

/// `impl CpuFloat` for a float with its lanes on AVX2 and on AVX-512.
macro_rules! cpu_float {
    ($t:ty, $avx2:ty, $avx512:ty, $name:literal) => {
        impl CpuFloat for $t {
            #[cfg(not(target_feature = "avx512f"))]
            type Lanes = $avx2;
            #[cfg(target_feature = "avx512f")]
            type Lanes = $avx512;
            const NAME: &'static str = $name;
            const SCALAR_NAME: &'static str = concat!($name, "-scalar");
        }
    };
}
cpu_float!(f64, wide::f64x4, wide::f64x8, "cpu-f64");
cpu_float!(f32, wide::f32x8, wide::f32x16, "cpu-f32");

/// CPU backend in precision `T` (`f64` = `cpu-f64`, `f32` = `cpu-f32`).
#[derive(Debug)]
pub struct CpuBackend<T> {
    lanes: bool,
    _t: PhantomData<T>,
}

impl<T: CpuFloat> Default for CpuBackend<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: CpuFloat> CpuBackend<T> {
    /// Creates the backend, SIMD lanes on.
    pub fn new() -> Self {
        Self::with_lanes(true)
    }
    /// Creates the backend with SIMD lanes on (`true`) or the scalar path
    /// (`false`, one muscle at a time: named `cpu-f64-scalar`, `cpu-f32-scalar`).
    pub fn with_lanes(lanes: bool) -> Self {
        CpuBackend {
            lanes,
            _t: PhantomData,
        }
    }
    /// Muscles per SIMD value on this path (1 for the scalar path).
    pub fn lanes(&self) -> usize {
        if self.lanes {
            T::Lanes::LANES
        } else {
            1
        }
    }
}

/// A CPU backend as a trait object: `cpu-f64` (`double`) or `cpu-f32`,
/// SIMD lanes on or the scalar path. Made here, in the library, so that a
/// caller in another crate (the CLI, the Python binding) reaches the engine
/// through the library's compiled copy rather than instantiating
/// `CpuBackend<T>` (every model, every number type) once more itself.
pub fn boxed(double: bool, lanes: bool) -> Box<dyn Backend> {
    if double {
        Box::new(CpuBackend::<f64>::with_lanes(lanes))
    } else {
        Box::new(CpuBackend::<f32>::with_lanes(lanes))
    }
}

/// The x86-64 level the CPU lanes were compiled for: `x86-64-v4` (AVX-512:
/// `f64x8`/`f32x16` lanes), `x86-64-v3` (AVX2 and FMA: `f64x4`/`f32x8`, one
/// register each), `x86-64` (the baseline: the same lanes in two SSE2
/// halves), or the architecture's name elsewhere. `wide` takes each
/// operation's instructions when it is compiled, so this is fixed by the
/// build (`RUSTFLAGS`, `.cargo/config.toml`), not by the CPU it meets.
pub const SIMD_LEVEL: &str = if cfg!(target_feature = "avx512f") {
    "x86-64-v4"
} else if cfg!(all(target_feature = "avx2", target_feature = "fma")) {
    "x86-64-v3"
} else if cfg!(target_arch = "x86_64") {
    "x86-64"
} else {
    std::env::consts::ARCH
};

/// The CPU features this build was compiled to use that the running CPU
/// lacks (empty when it has them all). The CLI and the Python module check
/// it first, so that a build for a newer CPU stops with an error naming
/// the features instead of an illegal instruction. Best effort: the check
/// is compiled for the same level, so on a CPU without AVX (before 2011)
/// it may stop at an illegal instruction of its own.
pub fn missing_cpu_features() -> Vec<&'static str> {
    #[allow(unused_mut)]
    let mut missing = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        macro_rules! need {
            ($($f:tt),*) => {$(
                if cfg!(target_feature = $f) && !std::arch::is_x86_feature_detected!($f) {
                    missing.push($f);
                }
            )*};
        }
        need!(
            "sse3", "ssse3", "sse4.1", "sse4.2", "popcnt", "avx", "avx2", "fma", "bmi1", "bmi2",
            "f16c", "lzcnt", "movbe", "avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"
        );
    }
    missing
}

/// The error for [`missing_cpu_features`], or `None` when this CPU runs
/// this build.
pub fn cpu_check() -> Option<String> {
    let missing = missing_cpu_features();
    (!missing.is_empty()).then(|| {
        format!(
            "this build of hillbatch was compiled for {SIMD_LEVEL} and this CPU lacks {}: \
             build it for this CPU with RUSTFLAGS=\"-C target-cpu=native\" (before \
             `cargo install --path .` or `pip install ./python`), or install the wheel of \
             tools/build_wheel.sh, which loads the widest copy this CPU runs",
            missing.join(", ")
        )
    })
}

/// A short description of this CPU: its model, the threads the CPU
/// backends run on and the level their lanes were compiled for.
pub fn cpu_name() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    format!(
        "{model} ({} threads, lanes for {SIMD_LEVEL})",
        rayon::current_num_threads()
    )
}

impl<T: CpuFloat> Backend for CpuBackend<T> {
    fn name(&self) -> &'static str {
        if self.lanes {
            T::NAME
        } else {
            T::SCALAR_NAME
        }
    }
    fn device(&self) -> String {
        cpu_name()
    }
    fn run_plan(&mut self, plan: &Plan, progress: Progress) -> Result<Results> {
        let out = if self.lanes {
            crate::with_model!(plan.model, M => run_plan::<T::Lanes, M>(plan, progress))
        } else {
            crate::with_model!(plan.model, M => run_plan::<T, M>(plan, progress))
        };
        Ok(assemble_blocks(plan, &out, self.name(), self.device()))
    }
}

/// The summaries and trajectories (`[muscle][record][channel]`) of one
/// block of consecutive muscles.
type BlockOut<S> = (Vec<MuscleSummary<S>>, Vec<S>);

/// Runs every muscle, `BLOCK` muscles per rayon task, `T::LANES` at a time
/// (a tail shorter than the lanes padded inside [`run_block`]).
fn run_plan<T: Real, M: Model>(plan: &Plan, progress: Progress) -> Vec<BlockOut<T::Scalar>> {
    let pt = PlanT::<T::Scalar>::new(plan);
    let per = plan.n_records as usize * plan.channels.len();
    let done = AtomicUsize::new(0);
    let n = plan.n;
    crate::par::par_map(n.div_ceil(BLOCK), &|b| {
        let lo = b * BLOCK;
        let hi = (lo + BLOCK).min(n);
        let mut traj = vec![<T::Scalar as Real>::zero(); (hi - lo) * per];
        let mut sums = vec![MuscleSummary::<T::Scalar>::zeroed(); hi - lo];
        let mut idx = [0usize; MAX_LANES];
        let mut i = lo;
        while i < hi {
            let w = T::LANES.min(hi - i);
            for (l, slot) in idx.iter_mut().enumerate().take(w) {
                *slot = i + l;
            }
            let r = i - lo;
            run_block::<T, M>(
                plan,
                &pt,
                &idx[..w],
                &mut traj[r * per..(r + w) * per],
                &mut sums[r..r + w],
            );
            i += w;
        }
        let d = done.fetch_add(hi - lo, Ordering::Relaxed) + (hi - lo);
        progress(d, n);
        (sums, traj)
    })
}

/// Assembles results from the blocks of [`run_plan`].
fn assemble_blocks<S: RealScalar>(
    plan: &Plan,
    out: &[BlockOut<S>],
    backend: &str,
    device: String,
) -> Results {
    let per = plan.n_records as usize * plan.channels.len();
    let it = out.iter().flat_map(|(sums, traj)| {
        sums.iter()
            .enumerate()
            .map(move |(k, s)| (s, &traj[k * per..(k + 1) * per]))
    });
    assemble_iter(plan, it, backend, device)
}

fn assemble_iter<'a, T: RealScalar>(
    plan: &Plan,
    out: impl Iterator<Item = (&'a MuscleSummary<T>, &'a [T])>,
    backend: &str,
    device: String,
) -> Results {
    let n = plan.n;
    let info = plan.model.info();
    let ns = info.states.len();
    let mut summary = Summary::zeros(n, ns);
    let mut status = Vec::with_capacity(n);
    let nch = plan.channels.len();
    let nrec = plan.n_records as usize;
    let mut data = vec![vec![0.0f64; nrec * n]; nch];
    for (i, (s, traj)) in out.enumerate() {
        summary.peak_force[i] = s.peak_force.f();
        summary.time_of_peak[i] = s.time_of_peak.f();
        summary.final_force[i] = s.final_force.f();
        summary.impulse[i] = s.impulse.f();
        for (q, col) in summary.final_state.iter_mut().enumerate() {
            col[i] = s.final_state[q].f();
        }
        status.push(Status::from_code(s.status, s.step));
        summary.clamped_steps[i] = s.clamped_steps;
        for r in 0..nrec {
            for c in 0..nch {
                data[c][r * n + i] = traj[r * nch + c].f();
            }
        }
    }
    // muscles flagged as invalid input: not results, whatever ran in their place
    for (i, _) in plan.pop.invalid() {
        let i = *i;
        status[i] = Status::InvalidInput;
        for (_, col) in summary.scalars_mut() {
            col[i] = 0.0;
        }
        summary.clamped_steps[i] = 0;
        for col in summary.final_state.iter_mut() {
            col[i] = 0.0;
        }
        for ch in data.iter_mut() {
            for r in 0..nrec {
                ch[r * n + i] = 0.0;
            }
        }
    }
    let trajectories = (nch > 0).then(|| Trajectories {
        channels: plan
            .channels
            .iter()
            .map(|&c| info.channel(c).name.to_string())
            .collect(),
        times: plan.record_times(),
        data,
    });
    Results {
        model: crate::results::EngineId::Muscle(plan.model),
        n,
        steps: plan.steps,
        dt: plan.dt,
        backend: backend.to_string(),
        device,
        seconds: 0.0,
        state_names: info.states.iter().map(|s| s.name.to_string()).collect(),
        summary,
        status,
        trajectories,
        names: plan.pop.names().map(<[String]>::to_vec),
        chain: None,
    }
}

/// Assembles results from per-muscle summaries and trajectories (shared with
/// the GPU backend).
pub(crate) fn assemble_results<T: RealScalar>(
    plan: &Plan,
    out: Vec<(MuscleSummary<T>, Vec<T>)>,
    backend: &str,
    device: String,
) -> Results {
    assemble_iter(plan, out.iter().map(|(s, t)| (s, &t[..])), backend, device)
}
