//! Spec files (TOML): a population and a protocol in one file.
//!
//! A spec names a model, a number of muscles, their parameters (one value for
//! all, or one per muscle), an optional seeded spread, optional initial
//! states and load curves, and the protocol: duration, step, integrator,
//! length and drive paths, and what to record. Units are SI (m, s, N).
//!
//! ```toml
//! model = "martins1998"      # model id (see `hillbatch models`)
//! muscles = 4                # population size
//! seed = 42                  # optional (default 0): seeds the spread
//! # preset = "comsol-row-1"  # optional: a named parameter set of the model
//!
//! [params]                   # optional: scalar, or an array of length `muscles`
//! F0 = 1500.0                # N
//! L0 = [0.09, 0.10, 0.11, 0.12]  # m
//!
//! [spread]                   # optional: every parameter × uniform(1 ± fraction)
//! fraction = 0.2
//!
//! # [initial_state]          # optional: every public state, scalar or array
//! # a = 0.01
//! # l_ce = 0.1
//!
//! # [curves]                 # load-curve slots (lsdyna-mat15): a number,
//! # tl = { x = [0.5, 1.0, 1.5], y = [0.0, 1.0, 0.0] }   # a table, or
//! # fpe = "exponential"      # a named form ("exponential", "zero")
//!
//! [protocol]
//! duration = 0.5             # s
//! dt = 0.001                 # s (the output step)
//! substeps = 4               # optional (default: the model's)
//! integrator = "rk4"         # optional: "rk4" (default) or "euler"
//!
//! [protocol.length]          # optional (default: constant 1.0, relative)
//! kind = "constant"          # constant | step | pulse | pulse-train | ramp | sine | table
//! value = 1.0
//! relative = true            # values × each muscle's reference length (L0 here)
//!
//! [protocol.drive]           # or [protocol.excitation] / [protocol.activation]
//! kind = "pulse"
//! high = 1.0
//! t_on = 0.1                 # s
//! t_off = 0.3                # s
//!
//! [protocol.record]          # optional: trajectories
//! channels = ["force", "activation"]
//! every = 10                 # steps
//! ```
//!
//! Path kinds and their fields (times in s, values in m for a length path,
//! in [0, 1] for a drive path):
//!
//! | kind          | fields                                                  |
//! |---------------|---------------------------------------------------------|
//! | `constant`    | `value`                                                 |
//! | `step`        | `before`, `after`, `t0`                                 |
//! | `pulse`       | `low` (default 0), `high`, `t_on`, `t_off`              |
//! | `pulse-train` | `low` (0), `high`, `start`, `period`, `width`, `count` (0 = endless) |
//! | `ramp`        | `start_value`, `rate` (unit/s), `t0`, `t1`              |
//! | `sine`        | `offset`, `amplitude`, `frequency` (Hz), `phase` (rad, 0) |
//! | `table`       | `t = [...]`, `values = [...]`, `interpolation` (`"linear"`, `"cubic"`, `"pchip"`) |
//!
//! Instead of one path for all muscles, a path table may hold
//! `per_muscle = [ { kind = "constant", value = 0.1 }, ... ]`, one entry per
//! muscle. `relative = true` on a length path multiplies every length-valued
//! field (`value`, `before`, `after`, `low`, `high`, `start_value`, `rate`,
//! `offset`, `amplitude`, table `values`) by each muscle's reference length
//! ([`crate::model::Model::reference_length`], after the
//! spread), which makes the path per-muscle when those lengths differ.
//!
//! ## Muscles from an OpenSim model
//!
//! Instead of `model`, `muscles` and `preset`, a spec may take its muscles
//! from an OpenSim model file ([`crate::import::osim`]): one muscle per imported
//! muscle, of the model they map to (`Thelen2003Muscle` → `thelen2003`,
//! `DeGrooteFregly2016Muscle` and `Millard2012EquilibriumMuscle` →
//! `degroote2016`), with the file's parameters.
//!
//! ```toml
//! [osim]
//! file = "arm26.osim"                 # relative to the spec file's directory
//! muscles = ["BIClong", "BICshort"]   # optional: default all importable muscles
//! # model = "degroote2016"            # optional: force one model (parameters by name)
//!
//! [params]                            # optional: overrides the imported values
//! tau_act = 0.015
//! ```
//!
//! Muscles whose classes map to different models cannot share a population:
//! that is an error naming them (select with `muscles`, or force `model`).
//! Path geometry is not imported: give the musculotendon lengths as the length
//! path (`relative = true` scales by each muscle's reference length).
//!
//! Unknown keys are errors, and every error names the key to fix.

use crate::error::{Error, Result};
use crate::model::{DriveKind, LoadCurve, ModelId};
use crate::paths::{Path, PathSet};
use crate::population::{Population, Values};
use crate::protocol::{Integrator, LoadSet, Protocol, Record};
use serde::Deserialize;

/// A parsed and validated spec: the population and the protocol to run it
/// through.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The muscles.
    pub population: Population,
    /// How they are driven and what is recorded.
    pub protocol: Protocol,
    /// What an imported model left to defaults, one line per muscle, naming
    /// the file, line, muscle and the defaults used (printed by `run`).
    pub notes: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    model: Option<String>,
    muscles: Option<toml::Value>,
    osim: Option<RawOsim>,
    mjcf: Option<RawMjcf>,
    #[serde(default)]
    seed: u64,
    preset: Option<String>,
    #[serde(default)]
    params: toml::Table,
    spread: Option<RawSpread>,
    initial_state: Option<toml::Table>,
    #[serde(default)]
    curves: toml::Table,
    protocol: RawProtocol,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOsim {
    file: String,
    muscles: Option<Vec<String>>,
    model: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMjcf {
    file: String,
    muscles: Option<Vec<String>>,
    compiled: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpread {
    fraction: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProtocol {
    duration: f64,
    dt: f64,
    substeps: Option<u32>,
    #[serde(default)]
    integrator: Integrator,
    length: Option<toml::Table>,
    drive: Option<toml::Table>,
    excitation: Option<toml::Table>,
    activation: Option<toml::Table>,
    record: Option<RawRecord>,
    /// A mechanical load (mass, external force, spring) instead of a length path.
    load: Option<crate::protocol::Load>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRecord {
    #[serde(default)]
    channels: Vec<String>,
    #[serde(default = "one")]
    every: u32,
}

fn one() -> u32 {
    1
}

impl Spec {
    /// Parses a spec from TOML text and validates the population and the
    /// protocol against each other.
    pub fn from_toml_str(s: &str) -> Result<Spec> {
        from_toml_str(s)
    }
    /// Reads and parses a spec file.
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Spec> {
        from_file(path)
    }
}

/// A parsed spec of either engine: the muscle models of the shared frame,
/// or the `gunther2012-chain` engine ([`crate::chain::spec`]).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum AnySpec {
    /// A muscle-model spec.
    Muscle(Spec),
    /// A chain spec.
    Chain(crate::chain::spec::ChainSpec),
}

impl AnySpec {
    /// The model id written in the spec (`gunther2012-chain` for the chain).
    pub fn model_id(&self) -> &'static str {
        match self {
            AnySpec::Muscle(s) => s.population.model().id(),
            AnySpec::Chain(_) => crate::chain::CHAIN_ID,
        }
    }
}

/// Reads a spec file once and routes it on its `model` key: the chain's
/// parser for `model = "gunther2012-chain"`, the muscle parser otherwise.
pub fn load(path: impl AsRef<std::path::Path>) -> Result<AnySpec> {
    read_with(path.as_ref(), load_str)
}

/// Reads the file at `path` and hands its text and folder to `parse`; spec
/// errors are prefixed with the path.
fn read_with<T>(
    path: &std::path::Path,
    parse: impl FnOnce(&str, &std::path::Path) -> Result<T>,
) -> Result<T> {
    let text = crate::error::read_text(path)?;
    let dir = path.parent().unwrap_or(std::path::Path::new(""));
    parse(&text, dir).map_err(|e| match e {
        Error::Spec(msg) => Error::Spec(format!("{}: {msg}", path.display())),
        e => e,
    })
}

/// As [`load`], from TOML text; files the spec names are taken relative to `dir`.
pub fn load_str(text: &str, dir: &std::path::Path) -> Result<AnySpec> {
    match text.parse::<toml::Table>() {
        Ok(t) if t.get("model").and_then(|v| v.as_str()) == Some(crate::chain::CHAIN_ID) => {
            crate::chain::spec::from_table(t).map(AnySpec::Chain)
        }
        // the muscle parser reports syntax errors with their line
        _ => parse(text, dir).map(AnySpec::Muscle),
    }
}

/// Reads and parses a spec file (see the module docs for the format).
pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Spec> {
    read_with(path.as_ref(), parse)
}

/// Parses a spec from TOML text (see the module docs for the format) and
/// validates the population and the protocol against each other. An
/// `[osim] file` is taken relative to the current directory.
pub fn from_toml_str(s: &str) -> Result<Spec> {
    parse(s, std::path::Path::new(""))
}

/// The population builder of an `[osim]` spec, its model and size.
fn osim_builder(raw: &RawSpec, o: &RawOsim, dir: &std::path::Path) -> Result<Imported> {
    not_with_import(raw, "[osim]")?;
    let path = dir.join(&o.file);
    let imp = crate::import::osim::import_osim(&path).map_err(|e| match e {
        Error::Io { path, source } => {
            Error::setting("osim.file", format!("cannot read {path}: {source}"))
        }
        e => e,
    })?;
    let forced = o.model.as_deref().map(str::parse::<ModelId>).transpose()?;
    let names: Option<Vec<&str>> = o
        .muscles
        .as_ref()
        .map(|v| v.iter().map(String::as_str).collect());
    let sel = imp.builder(forced, names.as_deref())?;
    let n = sel.muscles.len();
    let muscle_names = sel.muscles.iter().map(|m| m.name.clone()).collect();
    let notes = sel
        .muscles
        .iter()
        .flat_map(|m| {
            m.notes
                .iter()
                .filter(|t| t.starts_with(crate::import::osim::DEFAULTS_NOTE))
                .map(|t| format!("{} line {}: muscle `{}`: {t}", imp.source, m.line, m.name))
        })
        .collect();
    Ok((sel.builder, sel.model, n, muscle_names, notes))
}

/// What an imported model gives a spec: builder, model, size, names, notes.
type Imported = (
    crate::population::PopulationBuilder,
    ModelId,
    usize,
    Vec<String>,
    Vec<String>,
);

/// The population builder of an `[mjcf]` spec.
fn mjcf_builder(raw: &RawSpec, o: &RawMjcf, dir: &std::path::Path) -> Result<Imported> {
    not_with_import(raw, "[mjcf]")?;
    let path = dir.join(&o.file);
    let compiled = o.compiled.as_ref().map(|c| dir.join(c));
    let imp =
        crate::import::mjcf::import_mjcf(&path, compiled.as_deref()).map_err(|e| match e {
            Error::Io { path, source } => {
                Error::setting("mjcf.file", format!("cannot read {path}: {source}"))
            }
            e => e,
        })?;
    let names: Option<Vec<&str>> = o
        .muscles
        .as_ref()
        .map(|v| v.iter().map(String::as_str).collect());
    let (b, names) = imp.builder(names.as_deref())?;
    let notes = imp
        .muscles
        .iter()
        .filter(|m| names.contains(&m.name))
        .flat_map(|m| {
            m.notes
                .iter()
                .filter(|t| t.starts_with("not in the file"))
                .map(|t| format!("{} line {}: muscle `{}`: {t}", m.file, m.line, m.name))
        })
        .collect();
    Ok((b, ModelId::Mujoco, names.len(), names, notes))
}

/// `model`, `muscles` and `preset` cannot come with an imported model.
fn not_with_import(raw: &RawSpec, table: &str) -> Result<()> {
    if raw.osim.is_some() && raw.mjcf.is_some() {
        return Err(Error::setting(
            "mjcf",
            "cannot be combined with [osim]: take the muscles from one model file",
        ));
    }
    for (key, given) in [
        ("model", raw.model.is_some()),
        ("muscles", raw.muscles.is_some()),
        ("preset", raw.preset.is_some()),
    ] {
        if given {
            return Err(Error::setting(
                key,
                if table == "[osim]" {
                    "cannot be combined with [osim]: the muscles, their model and parameters come from the OpenSim file \
                     (choose muscles with [osim] muscles = [...], force a model with [osim] model = \"...\", \
                     override parameters in [params])"
                } else {
                    "cannot be combined with [mjcf]: the muscles (model mujoco) and their parameters come from the MJCF file \
                     (choose muscles with [mjcf] muscles = [...], override parameters in [params])"
                },
            ));
        }
    }
    Ok(())
}

fn parse(s: &str, dir: &std::path::Path) -> Result<Spec> {
    let raw: RawSpec =
        toml::from_str(s).map_err(|e| Error::Spec(e.to_string().trim_end().to_string()))?;
    let mut notes = Vec::new();
    let imported = match (&raw.osim, &raw.mjcf) {
        (Some(o), _) => Some(osim_builder(&raw, o, dir)?),
        (None, Some(m)) => Some(mjcf_builder(&raw, m, dir)?),
        (None, None) => None,
    };
    let (mut b, model, n, osim_names) = match imported {
        Some((b, model, n, names, nt)) => {
            notes = nt;
            (b.names(names.clone()), model, n, Some(names))
        }
        None => {
            let model: ModelId = raw
                .model
                .as_deref()
                .ok_or_else(|| {
                    Error::setting(
                        "model",
                        "missing: give the model id (see `hillbatch models`), or an [osim] file",
                    )
                })?
                .parse()?;
            let n = match &raw.muscles {
                None => {
                    return Err(Error::setting(
                        "muscles",
                        "missing: give the number of muscles",
                    ))
                }
                Some(toml::Value::Integer(i)) => *i,
                Some(v) => {
                    return Err(Error::setting(
                        "muscles",
                        format!("must be a whole number >= 1, got {v}"),
                    ))
                }
            };
            if n < 1 {
                return Err(Error::setting(
                    "muscles",
                    format!("must be a whole number >= 1, got {n}"),
                ));
            }
            let info = model.info();
            let rp = &raw.protocol;
            if let Some(r) = rp.record.as_ref().filter(|r| r.every > 0) {
                let steps = rp.duration / rp.dt;
                if steps.is_finite() && steps >= 0.0 {
                    crate::limits::check_recording(
                        n as u64,
                        crate::limits::bytes_per_muscle(info.params.len(), info.states.len(), 0),
                        steps,
                        r.every as u64,
                        (steps / r.every as f64).min(1e15) as u64 + 1,
                        r.channels.len(),
                    )?;
                }
            }
            let per = crate::limits::bytes_per_muscle(
                info.params.len(),
                info.states.len(),
                recorded_values(rp),
            );
            crate::limits::check_population("muscles", n as u64, per)?;
            let n = n as usize;
            (Population::builder(model, n), model, n, None)
        }
    };
    let info = model.info();

    // population
    if let Some(p) = &raw.preset {
        b = b.preset(p);
    }
    for (name, v) in &raw.params {
        info.param_index_for(format!("params.{name}"), name)?;
        b = b.values(name, values(&format!("params.{name}"), v, n)?);
    }
    if let Some(sp) = &raw.spread {
        b = b.spread(sp.fraction, raw.seed);
    }
    if let Some(init) = &raw.initial_state {
        b = b.initial_state(initial_state(model, init, n)?);
    }
    for (name, v) in &raw.curves {
        b = b.curve(name, load_curve(&format!("curves.{name}"), v)?);
    }
    let population = match &osim_names {
        Some(names) => b.build().map_err(|e| {
            let label = if raw.mjcf.is_some() {
                "MuJoCo muscle"
            } else {
                "OpenSim muscle"
            };
            e.name_muscle(label, names)
        })?,
        None => b.build()?,
    };

    // protocol
    let rp = &raw.protocol;
    let sto = |field: &str, t: &toml::Table, q: crate::import::sto::Quantity| {
        sto_path_set(field, t, osim_names.as_deref(), q, dir, rp.duration)
    };
    let length = match &rp.length {
        Some(t) if t.contains_key("sto") => {
            sto("protocol.length", t, crate::import::sto::Quantity::Length)?
        }
        Some(t) => path_set("protocol.length", t, n, Some(&population))?,
        None => relative(&population, &PathSet::Shared(Path::Constant { value: 1.0 }))?,
    };
    let given: Vec<(&str, &toml::Table)> = [
        ("drive", &rp.drive),
        ("excitation", &rp.excitation),
        ("activation", &rp.activation),
    ]
    .into_iter()
    .filter_map(|(k, v)| v.as_ref().map(|t| (k, t)))
    .collect();
    // the drive's own table name ([protocol.drive] for a target length)
    let own_key = match info.drive {
        DriveKind::Excitation => "excitation",
        DriveKind::Activation => "activation",
        DriveKind::TargetLength => "drive",
    };
    let (key, table) = match given.as_slice() {
        [] => {
            return Err(Error::setting(
                "protocol.drive",
                format!(
                    "missing: give the {} path as [protocol.drive] (or [protocol.{}])",
                    info.drive.name(),
                    own_key
                ),
            ))
        }
        [one] => *one,
        _ => {
            return Err(Error::setting(
                "protocol.drive",
                format!(
                    "given twice (as {}): keep one of [protocol.drive], [protocol.excitation], [protocol.activation]",
                    given.iter().map(|(k, _)| format!("protocol.{k}")).collect::<Vec<_>>().join(" and ")
                ),
            ))
        }
    };
    let wrong = matches!(
        (key, info.drive),
        (
            "excitation",
            DriveKind::Activation | DriveKind::TargetLength
        ) | (
            "activation",
            DriveKind::Excitation | DriveKind::TargetLength
        )
    );
    if wrong {
        return Err(Error::setting(
            format!("protocol.{key}"),
            format!(
                "model `{}` is driven by {}, not {key}: write [protocol.{}] or [protocol.drive]",
                info.id,
                info.drive.name(),
                own_key
            ),
        ));
    }
    let drive = if table.contains_key("sto") {
        let q = match (key, info.drive) {
            ("activation", _) | ("drive", DriveKind::Activation) => {
                crate::import::sto::Quantity::Activation
            }
            ("excitation", _) | ("drive", DriveKind::Excitation) => {
                crate::import::sto::Quantity::Excitation
            }
            _ => {
                return Err(Error::setting(
                    format!("protocol.{key}.sto"),
                    format!(
                        "model `{}` is driven by a {}, which a storage file does not hold",
                        info.id,
                        info.drive.name()
                    ),
                ))
            }
        };
        sto(&format!("protocol.{key}"), table, q)?
    } else {
        path_set(&format!("protocol.{key}"), table, n, None)?
    };
    let record = match &rp.record {
        Some(r) => Record {
            channels: r.channels.clone(),
            every: r.every,
        },
        None => Record {
            channels: vec![],
            every: 1,
        },
    };
    let protocol = Protocol {
        duration: rp.duration,
        dt: rp.dt,
        substeps: rp.substeps,
        integrator: rp.integrator,
        length,
        drive,
        record,
        load: rp.load.clone().map(LoadSet::Shared),
    };
    // name the table the drive was given in ([protocol.excitation], ...)
    protocol.validate(&population).map_err(|e| {
        // `protocol.drive` and its sub-fields (`protocol.drive.value`, ...)
        let own = |field: &str| match field.strip_prefix("protocol.drive") {
            Some(rest) if rest.is_empty() || rest.starts_with('.') => {
                Some(format!("protocol.{key}{rest}"))
            }
            _ => None,
        };
        match e {
            Error::InvalidSetting { field, reason } => Error::InvalidSetting {
                field: own(&field).unwrap_or(field),
                reason,
            },
            Error::InvalidField {
                muscle,
                field,
                reason,
            } => Error::InvalidField {
                muscle,
                field: own(&field).unwrap_or(field),
                reason,
            },
            e => e,
        }
    })?;
    Ok(Spec {
        population,
        protocol,
        notes,
    })
}

/// Values recorded per muscle by a raw protocol (records × channels), for
/// the memory check; 0 when the protocol is not valid yet (it is checked later).
fn recorded_values(rp: &RawProtocol) -> u64 {
    let Some(r) = &rp.record else { return 0 };
    let steps = rp.duration / rp.dt;
    if !(steps.is_finite() && steps >= 0.0) || r.every == 0 {
        return 0;
    }
    let recs = (steps / r.every as f64).min(1e15) as u64 + 1;
    recs.saturating_mul(r.channels.len() as u64)
}

/// A path table `{ sto = "file.sto" }`: one table path per muscle, from the
/// storage file's column for that muscle's name ([`crate::import::sto`]). Needs the
/// names of an imported model; the file must cover `[0, duration]`.
fn sto_path_set(
    field: &str,
    t: &toml::Table,
    names: Option<&[String]>,
    q: crate::import::sto::Quantity,
    dir: &std::path::Path,
    duration: f64,
) -> Result<PathSet> {
    if let Some(k) = t.keys().find(|k| *k != "sto" && *k != "interpolation") {
        return Err(Error::setting(
            format!("{field}.{k}"),
            "not allowed next to `sto` (the storage file gives every muscle's path; its columns are in SI units; `interpolation` may be given)",
        ));
    }
    let interpolation = match t.get("interpolation") {
        None => q.default_interpolation(),
        Some(v) => interpolation(&format!("{field}.interpolation"), v)?,
    };
    let file = match t.get("sto") {
        Some(toml::Value::String(f)) => f,
        Some(other) => {
            return Err(Error::Spec(format!(
                "`{field}.sto`: expected a file name, got a {}",
                other.type_str()
            )))
        }
        None => unreachable!("checked by the caller"),
    };
    let Some(names) = names else {
        return Err(Error::setting(
            format!("{field}.sto"),
            "columns are matched to muscles by name: take the muscles from a model file ([osim] or [mjcf])",
        ));
    };
    let st = crate::import::sto::read_storage(dir.join(file)).map_err(|e| match e {
        Error::Io { path, source } => Error::setting(
            format!("{field}.sto"),
            format!("cannot read {path}: {source}"),
        ),
        e => e,
    })?;
    st.check_covers(duration)?;
    let paths = names
        .iter()
        .map(|m| st.path_with(m, q, interpolation))
        .collect::<Result<Vec<_>>>()?;
    Ok(PathSet::PerMuscle(paths))
}

/// A table path's `interpolation` ("linear", "cubic" or "pchip").
fn interpolation(field: &str, v: &toml::Value) -> Result<crate::curves::Interpolation> {
    use crate::curves::Interpolation::*;
    match v.as_str() {
        Some("linear") => Ok(Linear),
        Some("cubic") => Ok(Cubic),
        Some("pchip") => Ok(Pchip),
        _ => Err(Error::setting(
            field,
            format!("expected \"linear\", \"cubic\" or \"pchip\", got {v}"),
        )),
    }
}

/// A TOML value as an `f64`, with an error naming `field`.
fn number(field: &str, v: &toml::Value) -> Result<f64> {
    match v {
        toml::Value::Float(x) => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as f64),
        other => Err(Error::Spec(format!(
            "`{field}`: expected a number, got a {}",
            other.type_str()
        ))),
    }
}

/// A scalar or an array of `n` numbers.
fn values(field: &str, v: &toml::Value, n: usize) -> Result<Values> {
    match v {
        toml::Value::Array(xs) => {
            if xs.len() != n {
                return Err(Error::setting(
                    field,
                    format!("has {} values but the population has {n} muscles (give one number, or {n})", xs.len()),
                ));
            }
            let vals = xs
                .iter()
                .enumerate()
                .map(|(i, x)| number(&format!("{field}[{i}]"), x))
                .collect::<Result<Vec<_>>>()?;
            Ok(Values::PerMuscle(vals))
        }
        toml::Value::Float(_) | toml::Value::Integer(_) => Ok(Values::Scalar(number(field, v)?)),
        other => Err(Error::Spec(format!(
            "`{field}`: expected a number or an array of {n} numbers, got a {}",
            other.type_str()
        ))),
    }
}

fn initial_state(model: ModelId, t: &toml::Table, n: usize) -> Result<Vec<Values>> {
    let info = model.info();
    let names = || {
        info.states
            .iter()
            .map(|s| s.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    if info.states.is_empty() {
        return Err(Error::setting(
            "initial_state",
            format!("model `{}` has no state: remove [initial_state]", info.id),
        ));
    }
    for k in t.keys() {
        if !info.states.iter().any(|s| s.name == k) {
            return Err(Error::setting(
                format!("initial_state.{k}"),
                format!(
                    "model `{}` has no state `{k}` (it has: {})",
                    info.id,
                    names()
                ),
            ));
        }
    }
    info.states
        .iter()
        .map(|s| match t.get(s.name) {
            Some(v) => values(&format!("initial_state.{}", s.name), v, n),
            None => Err(Error::setting(
                format!("initial_state.{}", s.name),
                format!(
                    "missing: give every state of model `{}` ({})",
                    info.id,
                    names()
                ),
            )),
        })
        .collect()
}

fn load_curve(field: &str, v: &toml::Value) -> Result<LoadCurve> {
    match v {
        toml::Value::Float(_) | toml::Value::Integer(_) => Ok(LoadCurve::Constant(number(field, v)?)),
        toml::Value::String(s) => Ok(LoadCurve::Named(s.clone())),
        toml::Value::Table(t) => {
            for k in t.keys() {
                if k != "x" && k != "y" {
                    return Err(Error::Spec(format!("`{field}`: unknown key `{k}` (a table curve has `x` and `y`)")));
                }
            }
            let arr = |k: &str| -> Result<Vec<f64>> {
                match t.get(k) {
                    Some(toml::Value::Array(xs)) => {
                        xs.iter().enumerate().map(|(i, x)| number(&format!("{field}.{k}[{i}]"), x)).collect()
                    }
                    Some(other) => Err(Error::Spec(format!("`{field}.{k}`: expected an array of numbers, got a {}", other.type_str()))),
                    None => Err(Error::Spec(format!("`{field}`: missing `{k}` (a table curve is {{ x = [...], y = [...] }})"))),
                }
            };
            Ok(LoadCurve::Table { x: arr("x")?, y: arr("y")? })
        }
        other => Err(Error::Spec(format!(
            "`{field}`: expected a number, a name (\"exponential\", \"zero\") or {{ x = [...], y = [...] }}, got a {}",
            other.type_str()
        ))),
    }
}

/// One path from a TOML table (without the `relative`/`per_muscle` keys).
fn path(field: &str, t: &toml::Table) -> Result<Path> {
    if !t.contains_key("kind") {
        return Err(Error::Spec(format!(
            "`{field}`: missing `kind` (one of constant, step, pulse, pulse-train, ramp, sine, table)"
        )));
    }
    // type-check the fields first, so that an error names the field
    for (k, v) in t {
        match (k.as_str(), v) {
            ("kind", toml::Value::String(_)) => {}
            ("interpolation", v) => {
                interpolation(&format!("{field}.interpolation"), v)?;
            }
            ("kind", other) => {
                return Err(Error::Spec(format!(
                    "`{field}.kind`: expected a string, got a {}",
                    other.type_str()
                )))
            }
            ("t" | "values", toml::Value::Array(xs)) => {
                for (i, x) in xs.iter().enumerate() {
                    number(&format!("{field}.{k}[{i}]"), x)?;
                }
            }
            ("t" | "values", other) => {
                return Err(Error::Spec(format!(
                    "`{field}.{k}`: expected an array of numbers, got a {}",
                    other.type_str()
                )))
            }
            ("count", toml::Value::Integer(c)) if *c >= 0 => {}
            ("count", _) => {
                return Err(Error::Spec(format!(
                    "`{field}.count`: expected a whole number >= 0 (0 = endless)"
                )))
            }
            (_, toml::Value::Float(_) | toml::Value::Integer(_)) => {}
            (_, other) => {
                return Err(Error::Spec(format!(
                    "`{field}.{k}`: expected a number, got a {}",
                    other.type_str()
                )))
            }
        }
    }
    toml::Value::Table(t.clone())
        .try_into::<Path>()
        .map_err(|e| Error::Spec(format!("`{field}`: {}", e.message().trim_end())))
}

/// A path table: one path, or `per_muscle = [...]`; for lengths (`pop` given),
/// `relative = true` is allowed.
fn path_set(field: &str, t: &toml::Table, n: usize, pop: Option<&Population>) -> Result<PathSet> {
    let mut t = t.clone();
    let rel = match t.remove("relative") {
        None => false,
        Some(toml::Value::Boolean(b)) => b,
        Some(other) => {
            return Err(Error::Spec(format!(
                "`{field}.relative`: expected true or false, got a {}",
                other.type_str()
            )))
        }
    };
    if rel && pop.is_none() {
        return Err(Error::Spec(format!(
            "`{field}.relative`: only a length path can be relative"
        )));
    }
    let set = match t.remove("per_muscle") {
        Some(toml::Value::Array(items)) => {
            if let Some(k) = t.keys().next() {
                return Err(Error::Spec(format!(
                    "`{field}`: `{k}` next to `per_muscle`: put every field inside the per-muscle entries"
                )));
            }
            Error::per_muscle_count(format!("{field}.per_muscle"), items.len(), n, "paths")?;
            let paths = items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    toml::Value::Table(pt) => path(&format!("{field}.per_muscle[{i}]"), pt),
                    other => Err(Error::Spec(format!(
                        "`{field}.per_muscle[{i}]`: expected a table {{ kind = ..., ... }}, got a {}",
                        other.type_str()
                    ))),
                })
                .collect::<Result<Vec<_>>>()?;
            PathSet::PerMuscle(paths)
        }
        Some(other) => {
            return Err(Error::Spec(format!(
                "`{field}.per_muscle`: expected an array of path tables, got a {}",
                other.type_str()
            )))
        }
        None => PathSet::Shared(path(field, &t)?),
    };
    match (rel, pop) {
        (true, Some(pop)) => relative(pop, &set),
        _ => Ok(set),
    }
}

/// Scales a length path set by each muscle's reference length.
fn relative(pop: &Population, set: &PathSet) -> Result<PathSet> {
    let lref = pop.reference_lengths();
    let same = lref.iter().all(|&l| l == lref[0]);
    Ok(match set {
        PathSet::Shared(p) if same => PathSet::Shared(scale_path(p, lref[0])),
        PathSet::Shared(p) => PathSet::PerMuscle(lref.iter().map(|&l| scale_path(p, l)).collect()),
        PathSet::PerMuscle(ps) => {
            PathSet::PerMuscle(ps.iter().zip(lref).map(|(p, l)| scale_path(p, l)).collect())
        }
    })
}

/// Multiplies every value-like field of a path (not its times) by `k`
/// ([`Path::scaled`]).
pub fn scale_path(p: &Path, k: f64) -> Path {
    p.scaled(k)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
model = "martins1998"
muscles = 3
[params]
L0 = [0.1, 0.2, 0.1]
[protocol]
duration = 0.01
dt = 0.001
[protocol.length]
kind = "ramp"
start_value = 1.0
rate = 0.5
t0 = 0.0
t1 = 0.01
relative = true
[protocol.excitation]
kind = "constant"
value = 0.5
"#;

    #[test]
    fn module_doc_example_parses() {
        let src = include_str!("spec.rs");
        let body: String = src
            .lines()
            .skip_while(|l| !l.starts_with("//! ```toml"))
            .skip(1)
            .take_while(|l| !l.starts_with("//! ```"))
            .map(|l| {
                l.trim_start_matches("//!")
                    .trim_start_matches(' ')
                    .to_string()
                    + "\n"
            })
            .collect();
        assert!(body.contains("[protocol.drive]"));
        let s = from_toml_str(&body).unwrap();
        assert_eq!(s.population.len(), 4);
        assert_eq!(s.protocol.record.every, 10);
        assert!(matches!(s.protocol.length, PathSet::PerMuscle(_)));
    }

    #[test]
    fn relative_ramp_is_per_muscle() {
        let s = from_toml_str(BASE).unwrap();
        match &s.protocol.length {
            PathSet::PerMuscle(v) => {
                assert_eq!(
                    v[1],
                    Path::Ramp {
                        start_value: 0.2,
                        rate: 0.1,
                        t0: 0.0,
                        t1: 0.01
                    }
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_key_is_named() {
        let e = from_toml_str(&BASE.replace("muscles = 3", "muscles = 3\nmusles = 2"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("musles"), "{e}");
        let e = from_toml_str(&BASE.replace("rate = 0.5", "rate = 0.5\nspeed = 1"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("speed") && e.contains("protocol.length"), "{e}");
    }

    #[test]
    fn wrong_drive_alias() {
        let e = from_toml_str(&BASE.replace("protocol.excitation", "protocol.activation"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("excitation"), "{e}");
    }

    #[test]
    fn array_length_checked() {
        let e = from_toml_str(&BASE.replace("[0.1, 0.2, 0.1]", "[0.1, 0.2]"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("params.L0") && e.contains("3 muscles"), "{e}");
    }
}
