//! A protocol: how long, at what step, with which integrator, driven by which
//! inputs, recording what.

use crate::error::{Error, Result};
use crate::model::DriveKind;
use crate::paths::{Path, PathSet};
use crate::population::Population;

/// Fixed-step integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Explicit (forward) Euler, first order.
    Euler,
    /// Classical fourth-order Runge–Kutta.
    #[default]
    Rk4,
}

impl Integrator {
    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
        }
    }
    /// Numeric code shared with WGSL (`INTEGRATOR` override constant).
    pub fn code(self) -> u32 {
        match self {
            Integrator::Euler => 0,
            Integrator::Rk4 => 1,
        }
    }
}

/// What to record besides the per-muscle summaries.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Record {
    /// Channel names (see `hillbatch models ID`); empty = summaries only.
    pub channels: Vec<String>,
    /// Record every `every`-th time step (≥ 1), starting at t = 0.
    pub every: u32,
}

/// Duration, step, integrator, inputs and recording of a run.
///
/// Time runs from 0 to `duration` in `steps = duration/dt` steps of `dt`
/// seconds, each split into `substeps` integrator substeps. Summaries are
/// taken at every step; trajectories every `record.every` steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Protocol {
    /// Simulated time [s].
    pub duration: f64,
    /// Time step [s] (the output step).
    pub dt: f64,
    /// Integrator substeps per step (`None` = the model's default).
    pub substeps: Option<u32>,
    /// The integrator.
    pub integrator: Integrator,
    /// Muscle length path `L(t)` [m].
    pub length: PathSet,
    /// Drive path: excitation or activation in [0, 1], by model.
    pub drive: PathSet,
    /// Trajectory recording.
    pub record: Record,
}

impl Protocol {
    /// A protocol of `duration` seconds at step `dt` with RK4, the given
    /// length [m] and drive paths shared by all muscles, summaries only.
    ///
    /// ```
    /// use hillbatch::{Path, Protocol};
    /// let p = Protocol::new(1.0, 1e-3, Path::Constant { value: 0.1 },
    ///     Path::Pulse { low: 0.0, high: 1.0, t_on: 0.1, t_off: 0.3 });
    /// assert_eq!(p.steps().unwrap(), 1000);
    /// ```
    pub fn new(duration: f64, dt: f64, length: Path, drive: Path) -> Self {
        Protocol {
            duration,
            dt,
            substeps: None,
            integrator: Integrator::Rk4,
            length: PathSet::Shared(length),
            drive: PathSet::Shared(drive),
            record: Record {
                channels: vec![],
                every: 1,
            },
        }
    }

    /// Number of time steps, `duration/dt` (must be a whole number to 1e-6).
    pub fn steps(&self) -> Result<u32> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::setting(
                "protocol.dt",
                format!("must be a finite time step > 0 s, got {}", self.dt),
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(Error::setting(
                "protocol.duration",
                format!("must be finite and > 0 s, got {}", self.duration),
            ));
        }
        let s = self.duration / self.dt;
        let r = s.round();
        if (s - r).abs() > 1e-6 * r.max(1.0) {
            return Err(Error::setting(
                "protocol.duration",
                format!(
                    "{} s is not a whole number of steps of {} s",
                    self.duration, self.dt
                ),
            ));
        }
        if r > u32::MAX as f64 / 8.0 {
            return Err(Error::TooLarge(format!("{r} steps")));
        }
        Ok(r as u32)
    }

    /// Substeps to use for `pop`'s model.
    pub fn substeps_for(&self, pop: &Population) -> u32 {
        self.substeps
            .unwrap_or(pop.model().info().default_substeps)
            .max(1)
    }

    /// Checks the protocol against a population: step, paths (finite,
    /// lengths > 0, drive in [0, 1]), per-muscle path counts, channels.
    pub fn validate(&self, pop: &Population) -> Result<()> {
        let steps = self.steps()?;
        let sub = self.substeps.unwrap_or(pop.model().info().default_substeps);
        if sub == 0 || sub > 100_000 {
            return Err(Error::setting(
                "protocol.substeps",
                format!("must lie in [1, 100000], got {sub}"),
            ));
        }
        if (steps as u64) * (sub as u64) >= (1u64 << 24) {
            return Err(Error::TooLarge(format!(
                "{steps} steps x {sub} substeps: the integrator clock must stay below 2^24 substeps (f32-exact)"
            )));
        }
        if self.record.every == 0 {
            return Err(Error::setting("protocol.record.every", "must be >= 1"));
        }
        if self.record.channels.len() > crate::model::MAX_CHANNELS {
            return Err(Error::setting(
                "protocol.record.channels",
                format!(
                    "at most {} channels can be recorded in one run, {} were given",
                    crate::model::MAX_CHANNELS,
                    self.record.channels.len()
                ),
            ));
        }
        let info = pop.model().info();
        for c in &self.record.channels {
            info.channel_index(c)?;
        }
        let n = pop.len();
        for (name, set) in [
            ("protocol.length", &self.length),
            ("protocol.drive", &self.drive),
        ] {
            if let PathSet::PerMuscle(v) = set {
                if v.len() != n {
                    return Err(Error::setting(
                        name,
                        format!(
                            "has {} per-muscle paths but the population has {n} muscles",
                            v.len()
                        ),
                    ));
                }
            }
            for k in 0..set.len() {
                let muscle = matches!(set, PathSet::PerMuscle(_)).then_some(k);
                let path = set.get(k);
                path.validate(name, muscle)?;
                let (lo, hi) = path.value_range();
                let bad = |reason: String| match muscle {
                    Some(m) => Error::field(m, name, reason),
                    None => Error::setting(name, reason),
                };
                if name == "protocol.length" && lo <= 0.0 {
                    return Err(bad(format!(
                        "a muscle length must stay > 0 m, but this path reaches {lo} m"
                    )));
                }
                if name == "protocol.drive" && (lo < 0.0 || hi > 1.0) {
                    return Err(bad(format!(
                        "{} must lie in [0, 1], but this path spans [{lo}, {hi}]",
                        info.drive.name()
                    )));
                }
            }
        }
        let _ = DriveKind::Excitation;
        Ok(())
    }
}
