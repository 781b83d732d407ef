//! Input paths over time: muscle length `L(t)` and the drive (excitation,
//! activation or active force) `u(t)`.
//!
//! A path is described in seconds by [`Path`]. Before a run every path is
//! *packed* onto the integrator's clock: time is counted in substeps
//! (`s = t / h`, `h = dt / substeps`), so that the RK4 stage times `k`,
//! `k + 1/2`, `k + 1` are exact in `f32` and `f64` alike, and a step edge that
//! falls on a substep boundary switches at the same stage on every backend.
//! Edge times within one part in 10⁶ of a half-substep are snapped onto it.
//!
//! The packed form ([`PackedPath`]) is what [`eval_path`] and its WGSL twin
//! `eval_path` in `shaders/paths.wgsl` read.

use crate::curves::{Interpolation, Tables};
use crate::error::{Error, Result};
use crate::real::{Mask, Real, RealScalar, MAX_LANES};

/// Number of words in one packed path: the kind plus [`PATH_PARAMS`] values.
pub const PATH_WORDS: usize = 8;
/// Number of numeric values in one packed path.
pub const PATH_PARAMS: usize = PATH_WORDS - 1;

/// Packed path kind: constant.
pub const PATH_CONSTANT: u32 = 0;
/// Packed path kind: step.
pub const PATH_STEP: u32 = 1;
/// Packed path kind: single pulse.
pub const PATH_PULSE: u32 = 2;
/// Packed path kind: pulse train.
pub const PATH_PULSE_TRAIN: u32 = 3;
/// Packed path kind: ramp.
pub const PATH_RAMP: u32 = 4;
/// Packed path kind: sinusoid.
pub const PATH_SINE: u32 = 5;
/// Packed path kind: sampled table.
pub const PATH_TABLE: u32 = 6;
/// Kind hint meaning "any kind": the paths of a run differ in kind (the GPU
/// pipeline is specialised on the kind when all paths share one).
pub const PATH_ANY: u32 = 255;

/// The kind shared by every path of a set, or [`PATH_ANY`].
pub fn common_kind(paths: &[PackedPath<f64>]) -> u32 {
    match paths.first() {
        Some(first) if paths.iter().all(|p| p.kind == first.kind) => first.kind,
        _ => PATH_ANY,
    }
}

/// A scalar input as a function of time `t` \[s\]. Values are in the unit of
/// the input it drives (m for a length path, dimensionless for excitation or
/// activation). The time derivative is exact for every kind (zero across a
/// step edge: a length step carries no velocity impulse).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Path {
    /// `value` at all times.
    Constant {
        /// The value.
        value: f64,
    },
    /// `before` for `t < t0`, `after` from `t0` on.
    Step {
        /// Value before the step.
        before: f64,
        /// Value from `t0` on.
        after: f64,
        /// Step time \[s\].
        t0: f64,
    },
    /// `high` for `t_on <= t < t_off`, `low` otherwise.
    Pulse {
        /// Value outside the pulse.
        #[serde(default)]
        low: f64,
        /// Value inside the pulse.
        high: f64,
        /// Pulse start \[s\].
        t_on: f64,
        /// Pulse end \[s\].
        t_off: f64,
    },
    /// `count` pulses (0 = endless) of `width` seconds every `period` seconds
    /// from `start`: `high` inside a pulse, `low` otherwise.
    PulseTrain {
        /// Value between pulses.
        #[serde(default)]
        low: f64,
        /// Value inside a pulse.
        high: f64,
        /// Start of the first pulse \[s\].
        start: f64,
        /// Pulse period \[s\].
        period: f64,
        /// Pulse width \[s\].
        width: f64,
        /// Number of pulses (0 = no end).
        #[serde(default)]
        count: u32,
    },
    /// `start_value` until `t0`, then changing at `rate` [unit/s] until `t1`,
    /// then held (an isokinetic stretch or shortening for a length path).
    Ramp {
        /// Value until `t0`.
        start_value: f64,
        /// Rate of change [unit/s] between `t0` and `t1`.
        rate: f64,
        /// Ramp start \[s\].
        t0: f64,
        /// Ramp end \[s\].
        t1: f64,
    },
    /// `offset + amplitude · sin(2π frequency t + phase)`.
    Sine {
        /// Mean value.
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Frequency \[Hz\].
        frequency: f64,
        /// Phase \[rad\].
        #[serde(default)]
        phase: f64,
    },
    /// Interpolation in sampled `(t, value)` points, held beyond the ends
    /// (value held, rate zero). `t` must be strictly increasing. Linear by
    /// default; `interpolation = "cubic"` (not-a-knot spline) or `"pchip"`
    /// (monotone Hermite) make the rate continuous ([`Interpolation`]).
    Table {
        /// Sample times \[s\], strictly increasing.
        t: Vec<f64>,
        /// Sample values.
        values: Vec<f64>,
        /// How the samples are joined (default `linear`).
        #[serde(default, skip_serializing_if = "is_linear")]
        interpolation: Interpolation,
    },
}

fn is_linear(i: &Interpolation) -> bool {
    *i == Interpolation::Linear
}

/// One value shared by every muscle, or one per muscle: a [`PathSet`], a
/// [`LoadSet`](crate::protocol::LoadSet).
#[derive(Debug, Clone, PartialEq)]
pub enum Each<T> {
    /// Every muscle has the same one.
    Shared(T),
    /// Muscle `i` has the `i`-th (the length must equal the population size).
    PerMuscle(Vec<T>),
}

impl<T> Each<T> {
    /// The value of muscle `i`.
    pub fn get(&self, i: usize) -> &T {
        match self {
            Each::Shared(x) => x,
            Each::PerMuscle(v) => &v[i],
        }
    }
    /// Number of distinct values.
    pub fn len(&self) -> usize {
        match self {
            Each::Shared(_) => 1,
            Each::PerMuscle(v) => v.len(),
        }
    }
    /// True when no value is stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One path shared by every muscle, or one path per muscle.
pub type PathSet = Each<Path>;

/// What a number of a [`Path`] measures, which decides how [`Path::pack`]
/// carries it onto the clock and whether [`Path::scaled`] scales it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Unit {
    /// A value of the driven input (packed as is; scaled).
    Value,
    /// A rate of change [unit/s] (packed per substep, `× h`; scaled).
    Rate,
    /// A time \[s\] (packed in substeps, [`to_clock`]; not scaled).
    Time,
    /// A frequency \[Hz\] (packed as the angle per substep `2π f h`; not scaled).
    Frequency,
    /// An angle \[rad\] (packed as is; not scaled).
    Angle,
}

impl Path {
    /// The packed kind (`PATH_*`) of the path.
    pub fn kind(&self) -> u32 {
        match self {
            Path::Constant { .. } => PATH_CONSTANT,
            Path::Step { .. } => PATH_STEP,
            Path::Pulse { .. } => PATH_PULSE,
            Path::PulseTrain { .. } => PATH_PULSE_TRAIN,
            Path::Ramp { .. } => PATH_RAMP,
            Path::Sine { .. } => PATH_SINE,
            Path::Table { .. } => PATH_TABLE,
        }
    }

    /// The path's real-valued fields (a table's points and a pulse train's
    /// count aside) with their spec names and units, in packing order: field
    /// `k` is word `p[k]` of the packed path.
    #[rustfmt::skip] // a table: one kind a row
    fn fields_mut(&mut self) -> Vec<(&'static str, &mut f64, Unit)> {
        use Unit::*;
        match self {
            Path::Constant { value } => vec![("value", value, Value)],
            Path::Step { before, after, t0 } => vec![("before", before, Value), ("after", after, Value), ("t0", t0, Time)],
            Path::Pulse { low, high, t_on, t_off } => vec![("low", low, Value), ("high", high, Value), ("t_on", t_on, Time), ("t_off", t_off, Time)],
            Path::PulseTrain { low, high, start, period, width, count: _ } => vec![("low", low, Value), ("high", high, Value), ("start", start, Time), ("period", period, Time), ("width", width, Time)],
            Path::Ramp { start_value, rate, t0, t1 } => vec![("start_value", start_value, Value), ("rate", rate, Rate), ("t0", t0, Time), ("t1", t1, Time)],
            Path::Sine { offset, amplitude, frequency, phase } => vec![("offset", offset, Value), ("amplitude", amplitude, Value), ("frequency", frequency, Frequency), ("phase", phase, Angle)],
            Path::Table { .. } => vec![],
        }
    }

    /// The values of [`Path::fields_mut`] (none for a table).
    fn fields(&self) -> Vec<(&'static str, f64, Unit)> {
        if let Path::Table { .. } = self {
            return vec![];
        }
        let mut p = self.clone();
        p.fields_mut()
            .into_iter()
            .map(|(name, v, unit)| (name, *v, unit))
            .collect()
    }

    /// The path with every value-like field (values and rates, a table's
    /// values; not its times, frequency or phase) multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Path {
        let mut p = self.clone();
        if let Path::Table { values, .. } = &mut p {
            values.iter_mut().for_each(|v| *v *= k);
        }
        for (_, v, unit) in p.fields_mut() {
            if matches!(unit, Unit::Value | Unit::Rate) {
                *v *= k;
            }
        }
        p
    }

    /// Checks every number of the path; `name` is used in the error.
    pub fn validate(&self, name: &str, muscle: Option<usize>) -> Result<()> {
        let err = |field: &str, reason: &str| match muscle {
            Some(m) => Error::field(m, format!("{name}.{field}"), reason),
            None => Error::setting(format!("{name}.{field}"), reason),
        };
        for (field, v, _) in self.fields() {
            if !v.is_finite() {
                return Err(err(field, &format!("must be finite, got {v}")));
            }
        }
        match self {
            Path::Pulse { t_on, t_off, .. } if t_off < t_on => {
                Err(err("t_off", "must not be before t_on"))
            }
            Path::PulseTrain { period, .. } if *period <= 0.0 => {
                Err(err("period", "must be > 0 s"))
            }
            Path::PulseTrain { period, width, .. } if *width < 0.0 || width > period => {
                Err(err("width", "must lie in [0, period]"))
            }
            Path::Ramp { t0, t1, .. } if t1 < t0 => Err(err("t1", "must not be before t0")),
            Path::Table { t, values, .. } => {
                crate::curves::validate_points(&format!("{name} (table)"), t, values).map_err(|e| {
                    match (muscle, e) {
                        (Some(m), Error::InvalidCurve { reason, .. }) => {
                            Error::field(m, format!("{name}.table"), reason)
                        }
                        (_, e) => e,
                    }
                })
            }
            _ => Ok(()),
        }
    }

    /// Value and time derivative at `t` \[s\], evaluated directly in `f64`
    /// (not through the clock); used for initial conditions and plots.
    pub fn value_at(&self, t: f64) -> (f64, f64) {
        match self {
            Path::Constant { value } => (*value, 0.0),
            Path::Step { before, after, t0 } => (if t < *t0 { *before } else { *after }, 0.0),
            Path::Pulse {
                low,
                high,
                t_on,
                t_off,
            } => (
                if t >= *t_on && t < *t_off {
                    *high
                } else {
                    *low
                },
                0.0,
            ),
            Path::PulseTrain {
                low,
                high,
                start,
                period,
                width,
                count,
            } => {
                let r = t - start;
                let k = (r / period).floor();
                let inside =
                    r >= 0.0 && (*count == 0 || k < *count as f64) && (r - k * period) < *width;
                (if inside { *high } else { *low }, 0.0)
            }
            Path::Ramp {
                start_value,
                rate,
                t0,
                t1,
            } => {
                let tc = t.clamp(*t0, *t1);
                (
                    start_value + rate * (tc - t0),
                    if t >= *t0 && t < *t1 { *rate } else { 0.0 },
                )
            }
            Path::Sine {
                offset,
                amplitude,
                frequency,
                phase,
            } => {
                let w = 2.0 * std::f64::consts::PI * frequency;
                (
                    offset + amplitude * (w * t + phase).sin(),
                    amplitude * w * (w * t + phase).cos(),
                )
            }
            Path::Table {
                t: ts,
                values,
                interpolation,
            } => {
                let mut tb = Tables::default();
                let off = push_table(&mut tb, ts, values, *interpolation);
                eval_path_table(&tb.data, off, ts.len(), interpolation.is_hermite(), t, t)
            }
        }
    }

    /// Smallest and largest value the path takes (for range checks).
    pub fn value_range(&self) -> (f64, f64) {
        let span = |a: f64, b: f64| (a.min(b), a.max(b));
        match self {
            Path::Constant { value } => (*value, *value),
            Path::Step { before, after, .. } => span(*before, *after),
            Path::Pulse { low, high, .. } | Path::PulseTrain { low, high, .. } => span(*low, *high),
            // from the start value to the end value, held after t1
            Path::Ramp {
                start_value,
                rate,
                t0,
                t1,
            } => span(*start_value, start_value + rate * (t1 - t0)),
            Path::Sine {
                offset, amplitude, ..
            } => (offset - amplitude.abs(), offset + amplitude.abs()),
            Path::Table { values, .. } => values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                }),
        }
    }

    /// Packs the path onto the clock of substep `h` \[s\]; tables are appended to
    /// `tables` (x in clock units).
    pub fn pack(&self, h: f64, tables: &mut Tables) -> PackedPath<f64> {
        let mut p = [0.0f64; PATH_PARAMS];
        for (k, (_, v, unit)) in self.fields().into_iter().enumerate() {
            p[k] = match unit {
                Unit::Value | Unit::Angle => v,
                Unit::Rate => v * h,
                Unit::Time => to_clock(v, h),
                Unit::Frequency => 2.0 * std::f64::consts::PI * v * h,
            };
        }
        match self {
            Path::PulseTrain { count, .. } => p[5] = *count as f64,
            Path::Table {
                t,
                values,
                interpolation,
            } => {
                let xs: Vec<f64> = t.iter().map(|&x| to_clock(x, h)).collect();
                p[0] = push_table(tables, &xs, values, *interpolation) as f64;
                p[1] = t.len() as f64;
                p[2] = interpolation.is_hermite() as u8 as f64;
            }
            _ => {}
        }
        PackedPath {
            kind: self.kind(),
            p,
        }
    }
}

/// Appends a table path's points to `tables` (with the slopes of a Hermite
/// interpolation, computed in the units of `x`) and returns its offset.
fn push_table(tables: &mut Tables, x: &[f64], y: &[f64], interpolation: Interpolation) -> usize {
    if interpolation.is_hermite() {
        tables.push_hermite(x, y, &interpolation.slopes(x, y))
    } else {
        tables.push(x, y)
    }
}

/// Converts a time \[s\] to clock units `t / h`, snapping onto the nearest
/// half-substep when within one part in 10⁶.
pub fn to_clock(t: f64, h: f64) -> f64 {
    let s = t / h;
    let half = (2.0 * s).round() / 2.0;
    if (s - half).abs() <= 1e-6 * half.abs().max(1.0) {
        half
    } else {
        s
    }
}

/// A path on the integrator clock: its kind and up to seven numbers (time
/// parameters in substeps, rates per substep).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackedPath<T> {
    /// One of the `PATH_*` kinds.
    pub kind: u32,
    /// Kind-specific numbers (see [`Path::pack`]).
    pub p: [T; PATH_PARAMS],
}

impl PackedPath<f64> {
    /// Narrows (or keeps) the numbers to `T`. Table offsets and lengths stay exact.
    pub fn cast<T: Real>(&self) -> PackedPath<T> {
        PackedPath {
            kind: self.kind,
            p: self.p.map(T::c),
        }
    }
}

/// Value and time derivative [unit/s] of a packed path at clock `s`
/// (substeps since t = 0); `inv_h` = 1/h [1/s]. A table is read in the
/// segment that holds `mid` (the midpoint of the substep whose stage this
/// is) when `s` lies in it, ends included, so that a sample on a substep
/// boundary belongs to the substep after it and every stage of a substep
/// reads one smooth piece ([`eval_path_table`]); `mid = s` reads the
/// segment of `s` itself. The numbers may be lanes of muscles that share
/// the kind; a table's offset, length and interpolation are read lane by
/// lane. Twin of `eval_path` in `shaders/paths.wgsl`.
#[inline(always)]
pub fn eval_path<T: Real>(
    pp: &PackedPath<T>,
    tables: &[T::Scalar],
    s: T,
    mid: T,
    inv_h: T,
) -> (T, T) {
    let p = &pp.p;
    let zero = T::zero();
    match pp.kind {
        // constant
        PATH_CONSTANT => (p[0], zero),
        // step at p2
        PATH_STEP => (T::select(p[0], p[1], s.cmp_ge(p[2])), zero),
        // single pulse on [p2, p3)
        PATH_PULSE => (T::select(p[0], p[1], s.cmp_ge(p[2]) & s.cmp_lt(p[3])), zero),
        // pulse train: start p2, period p3, width p4, count p5
        PATH_PULSE_TRAIN => {
            let r = s - p[2];
            let k = (r / p[3]).floor();
            let mut rem = r - k * p[3];
            let mut kk = k;
            // exact remainder whatever the division rounded to
            let over = rem.cmp_ge(p[3]);
            rem = T::select(rem, rem - p[3], over);
            kk = T::select(kk, kk + T::one(), over);
            let under = rem.cmp_lt(zero);
            rem = T::select(rem, rem + p[3], under);
            kk = T::select(kk, kk - T::one(), under);
            let counted = p[5].cmp_le(zero) | kk.cmp_lt(p[5]);
            (
                T::select(p[0], p[1], r.cmp_ge(zero) & counted & rem.cmp_lt(p[4])),
                zero,
            )
        }
        // ramp from p2 to p3 at p1 per substep
        PATH_RAMP => {
            let sc = s.clampr(p[2], p[3]);
            let v = p[0] + p[1] * (sc - p[2]);
            (
                v,
                T::select(zero, p[1] * inv_h, s.cmp_ge(p[2]) & s.cmp_lt(p[3])),
            )
        }
        // sinusoid with angular rate p2 per substep
        PATH_SINE => {
            let arg = p[2] * s + p[3];
            (p[0] + p[1] * arg.sin(), p[1] * p[2] * inv_h * arg.cos())
        }
        // sampled table at offset p0, length p1, hermite if p2 (x in substeps)
        _ => {
            let mut slope = [<T::Scalar as Real>::zero(); MAX_LANES];
            let y = T::from_fn(|i| {
                let off = table_index(p[0].extract(i));
                let len = table_index(p[1].extract(i));
                let hermite = p[2].extract(i) > <T::Scalar as Real>::c(0.5);
                let (y, dy) =
                    eval_path_table(tables, off, len, hermite, s.extract(i), mid.extract(i));
                slope[i] = dy;
                y
            });
            (y, T::from_fn(|i| slope[i]) * inv_h)
        }
    }
}

/// The segment of a table path that holds `x`: 0 before the first point
/// (held), `len` at or after the last (held), else `j` in `1..len` for
/// `xs[j − 1] <= x < xs[j]` (by bisection).
#[inline(always)]
pub fn table_segment<S: RealScalar>(xs: &[S], x: S) -> usize {
    let len = xs.len();
    if len == 1 || x < xs[0] {
        return 0;
    }
    if x >= xs[len - 1] {
        return len;
    }
    crate::curves::curve_lookup_bisect(xs, x)
}

/// Value and slope dy/dx at `x` of the table path at offset `off` with `len`
/// points (x, then y, then for a Hermite table the slope at each point).
///
/// The piece is the segment that holds `mid`, if `x` lies in it (its ends
/// included), else the segment of `x`. The integrator passes the midpoint of
/// the current substep as `mid`: a substep that starts or ends on a sample
/// then reads one polynomial piece at all its stages, and RK4 keeps its
/// order on linear tables (a stage at the end of a substep would otherwise
/// read the slope of the next segment). Held beyond the ends. A Hermite
/// segment is `y0 + (x − x0)(m0 + t(c2 + t c3))`, `t = (x − x0)/dx`, with
/// `c2 = 3δ − 2m0 − m1`, `c3 = m0 + m1 − 2δ` and `δ` the secant slope.
/// Twin of `eval_path_table` in `shaders/paths.wgsl`.
#[inline(always)]
pub fn eval_path_table<S: RealScalar>(
    tables: &[S],
    off: usize,
    len: usize,
    hermite: bool,
    x: S,
    mid: S,
) -> (S, S) {
    let zero = S::zero();
    // empty tables are rejected before a run; be safe anyway
    if len == 0 {
        return (zero, zero);
    }
    let xs = &tables[off..off + len];
    let ys = &tables[off + len..off + 2 * len];
    // the midpoint's segment when x lies in it, else x's own
    let jm = table_segment(xs, mid);
    let inside = if jm == 0 {
        x <= xs[0]
    } else if jm == len {
        x >= xs[len - 1]
    } else {
        xs[jm - 1] <= x && x <= xs[jm]
    };
    let j = if inside { jm } else { table_segment(xs, x) };
    // held beyond the ends
    if j == 0 {
        return (ys[0], zero);
    }
    if j == len {
        return (ys[len - 1], zero);
    }
    let (x0, y0, y1) = (xs[j - 1], ys[j - 1], ys[j]);
    // the segment width is > 0 by validation
    let dx = xs[j] - x0;
    let del = (y1 - y0) / dx;
    let u = x - x0;
    if !hermite {
        // linear
        return (y0 + del * u, del);
    }
    // cubic hermite with the stored slopes
    let ms = &tables[off + 2 * len..off + 3 * len];
    let (m0, m1) = (ms[j - 1], ms[j]);
    let t = u / dx;
    let c2 = S::c(3.0) * del - S::c(2.0) * m0 - m1;
    let c3 = m0 + m1 - S::c(2.0) * del;
    (
        y0 + u * (m0 + t * (c2 + t * c3)),
        m0 + t * (S::c(2.0) * c2 + S::c(3.0) * c3 * t),
    )
}

/// A table offset or length carried as a number (exact below 2^24 in
/// `f32`); not finite or negative reads as 0.
#[inline(always)]
fn table_index<S: RealScalar>(v: S) -> usize {
    let v = v.f();
    if v.is_finite() && v > 0.0 {
        v as usize
    } else {
        0
    }
}

/// The paths of the muscles in the lanes of a `T`, packed once per block:
/// each number lane by lane, the kind shared when every lane has it, else
/// [`PATH_ANY`] and every lane evaluated on its own (see [`path_lanes_eval`]).
#[derive(Debug, Clone, Copy)]
pub struct PathLanes<T: Real> {
    /// The lanes' numbers, with the common kind or [`PATH_ANY`].
    pub pp: PackedPath<T>,
    /// Each lane's kind.
    pub kinds: [u32; MAX_LANES],
    /// The lanes whose path is held over a substep (step, pulse, pulse
    /// train: `crate::integrate::held_kind`).
    pub held: T::Mask,
}

impl<T: Real> PathLanes<T> {
    /// Packs the paths of the lanes (`paths.len() == T::LANES`), narrowing
    /// each number to `T`'s precision; `held` says which kinds are held over
    /// a substep (the integrator's rule, `crate::integrate::held_kind`).
    pub fn pack(paths: &[&PackedPath<f64>], held: fn(u32) -> bool) -> Self {
        debug_assert_eq!(paths.len(), T::LANES);
        let mut kinds = [PATH_CONSTANT; MAX_LANES];
        for (k, pp) in kinds.iter_mut().zip(paths) {
            *k = pp.kind;
        }
        let kind = common_kind_of(paths);
        let p = std::array::from_fn(|q| T::from_fn(|i| <T::Scalar as Real>::c(paths[i].p[q])));
        PathLanes {
            pp: PackedPath { kind, p },
            kinds,
            held: <T::Mask as Mask>::from_fn(|i| held(kinds[i])),
        }
    }
}

fn common_kind_of(paths: &[&PackedPath<f64>]) -> u32 {
    match paths.first() {
        Some(first) if paths.iter().all(|p| p.kind == first.kind) => first.kind,
        _ => PATH_ANY,
    }
}

/// [`eval_path`] of lane paths: one vector evaluation when the lanes share
/// the kind, else lane by lane (a block where muscles of different path
/// kinds meet).
#[inline(always)]
pub fn path_lanes_eval<T: Real>(
    lp: &PathLanes<T>,
    tables: &[T::Scalar],
    s: T,
    mid: T,
    inv_h: T,
) -> (T, T) {
    if lp.pp.kind != PATH_ANY {
        return eval_path(&lp.pp, tables, s, mid, inv_h);
    }
    let mut rate = [<T::Scalar as Real>::zero(); MAX_LANES];
    let v = T::from_fn(|i| {
        let pp = PackedPath {
            kind: lp.kinds[i],
            p: lp.pp.p.map(|x| x.extract(i)),
        };
        let (v, r) = eval_path(&pp, tables, s.extract(i), mid.extract(i), inv_h.extract(i));
        rate[i] = r;
        v
    });
    (v, T::from_fn(|i| rate[i]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curves::{not_a_knot_slopes, pchip_slopes};

    /// A cubic polynomial and its derivative.
    fn cubic(x: f64) -> (f64, f64) {
        (
            0.3 - 1.2 * x + 0.7 * x * x - 0.05 * x * x * x,
            -1.2 + 1.4 * x - 0.15 * x * x,
        )
    }

    // irregular, strictly increasing points
    const XS: [f64; 9] = [-1.0, -0.4, 0.3, 0.5, 1.7, 2.0, 3.1, 3.3, 5.0];

    #[test]
    fn not_a_knot_spline_reproduces_a_cubic() {
        // the not-a-knot spline of a cubic is the cubic itself (its third
        // derivative is continuous everywhere), so slopes and every value in
        // between are exact up to rounding
        let ys: Vec<f64> = XS.iter().map(|&x| cubic(x).0).collect();
        let m = not_a_knot_slopes(&XS, &ys);
        for (k, &x) in XS.iter().enumerate() {
            assert!(
                (m[k] - cubic(x).1).abs() < 1e-12,
                "slope at {x}: {} vs {}",
                m[k],
                cubic(x).1
            );
        }
        let mut tb = Tables::default();
        let off = tb.push_hermite(&XS, &ys, &m);
        for k in 0..=600 {
            let x = -1.0 + 6.0 * k as f64 / 600.0;
            // the last point read from the last piece (from itself it is held)
            let (y, dy) = eval_path_table(&tb.data, off, XS.len(), true, x, x.min(4.9));
            let (y_ref, dy_ref) = cubic(x);
            assert!(
                (y - y_ref).abs() < 1e-12 && (dy - dy_ref).abs() < 1e-11,
                "x = {x}: ({y}, {dy}) vs ({y_ref}, {dy_ref})"
            );
        }
    }

    #[test]
    fn short_tables_give_the_line_and_the_parabola() {
        let m = not_a_knot_slopes(&[0.0, 2.0], &[1.0, 5.0]);
        assert_eq!(m, vec![2.0, 2.0]);
        // y = x² through 0, 1, 3: slopes 2x
        let m = not_a_knot_slopes(&[0.0, 1.0, 3.0], &[0.0, 1.0, 9.0]);
        for (got, want) in m.iter().zip([0.0, 2.0, 6.0]) {
            assert!((got - want).abs() < 1e-14, "{m:?}");
        }
        // four points: the cubic through them (not-a-knot is exact)
        let xs = [0.0, 1.0, 1.5, 4.0];
        let ys: Vec<f64> = xs.iter().map(|&x| cubic(x).0).collect();
        let m = not_a_knot_slopes(&xs, &ys);
        for (k, &x) in xs.iter().enumerate() {
            assert!((m[k] - cubic(x).1).abs() < 1e-12);
        }
    }

    #[test]
    fn pchip_keeps_monotone_data_monotone_and_flat_at_extrema() {
        // a monotone envelope with a plateau and a steep rise
        let xs = [0.0, 0.1, 0.2, 0.25, 0.4, 0.5, 0.9];
        let ys = [0.0, 0.0, 0.05, 0.9, 1.0, 1.0, 1.0];
        let m = pchip_slopes(&xs, &ys);
        assert!(m.iter().all(|&s| s >= 0.0), "{m:?}");
        // zero slope where a neighbouring secant is flat
        assert_eq!(m[1], 0.0);
        assert_eq!(m[5], 0.0);
        let mut tb = Tables::default();
        let off = tb.push_hermite(&xs, &ys, &m);
        let mut prev = f64::NEG_INFINITY;
        for k in 0..=900 {
            let x = k as f64 * 1e-3;
            let (y, dy) = eval_path_table(&tb.data, off, xs.len(), true, x, x);
            assert!(
                y >= prev - 1e-15 && dy >= -1e-12,
                "not monotone at {x}: {y} after {prev}"
            );
            assert!((-1e-15..=1.0 + 1e-15).contains(&y), "overshoot at {x}: {y}");
            prev = y;
        }
        // a local maximum of the data gets a zero slope
        let m = pchip_slopes(&[0.0, 1.0, 2.0, 3.0], &[0.0, 2.0, 1.0, 3.0]);
        assert_eq!(m[1], 0.0);
        assert_eq!(m[2], 0.0);
        // interpolation at the points, both kinds
        for interp in [Interpolation::Cubic, Interpolation::Pchip] {
            let m = interp.slopes(&XS, &XS.map(|x| (x * 1.3).sin()));
            let mut tb = Tables::default();
            let ys = XS.map(|x| (x * 1.3).sin());
            let off = tb.push_hermite(&XS, &ys, &m);
            for (k, &x) in XS.iter().enumerate() {
                assert_eq!(
                    eval_path_table(&tb.data, off, XS.len(), true, x, x).0,
                    ys[k]
                );
            }
        }
    }

    #[test]
    fn a_knot_belongs_to_the_piece_of_the_midpoint() {
        // linear table with a kink at x = 1: slope 2 before, -1 after
        let mut tb = Tables::default();
        let off = tb.push(&[0.0, 1.0, 3.0], &[0.0, 2.0, 0.0]);
        // a substep [0, 1] (mid 0.5) reads the left piece at its end ...
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, 1.0, 0.5),
            (2.0, 2.0)
        );
        // ... and the substep [1, 2] (mid 1.5) the right piece at its start
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, 1.0, 1.5),
            (2.0, -1.0)
        );
        // a point outside the midpoint's piece reads its own
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, 2.0, 0.5),
            (1.0, -1.0)
        );
        // held beyond the ends, slope zero; the first point starts the first piece
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, -1.0, -0.5),
            (0.0, 0.0)
        );
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, 0.0, 0.5),
            (0.0, 2.0)
        );
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, 0.0, -0.5),
            (0.0, 0.0)
        );
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, 3.0, 2.5),
            (0.0, -1.0)
        );
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, 3.0, 3.5),
            (0.0, 0.0)
        );
        assert_eq!(
            eval_path_table(&tb.data, off, 3, false, 4.0, 3.5),
            (0.0, 0.0)
        );
        // one point: held
        let off1 = tb.push(&[0.5], &[7.0]);
        assert_eq!(
            eval_path_table(&tb.data, off1, 1, false, 2.0, 2.0),
            (7.0, 0.0)
        );
    }
}
