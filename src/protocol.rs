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
    /// Semi-implicit (symplectic) Euler, as MuJoCo's default integrator: a
    /// mechanical load's velocity is updated first and its position with the
    /// new velocity; the muscle's own states step by explicit Euler. Without
    /// a load it is explicit Euler.
    SemiImplicitEuler,
}

impl Integrator {
    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
            Integrator::SemiImplicitEuler => "semi-implicit-euler",
        }
    }
    /// Numeric code shared with WGSL (`INTEGRATOR` override constant).
    pub fn code(self) -> u32 {
        match self {
            Integrator::Euler => 0,
            Integrator::Rk4 => 1,
            Integrator::SemiImplicitEuler => 2,
        }
    }
}

/// A mechanical load on the muscle's free end: a point mass `mass` on a line
/// whose position is the muscle length `L` \[m\], pushed by an external force
/// (positive values stretch the muscle) and pulled back by the muscle's own
/// force. With a load the length path of the protocol is not used: `L` and
/// `dL/dt` are integrated states.
///
/// `m dv/dt = F_ext(t) + m g − k (L − rest) − c v − F_muscle`, `dL/dt = v`,
/// with `F_ext = force` before `t_step` and `force_after` from `t_step` on
/// (a quick release or a force step; isotonic when both are equal).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// Point mass \[kg\], > 0.
    pub mass: f64,
    /// Initial length (mass position) \[m\], > 0.
    pub x0: f64,
    /// Initial velocity [m/s], lengthening > 0.
    #[serde(default)]
    pub v0: f64,
    /// External force before `t_step` \[N\], positive stretching the muscle.
    #[serde(default)]
    pub force: f64,
    /// External force from `t_step` on \[N\] (default: `force`).
    #[serde(default)]
    pub force_after: Option<f64>,
    /// Time of the force step \[s\].
    #[serde(default)]
    pub t_step: f64,
    /// Gravity along the line [m/s²], positive stretching the muscle.
    #[serde(default)]
    pub gravity: f64,
    /// Stiffness of a linear spring on the mass [N/m].
    #[serde(default)]
    pub stiffness: f64,
    /// Rest position of that spring \[m\].
    #[serde(default)]
    pub rest: f64,
    /// Linear damping on the mass [N s/m].
    #[serde(default)]
    pub damping: f64,
}

impl Load {
    /// Checks every number; `muscle` names the muscle for per-muscle loads.
    pub fn validate(&self, muscle: Option<usize>) -> Result<()> {
        let err = |field: &str, reason: String| match muscle {
            Some(m) => Error::field(m, format!("protocol.load.{field}"), reason),
            None => Error::setting(format!("protocol.load.{field}"), reason),
        };
        let fields = [
            ("mass", self.mass),
            ("x0", self.x0),
            ("v0", self.v0),
            ("force", self.force),
            ("force_after", self.force_after.unwrap_or(self.force)),
            ("t_step", self.t_step),
            ("gravity", self.gravity),
            ("stiffness", self.stiffness),
            ("rest", self.rest),
            ("damping", self.damping),
        ];
        for (f, v) in fields {
            if !v.is_finite() {
                return Err(err(f, format!("must be finite, got {v}")));
            }
        }
        if self.mass <= 0.0 {
            return Err(err("mass", format!("must be > 0 kg, got {}", self.mass)));
        }
        if self.x0 <= 0.0 {
            return Err(err(
                "x0",
                format!("a muscle length must be > 0 m, got {}", self.x0),
            ));
        }
        Ok(())
    }
}

/// One load shared by every muscle, or one per muscle.
pub type LoadSet = crate::paths::Each<Load>;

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
    /// Simulated time \[s\].
    pub duration: f64,
    /// Time step \[s\] (the output step).
    pub dt: f64,
    /// Integrator substeps per step (`None` = the model's default).
    pub substeps: Option<u32>,
    /// The integrator.
    pub integrator: Integrator,
    /// Muscle length path `L(t)` \[m\].
    pub length: PathSet,
    /// Drive path: excitation or activation in [0, 1], or a target length
    /// \[m\], by model ([`crate::model::ModelInfo::drive`]).
    pub drive: PathSet,
    /// Trajectory recording.
    pub record: Record,
    /// A mechanical load instead of the length path (`None`: the length is prescribed).
    pub load: Option<LoadSet>,
}

impl Protocol {
    /// A protocol of `duration` seconds at step `dt` with RK4, the given
    /// length \[m\] and drive paths shared by all muscles, summaries only.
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
            load: None,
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
        let max = u32::MAX / 8;
        if r > max as f64 {
            // a tiny dt: name it and the step count (not the memory)
            return Err(Error::setting(
                "protocol.dt",
                format!(
                    "{} s in steps of {} s is {r:.3e} steps; a run takes at most {max} steps \
                     (raise dt or shorten the duration)",
                    self.duration, self.dt
                ),
            ));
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
            // the step count is what is too large: name dt (or the substeps, if given)
            let (field, fix) = match self.substeps {
                Some(_) => (
                    "protocol.substeps",
                    "lower protocol.substeps, raise protocol.dt or shorten the duration",
                ),
                None => ("protocol.dt", "raise protocol.dt or shorten the duration"),
            };
            return Err(Error::setting(
                field,
                format!(
                    "{} s in steps of {} s is {steps} steps x {sub} substeps{} = {} integrator substeps; \
                     a run takes fewer than 2^24 = 16777216 (its f32 clock is exact below that): {fix}",
                    self.duration,
                    self.dt,
                    if self.substeps.is_none() { " (the model's default)" } else { "" },
                    steps as u64 * sub as u64
                ),
            ));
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
                Error::per_muscle_count(name, v.len(), n, "per-muscle paths")?;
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
                if name == "protocol.drive" && info.drive == DriveKind::TargetLength {
                    if lo <= 0.0 {
                        return Err(bad(format!(
                            "is a target length here and must stay > 0 m, but this path reaches {lo} m"
                        )));
                    }
                } else if name == "protocol.drive" && (lo < 0.0 || hi > 1.0) {
                    return Err(bad(format!(
                        "{} must lie in [0, 1], but this path spans [{lo}, {hi}]",
                        info.drive.name()
                    )));
                }
            }
        }
        if info.drive == DriveKind::TargetLength && self.load.is_none() {
            return Err(Error::setting(
                "protocol.load",
                format!(
                    "missing: model `{}` tracks a target length (the drive path, in m) and needs a mechanical load (a mass) whose position is the muscle length",
                    info.id
                ),
            ));
        }
        if let Some(load) = &self.load {
            if info.states.len() + 2 > crate::model::MAX_STATE {
                return Err(Error::setting(
                    "protocol.load",
                    format!(
                        "model `{}` has {} states: no room for a load's 2 more",
                        info.id,
                        info.states.len()
                    ),
                ));
            }
            match load {
                LoadSet::Shared(l) => l.validate(None)?,
                LoadSet::PerMuscle(v) => {
                    Error::per_muscle_count("protocol.load", v.len(), n, "per-muscle loads")?;
                    for (i, l) in v.iter().enumerate() {
                        l.validate(Some(i))?;
                    }
                }
            }
        }
        Ok(())
    }
}
