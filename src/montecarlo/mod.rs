//! Monte Carlo parameter-uncertainty studies, at any population size,
//! reproducibly.
//!
//! A study is a spec file ([`crate::spec`]) whose parameters give the
//! *nominal* muscle, plus a `[montecarlo]` table (size, seed, design,
//! statistics) and a `[distributions]` table (one entry per uncertain
//! parameter). See docs/montecarlo.md for the syntax.
//!
//! ```toml
//! model = "linear-hill"
//! preset = "comsol-row-1"
//! [protocol]              # as in any spec
//! duration = 2.0
//! dt = 0.01
//! [protocol.activation]
//! kind = "constant"
//! value = 1.0
//! [protocol.record]
//! channels = ["force"]
//! every = 10
//! [montecarlo]
//! samples = 10000         # N (--samples overrides)
//! seed = 1                # --seed overrides
//! sampling = "random"     # or "latin-hypercube", "sobol"
//! invalid = "flag"        # or "truncate", "resample"
//! quantiles = [0.05, 0.5, 0.95]
//! bins = 1024             # histogram bins per quantity (quantile error <= bin width)
//! # chunk = 65536         # muscles per chunk (default by backend)
//! # subsample = 100000    # muscles kept for Spearman ranks
//! # pilot = 1000          # muscles 0..pilot set the histogram ranges
//! # correlation = { params = ["A_max", "L_rest"], matrix = [[1.0, 0.3], [0.3, 1.0]] }
//! [distributions]
//! A_max = { dist = "normal", rel_sd = 0.1 }          # mean = nominal
//! L_rest = { dist = "uniform", rel = 0.05 }           # nominal × (1 ± 5 %)
//! ```
//!
//! The population is processed in chunks on every backend, so memory stays
//! bounded whatever N; on the gpu backend the per-record moments and
//! histograms are reduced on the device ([`crate::backend::gpu_reduce`]).

pub mod dist;
pub(crate) mod figures;
mod finished;
pub mod report;
pub mod saltelli;
pub mod sample;
pub mod sensitivity;
pub mod shard;
pub mod sobol;
pub mod state;
// the statistics live in the bottom layer (`crate::stats`), under their old path
pub use crate::stats;

use crate::backend::gpu_reduce::GpuReducer;
use crate::backend::Backend;
use crate::error::{Error, Result};
use crate::paths::PathSet;
use crate::population::{Population, Values};
use crate::protocol::{LoadSet, Protocol};
use crate::results::EngineId;
use crate::results::{Results, Status};
use dist::{Dist, RawDist};
use sample::{Copula, Design, Policy, Sampler};
use serde::{Deserialize, Serialize};
use stats::{CoMoments, Hist, Moments};
use std::sync::atomic::{AtomicBool, Ordering};

/// The per-muscle summaries a study reports, in this order everywhere
/// (arrays `summary_*` of the `.npz`, rows of `sensitivity.csv`).
pub const SUMMARIES: [&str; 4] = ["peak_force", "time_of_peak", "impulse", "final_force"];
/// Units of [`SUMMARIES`].
pub const SUMMARY_UNITS: [&str; 4] = ["N", "s", "N s", "N"];

/// A run's per-muscle summary columns in [`SUMMARIES`] order.
fn summary_columns(sm: &crate::results::Summary) -> [&[f64]; 4] {
    let all = sm.scalars();
    SUMMARIES.map(|name| {
        let (_, col) = all
            .iter()
            .find(|(k, _)| *k == name)
            .expect("every SUMMARIES name is a Summary scalar");
        col.as_slice()
    })
}

/// The `[montecarlo]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMc {
    samples: Option<u64>,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    sampling: Option<String>,
    #[serde(default)]
    invalid: Option<String>,
    quantiles: Option<Vec<f64>>,
    bins: Option<usize>,
    chunk: Option<usize>,
    subsample: Option<usize>,
    pilot: Option<usize>,
    correlation: Option<RawCorr>,
    sobol: Option<RawSobol>,
}

/// The `[montecarlo.sobol]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSobol {
    second_order: Option<bool>,
    bootstrap: Option<usize>,
    confidence: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCorr {
    params: Vec<String>,
    matrix: Vec<Vec<f64>>,
}

/// Largest `[montecarlo] subsample` (the Spearman subsample is held in memory).
pub const MAX_SUBSAMPLE: usize = 10_000_000;
/// Largest `[montecarlo] pilot` (the pilot runs as one block).
pub const MAX_PILOT: usize = 100_000;

/// The first part of two studies' identities (`(parts, fingerprint)`, see
/// [`Study::identity`]) that differs: `Some(Some(part))`, or `Some(None)`
/// when only the part count or the fingerprint does; `None` if they agree.
fn identity_difference<'a>(
    a: (&'a [(String, u64)], u64),
    b: (&[(String, u64)], u64),
) -> Option<Option<&'a str>> {
    if let Some(((k, _), _)) =
        a.0.iter()
            .zip(b.0)
            .find(|((k, h), (k2, h2))| k != k2 || h != h2)
    {
        return Some(Some(k.as_str()));
    }
    (a.0.len() != b.0.len() || a.1 != b.1).then_some(None)
}

/// Study settings (from `[montecarlo]`, command-line overrides applied).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Population size N.
    pub samples: u64,
    /// Seed.
    pub seed: u64,
    /// Sampling design.
    pub design: Design,
    /// Invalid-draw policy.
    pub policy: Policy,
    /// Quantile levels in (0, 1).
    pub quantiles: Vec<f64>,
    /// Histogram bins per quantity.
    pub bins: usize,
    /// Muscles per chunk (`None`: by backend).
    pub chunk: Option<usize>,
    /// Target size of the Spearman subsample.
    pub subsample: usize,
    /// Pilot size (histogram ranges).
    pub pilot: usize,
    /// Sobol' indices (`[montecarlo.sobol]`): `samples` is then the number
    /// of muscles, `N·(d + 2)` (or `N·(2d + 2)`), of the `base` samples N.
    #[serde(default)]
    pub sobol: Option<saltelli::SobolSettings>,
}

impl Settings {
    /// The first of N, seed, sampling, Sobol' settings and invalid policy
    /// that differs from `o`'s: `(field, self's value, o's value)`. Merge and
    /// resume name it.
    pub fn first_difference(&self, o: &Settings) -> Option<(&'static str, String, String)> {
        let (a, b) = (self, o);
        if a.samples != b.samples {
            return Some((
                "montecarlo.samples",
                a.samples.to_string(),
                b.samples.to_string(),
            ));
        }
        if a.seed != b.seed {
            return Some(("montecarlo.seed", a.seed.to_string(), b.seed.to_string()));
        }
        if a.design != b.design {
            let f = |d: &Design| format!("{d:?}");
            return Some(("montecarlo.sampling", f(&a.design), f(&b.design)));
        }
        if a.sobol != b.sobol {
            let f = |x: &Option<saltelli::SobolSettings>| format!("{x:?}");
            return Some(("montecarlo.sobol", f(&a.sobol), f(&b.sobol)));
        }
        if a.policy != b.policy {
            let f = |p: &Policy| format!("{p:?}");
            return Some(("montecarlo.invalid", f(&a.policy), f(&b.policy)));
        }
        None
    }
}

/// The nominal muscle of a study and its protocol, for either engine.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per study
pub enum Nominal {
    /// A muscle model of the shared frame.
    Muscle {
        /// The nominal muscle (population of one) of the base spec.
        base: Population,
        /// The base protocol (shared paths).
        protocol: Protocol,
        /// Whether the length path is relative to each muscle's reference length.
        length_relative: bool,
    },
    /// The gunther2012-chain engine.
    Chain {
        /// The nominal chain (population of one) of the base spec.
        base: crate::chain::ChainPopulation,
        /// The protocol, its channel families expanded for the nominal I_M.
        protocol: crate::chain::ChainProtocol,
    },
}

/// A parsed study.
#[derive(Debug, Clone)]
pub struct Study {
    /// The nominal muscle and the protocol.
    pub nominal: Nominal,
    /// Settings.
    pub settings: Settings,
    /// Sampled parameter names, in [`Sampler::dims`] order.
    pub param_names: Vec<String>,
    /// The sampler (its seed and N follow the settings).
    pub sampler: Sampler,
    /// A hash of everything that defines the statistics except N's split
    /// (checked by merge).
    pub fingerprint: u64,
    /// The hash of each part of the study (`protocol`, `distributions`, …),
    /// so that merge and resume can name the part that differs.
    pub identity: Vec<(String, u64)>,
}

fn shared_path(field: &str, p: &PathSet) -> Result<PathSet> {
    match p {
        PathSet::Shared(_) => Ok(p.clone()),
        PathSet::PerMuscle(v) if v.len() == 1 => Ok(PathSet::Shared(v[0].clone())),
        _ => Err(Error::setting(
            field,
            "a Monte Carlo study needs one path for all muscles",
        )),
    }
}

impl Study {
    /// Reads a study file.
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Study> {
        let path = path.as_ref();
        let text = crate::error::read_text(path)?;
        Study::from_toml_str(&text).map_err(|e| match e {
            Error::Spec(m) => Error::Spec(format!("{}: {m}", path.display())),
            e => e,
        })
    }

    /// Parses a study from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Study> {
        let mut t: toml::Table =
            toml::from_str(text).map_err(|e| Error::Spec(e.to_string().trim_end().to_string()))?;
        let mc = t.remove("montecarlo").ok_or_else(|| {
            Error::setting("montecarlo", "missing: a study needs a [montecarlo] table")
        })?;
        // whole numbers are named when they are negative or not whole (serde
        // would say only "expected u64", naming no key)
        if let toml::Value::Table(m) = &mc {
            for key in ["samples", "seed", "bins", "chunk", "subsample", "pilot"] {
                match m.get(key) {
                    Some(toml::Value::Integer(i)) if *i < 0 => {
                        return Err(Error::setting(
                            format!("montecarlo.{key}"),
                            format!("must be a whole number >= 0, got {i}"),
                        ))
                    }
                    Some(v) if !v.is_integer() => {
                        return Err(Error::setting(
                            format!("montecarlo.{key}"),
                            format!("must be a whole number, got {v}"),
                        ))
                    }
                    _ => {}
                }
            }
        }
        let raw: RawMc = mc
            .try_into()
            .map_err(|e: toml::de::Error| Error::Spec(format!("[montecarlo]: {}", e.message())))?;
        let dists = match t.remove("distributions") {
            Some(toml::Value::Table(d)) => d,
            Some(_) => return Err(Error::setting("distributions", "must be a table")),
            None => toml::Table::new(),
        };
        for key in ["muscles", "spread", "osim"] {
            if t.contains_key(key) {
                return Err(Error::setting(
                    key,
                    match key {
                        "muscles" => "not used in a study: give the population size as [montecarlo] samples",
                        "spread" => "not used in a study: give each parameter's distribution in [distributions]",
                        _ => "a study's nominal muscle must be given by `model` (and `preset`, [params]), not [osim]",
                    },
                ));
            }
        }
        let nominal = if t.get("model").and_then(|v| v.as_str()) == Some(crate::chain::CHAIN_ID) {
            t.insert("muscles".into(), toml::Value::Integer(1));
            let spec = crate::chain::spec::from_table(t)?;
            let mut protocol = spec.protocol;
            // the families (l_ce → l_ce_1 … l_ce_I_M) of the nominal chain
            let n_ce = spec.population.n_ce(0);
            if dists
                .keys()
                .any(|k| crate::chain::param_index(k) == Some(crate::chain::P_I_M))
                && protocol.channels.iter().any(|c| {
                    c.starts_with("l_ce") || c.starts_with("f_ce") || c.starts_with("v_ce")
                })
            {
                return Err(Error::setting(
                    "distributions.I_M",
                    "a study that samples I_M cannot record per-CE channels (l_ce, f_ce, v_ce): \
                     chains with fewer CEs have none; record whole-chain channels",
                ));
            }
            protocol.channels = crate::chain::expand_channels(&protocol.channels, n_ce);
            Nominal::Chain {
                base: spec.population,
                protocol,
            }
        } else {
            let length_relative = t
                .get("protocol")
                .and_then(|p| p.get("length"))
                .and_then(|l| l.get("relative"))
                .and_then(|r| r.as_bool())
                .unwrap_or(false);
            t.insert("muscles".into(), toml::Value::Integer(1));
            let spec = crate::spec::from_toml_str(
                &toml::to_string(&t).map_err(|e| Error::Spec(e.to_string()))?,
            )?;
            let base = spec.population;
            let mut protocol = spec.protocol;
            protocol.length = shared_path("protocol.length", &protocol.length)?;
            protocol.drive = shared_path("protocol.drive", &protocol.drive)?;
            if let Some(LoadSet::PerMuscle(v)) = &protocol.load {
                if v.len() == 1 {
                    protocol.load = Some(LoadSet::Shared(v[0].clone()));
                }
            }
            Nominal::Muscle {
                base,
                protocol,
                length_relative,
            }
        };
        let model = nominal.model();
        let params = model.params();
        let nominal_params = nominal.params();

        // settings
        let design = match raw.sampling.as_deref() {
            None if raw.sobol.is_some() => Design::Sobol,
            None | Some("random") => Design::Random,
            Some("latin-hypercube") | Some("lhs") => Design::LatinHypercube,
            Some("sobol") => Design::Sobol,
            Some(o) => {
                return Err(Error::setting(
                    "montecarlo.sampling",
                    format!(
                        "unknown design `{o}` (use \"random\", \"latin-hypercube\" or \"sobol\")"
                    ),
                ))
            }
        };
        let policy = match raw.invalid.as_deref() {
            None | Some("flag") => Policy::Flag,
            Some("truncate") => Policy::Truncate,
            Some("resample") => Policy::Resample,
            Some(o) => {
                return Err(Error::setting(
                    "montecarlo.invalid",
                    format!("unknown policy `{o}` (use \"flag\", \"truncate\" or \"resample\")"),
                ))
            }
        };
        let quantiles = raw.quantiles.unwrap_or_else(|| vec![0.05, 0.5, 0.95]);
        if quantiles.is_empty() || quantiles.iter().any(|q| !(*q > 0.0 && *q < 1.0)) {
            return Err(Error::setting(
                "montecarlo.quantiles",
                format!("give levels strictly between 0 and 1, got {quantiles:?}"),
            ));
        }
        let bins = raw.bins.unwrap_or(1024);
        if !(2..=crate::backend::gpu_reduce::MAX_BINS).contains(&bins) {
            return Err(Error::setting(
                "montecarlo.bins",
                format!(
                    "must lie in [2, {}], got {bins}",
                    crate::backend::gpu_reduce::MAX_BINS
                ),
            ));
        }
        if raw.chunk == Some(0) {
            return Err(Error::setting("montecarlo.chunk", "must be >= 1"));
        }
        if let Some(k) = raw.subsample.filter(|&k| !(3..=MAX_SUBSAMPLE).contains(&k)) {
            return Err(Error::setting(
                "montecarlo.subsample",
                format!(
                    "must be >= 3 and <= {MAX_SUBSAMPLE} (the muscles kept in memory for the Spearman ranks), got {k}"
                ),
            ));
        }
        if let Some(k) = raw.pilot.filter(|&k| !(1..=MAX_PILOT).contains(&k)) {
            return Err(Error::setting(
                "montecarlo.pilot",
                format!(
                    "must be >= 1 and <= {MAX_PILOT} (the muscles, run in one block, that set the histogram ranges), got {k}"
                ),
            ));
        }
        let settings = Settings {
            samples: raw.samples.unwrap_or(0),
            seed: raw.seed,
            design,
            policy,
            quantiles,
            bins,
            chunk: raw.chunk,
            subsample: raw.subsample.unwrap_or(100_000),
            pilot: raw.pilot.unwrap_or(1000).max(1),
            sobol: None,
        };

        // distributions
        let mut dims = Vec::new();
        let mut names = Vec::new();
        for (name, v) in &dists {
            let field = format!("distributions.{name}");
            let k = model
                .param_index(name)
                .ok_or_else(|| Error::unknown_param(&field, model.id(), name, params))?;
            let rd: RawDist = v
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| Error::setting(&field, e.message().to_string()))?;
            let mut d = rd.resolve(&field, nominal_params[k])?;
            if policy == Policy::Truncate {
                d = d.truncated(&field, params[k].min, params[k].max)?;
            }
            if let Dist::Fixed { value } = d {
                model
                    .check_param(k, value)
                    .map_err(|r| Error::setting(&field, r))?;
            }
            dims.push((k, d));
            names.push(name.clone());
        }
        let copula = match raw.correlation {
            None => None,
            Some(c) => {
                let mut idx = Vec::new();
                for p in &c.params {
                    let d = names.iter().position(|n| n == p).ok_or_else(|| {
                        Error::setting(
                            "montecarlo.correlation.params",
                            format!("`{p}` has no entry in [distributions]"),
                        )
                    })?;
                    Error::push_once(&mut idx, d, "montecarlo.correlation.params", "", p)?;
                }
                if c.matrix.len() != idx.len() {
                    return Err(Error::setting(
                        "montecarlo.correlation.matrix",
                        format!("has {} rows for {} parameters", c.matrix.len(), idx.len()),
                    ));
                }
                let chol = sample::cholesky(&c.matrix, "montecarlo.correlation.matrix")?;
                Some(Copula { dims: idx, chol })
            }
        };
        let mut settings = settings;
        let mut saltelli = None;
        if let Some(rs) = &raw.sobol {
            let d = dims.len();
            let why = if d == 0 {
                Some("needs at least one uncertain parameter in [distributions]".to_string())
            } else if policy == Policy::Resample {
                Some("cannot use `invalid = \"resample\"`: a redrawn muscle would leave its Saltelli group (use \"truncate\", or \"flag\", which leaves the whole group out)".to_string())
            } else if copula.is_some() {
                Some("needs independent parameters: Sobol' indices of correlated inputs are not defined by this design (remove montecarlo.correlation)".to_string())
            } else if design == Design::Sobol && 2 * d > sobol::MAX_DIMS {
                Some(format!(
                    "Saltelli's design takes 2 x {d} = {} Sobol' dimensions, more than the {} there are direction numbers for: use sampling = \"latin-hypercube\", or fix some parameters",
                    2 * d,
                    sobol::MAX_DIMS
                ))
            } else {
                None
            };
            if let Some(why) = why {
                return Err(Error::setting("montecarlo.sobol", why));
            }
            let confidence = rs.confidence.unwrap_or(0.95);
            if !(confidence > 0.0 && confidence < 1.0) {
                return Err(Error::setting(
                    "montecarlo.sobol.confidence",
                    format!("give a level strictly between 0 and 1, got {confidence}"),
                ));
            }
            let bootstrap = rs.bootstrap.unwrap_or(200);
            if bootstrap == 1 || bootstrap > 100_000 {
                return Err(Error::setting(
                    "montecarlo.sobol.bootstrap",
                    format!("give 0 (no intervals) or 2 ..= 100000 resamples, got {bootstrap}"),
                ));
            }
            let second_order = rs.second_order.unwrap_or(false);
            let sl = sample::Saltelli {
                d,
                second_order,
                base: settings.samples,
            };
            settings.sobol = Some(saltelli::SobolSettings {
                base: settings.samples,
                second_order,
                bootstrap,
                confidence,
            });
            settings.samples = settings
                .samples
                .checked_mul(sl.group() as u64)
                .unwrap_or(u64::MAX);
            saltelli = Some(sl);
        }
        if design == Design::Sobol && raw.sobol.is_none() && dims.len() > sobol::MAX_DIMS {
            return Err(Error::setting(
                "montecarlo.sampling",
                format!(
                    "\"sobol\" has direction numbers for {} parameters, but [distributions] has {}: \
                     use \"latin-hypercube\", or fix some parameters",
                    sobol::MAX_DIMS,
                    dims.len()
                ),
            ));
        }
        let sampler = Sampler {
            model,
            nominal: nominal_params,
            dims,
            copula,
            seed: settings.seed,
            n_total: settings.samples.max(1),
            design,
            policy,
            saltelli,
        };
        let mut s = Study {
            nominal,
            settings,
            param_names: names,
            sampler,
            fingerprint: 0,
            identity: Vec::new(),
        };
        s.refresh();
        Ok(s)
    }

    /// Re-derives the sampler and the fingerprint after a settings change.
    pub fn refresh(&mut self) {
        self.sampler.seed = self.settings.seed;
        self.sampler.n_total = self.settings.samples.max(1);
        if let (Some(sl), Some(so)) = (&mut self.sampler.saltelli, &self.settings.sobol) {
            sl.base = so.base.max(1);
        }
        let (model, length_relative, protocol) = match &self.nominal {
            Nominal::Muscle {
                base,
                protocol,
                length_relative,
            } => (
                format!("{:?}", base.model()),
                *length_relative,
                format!("{protocol:?}"),
            ),
            Nominal::Chain { protocol, .. } => (
                crate::chain::CHAIN_ID.to_string(),
                false,
                format!("{protocol:?}"),
            ),
        };
        // what the run depends on, each part named (for the merge's
        // message on a mismatch); the fingerprint hashes them all
        let st = &self.settings;
        let copula = self.sampler.copula.as_ref().map(|c| (&c.dims, &c.chol));
        let parts = [
            ("model", model),
            (
                "params (nominal muscle)",
                format!("{:?}", self.sampler.nominal),
            ),
            ("distributions", format!("{:?}", self.sampler.dims)),
            ("montecarlo.correlation", format!("{copula:?}")),
            ("protocol.length.relative", format!("{length_relative}")),
            ("protocol", protocol),
            ("montecarlo.quantiles", format!("{:?}", st.quantiles)),
            ("montecarlo.bins", format!("{}", st.bins)),
            ("montecarlo.subsample", format!("{}", st.subsample)),
            ("montecarlo.pilot", format!("{}", st.pilot)),
            ("montecarlo.sobol", format!("{:?}", st.sobol)),
        ];
        let text: Vec<&str> = parts.iter().map(|(_, t)| t.as_str()).collect();
        self.fingerprint = text_hash(&text.join("|"));
        self.identity = parts
            .iter()
            .map(|(name, t)| (name.to_string(), text_hash(t)))
            .collect();
    }

    /// Checks, before any work, that the state `prev` is of this study and
    /// may be resumed on `backend` (`None`: not known yet): the spec (each
    /// part of [`Study::identity`]), then N, the seed, the sampling
    /// ([`Settings::first_difference`]), the backend and the state's index
    /// range, in that order; the error names the first
    /// that differs, with the state's value and this run's.
    pub fn check_resume(&self, prev: &Accum, backend: Option<&str>) -> Result<()> {
        let differs = |field: &str, was: String, now: String| {
            Err(Error::setting(
                "--resume",
                format!(
                    "the state is of another study: `{field}` differs (the state's {was}, this run's {now}); \
                     resume with the spec, seed, samples and backend that wrote it"
                ),
            ))
        };
        let model = self.model().id().to_string();
        if prev.model != model {
            return differs("model", prev.model.clone(), model);
        }
        match identity_difference(
            (&prev.identity, prev.fingerprint),
            (&self.identity, self.fingerprint),
        ) {
            Some(Some(k)) => return differs(k, "spec".into(), "spec".into()),
            Some(None) => {
                return differs(
                    "spec",
                    "study identity".into(),
                    "study identity (another spec or hillbatch version)".into(),
                )
            }
            None => {}
        }
        if self.param_names != prev.params {
            return differs(
                "distributions",
                prev.params.join(","),
                self.param_names.join(","),
            );
        }
        // seed, N, sampling, Sobol' settings, invalid policy
        if let Some((f, was, now)) = prev.settings.first_difference(&self.settings) {
            return differs(f, was, now);
        }
        if let Some(b) = backend {
            if prev.backend != b {
                return Err(Error::setting(
                    "--resume",
                    format!(
                        "the state was written on backend `{}` and this run is on `{b}`: a study's muscles all run on one backend \
                         (resume with --backend {})",
                        prev.backend,
                        prev.backend.split('+').next().unwrap_or("")
                    ),
                ));
            }
        }
        let (lo, hi) = prev.span;
        let n = self.settings.samples;
        let g = self.group();
        if lo > hi || hi > n || lo % g != 0 || hi % g != 0 {
            return differs(
                "shard",
                format!("index range [{lo}, {hi})"),
                format!("study of {n} muscles in groups of {g}"),
            );
        }
        Ok(())
    }

    /// Sets N (and refreshes): in a Sobol' study the base samples, so the
    /// study runs `N·(d + 2)` (or `N·(2d + 2)`) muscles.
    pub fn with_samples(mut self, n: u64) -> Self {
        self.settings.samples = n;
        if let (Some(so), Some(sl)) = (&mut self.settings.sobol, &self.sampler.saltelli) {
            so.base = n;
            self.settings.samples = n.checked_mul(sl.group() as u64).unwrap_or(u64::MAX);
        }
        self.refresh();
        self
    }
    /// Sets the seed (and refreshes).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.settings.seed = seed;
        self.refresh();
        self
    }

    /// The model (a muscle model or the chain).
    pub fn model(&self) -> EngineId {
        self.nominal.model()
    }

    /// Muscles per base sample: the Saltelli group size in a Sobol' study,
    /// else 1. Shards and chunks split the muscles at its multiples.
    pub fn group(&self) -> u64 {
        self.sampler.saltelli.map_or(1, |s| s.group() as u64)
    }

    /// Index range of shard `k` of `n`: [`shard::shard_range`] over the
    /// base samples, in muscles.
    pub fn shard_range(&self, k: u64, n: u64) -> (u64, u64) {
        let g = self.group();
        let (lo, hi) = shard::shard_range(k, n, self.settings.samples / g);
        (lo * g, hi * g)
    }

    /// Checks the settings that the file may leave to the command line.
    pub fn validate(&self) -> Result<()> {
        if self.settings.samples == 0 {
            return Err(Error::setting(
                "montecarlo.samples",
                "missing or 0: give the population size (or --samples N)",
            ));
        }
        if self.settings.samples > 1u64 << 40 {
            return Err(Error::setting(
                "montecarlo.samples",
                format!(
                    "{} samples is more than the limit of 2^40 = {} (the sample indices are kept exactly)",
                    self.settings.samples,
                    1u64 << 40
                ),
            ));
        }
        Ok(())
    }

    /// The population of muscles `lo..lo + m` from their sampled columns,
    /// and the protocol to run them (relative length paths per muscle).
    /// A muscle-model study only (a chain study: [`Study::chain_chunk`]).
    pub fn chunk(&self, cols: &[Vec<f64>], m: usize) -> Result<(Population, Protocol)> {
        let Nominal::Muscle {
            base,
            protocol,
            length_relative,
        } = &self.nominal
        else {
            return Err(Error::setting(
                "model",
                "a gunther2012-chain study has chain populations (Study::chain_chunk)",
            ));
        };
        let model = base.model();
        let info = model.info();
        let mut b = Population::builder(model, m);
        for (k, p) in info.params.iter().enumerate() {
            b = b.set(p.name, self.sampler.nominal[k]);
        }
        for ((k, _), col) in self.sampler.dims.iter().zip(cols) {
            b = b.set_each(info.params[*k].name, col.clone());
        }
        for (slot, c) in info.curve_slots.iter().zip(base.curves()) {
            b = b.curve(slot.name, c.clone());
        }
        if let Some(init) = base.initial_state() {
            b = b.initial_state(init.iter().map(|c| Values::Scalar(c[0])).collect());
        }
        let pop = b.flag_invalid(true).build()?;
        let mut proto = protocol.clone();
        if *length_relative {
            let lref0 = base.reference_lengths()[0];
            let lref = pop.reference_lengths();
            if lref.iter().any(|&l| l != lref0) {
                if let PathSet::Shared(p) = &protocol.length {
                    proto.length = PathSet::PerMuscle(
                        lref.iter()
                            .map(|&l| {
                                crate::spec::scale_path(
                                    p,
                                    if lref0 != 0.0 { l / lref0 } else { 1.0 },
                                )
                            })
                            .collect(),
                    );
                }
            }
        }
        Ok((pop, proto))
    }

    /// A chain study's muscles `lo..lo + m` from their sampled columns: the
    /// population of the valid ones, and for each of the `m` muscles its row
    /// in that population (`None`: an invalid draw, flagged, not run).
    pub fn chain_chunk(
        &self,
        cols: &[Vec<f64>],
        m: usize,
    ) -> Result<(crate::chain::ChainPopulation, Vec<Option<usize>>)> {
        if !matches!(self.nominal, Nominal::Chain { .. }) {
            return Err(Error::setting(
                "model",
                "a muscle-model study has muscle populations (Study::chunk)",
            ));
        }
        let mut rows = Vec::with_capacity(m);
        let mut at = Vec::with_capacity(m);
        for j in 0..m {
            let mut r = [0.0; crate::chain::N_PARAMS];
            r.copy_from_slice(&self.sampler.nominal);
            for ((k, _), col) in self.sampler.dims.iter().zip(cols) {
                r[*k] = col[j];
            }
            if crate::chain::check_row(&r).is_ok() {
                at.push(Some(rows.len()));
                rows.push(r);
            } else {
                at.push(None);
            }
        }
        Ok((crate::chain::ChainPopulation::from_rows(rows), at))
    }
}

impl Nominal {
    /// The model.
    pub fn model(&self) -> EngineId {
        match self {
            Nominal::Muscle { base, .. } => EngineId::Muscle(base.model()),
            Nominal::Chain { .. } => EngineId::Chain,
        }
    }
    /// The nominal muscle's parameters, in the model's table order.
    pub fn params(&self) -> Vec<f64> {
        match self {
            Nominal::Muscle { base, .. } => base.muscle_params(0),
            Nominal::Chain { base, .. } => base.params(0).to_vec(),
        }
    }
}

fn text_hash(text: &str) -> u64 {
    let mut h = 0u64;
    for b in text.bytes() {
        h = sample::splitmix64(h ^ b as u64);
    }
    h
}

/// Everything a (partial) run has gathered; merges exactly with another
/// over a disjoint index range of the same study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Accum {
    /// [`Study::fingerprint`].
    pub fingerprint: u64,
    /// [`Study::identity`].
    pub identity: Vec<(String, u64)>,
    /// The index range `[lo, hi)` this run (or merge) set out to cover;
    /// `ranges` says which parts of it are done (`--resume` runs the rest).
    pub span: (u64, u64),
    /// Settings of the study.
    pub settings: Settings,
    /// Model id.
    pub model: String,
    /// Backend that ran it.
    pub backend: String,
    /// Sampled parameter names.
    pub params: Vec<String>,
    /// Nominal values of the sampled parameters.
    pub nominal: Vec<f64>,
    /// Recorded channel names.
    pub channels: Vec<String>,
    /// Record times \[s\].
    pub times: Vec<f64>,
    /// `traj[c][r]`: moments of channel `c` at record `r`.
    pub traj: Vec<Vec<Moments>>,
    /// `traj_hist[c][r]`.
    pub traj_hist: Vec<Vec<Hist>>,
    /// Moments of each summary ([`SUMMARIES`]).
    pub summary: Vec<Moments>,
    /// Histograms of each summary.
    pub summary_hist: Vec<Hist>,
    /// Moments of each sampled parameter over the valid muscles.
    pub param_moments: Vec<Moments>,
    /// Co-moments of (parameters…, summaries…) over the valid muscles.
    pub co: CoMoments,
    /// Spearman subsample: (index, parameters…, summaries…).
    pub sub: Vec<(u64, Vec<f64>)>,
    /// Index ranges done, `[lo, hi)`.
    pub ranges: Vec<(u64, u64)>,
    /// Muscles that ran to the end.
    pub n_ok: u64,
    /// Muscles flagged invalid (not run).
    pub n_invalid: u64,
    /// Muscles that diverged.
    pub n_diverged: u64,
    /// Redraws (`resample` policy).
    pub redraws: u64,
    /// Order-independent checksum of every sample drawn ([`sample::checksum`]).
    pub checksum: u64,
    /// The Sobol' sums of a `[montecarlo.sobol]` study.
    pub sobol: Option<saltelli::Sums>,
}

impl Accum {
    /// Empty accumulator with histogram edges `(traj_edges[c], summary_edges[s])`.
    pub fn new(
        study: &Study,
        backend: &str,
        channels: Vec<String>,
        times: Vec<f64>,
        traj_edges: &[Vec<(f64, f64)>],
        summary_edges: &[(f64, f64)],
    ) -> Self {
        let bins = study.settings.bins;
        let nrec = times.len();
        let p = study.param_names.len();
        Accum {
            fingerprint: study.fingerprint,
            identity: study.identity.clone(),
            span: (0, study.settings.samples),
            settings: study.settings.clone(),
            model: study.model().id().to_string(),
            backend: backend.to_string(),
            params: study.param_names.clone(),
            nominal: study
                .sampler
                .dims
                .iter()
                .map(|(k, _)| study.sampler.nominal[*k])
                .collect(),
            traj: vec![vec![Moments::default(); nrec]; channels.len()],
            traj_hist: traj_edges
                .iter()
                .map(|ce| ce.iter().map(|&(lo, hi)| Hist::new(lo, hi, bins)).collect())
                .collect(),
            channels,
            times,
            summary: vec![Moments::default(); SUMMARIES.len()],
            summary_hist: summary_edges
                .iter()
                .map(|&(lo, hi)| Hist::new(lo, hi, bins))
                .collect(),
            param_moments: vec![Moments::default(); p],
            co: CoMoments::new(p + SUMMARIES.len()),
            sub: Vec::new(),
            ranges: Vec::new(),
            n_ok: 0,
            n_invalid: 0,
            n_diverged: 0,
            redraws: 0,
            checksum: 0,
            sobol: None,
        }
    }

    /// Muscles done.
    pub fn n_done(&self) -> u64 {
        self.ranges.iter().map(|(a, b)| b - a).sum()
    }

    fn keep_in_subsample(&self, i: u64) -> bool {
        let n = self.settings.samples;
        let target = self.settings.subsample as u64;
        if target >= n {
            return true;
        }
        let h =
            sample::splitmix64(self.settings.seed ^ sample::splitmix64(i ^ 0x5AB5_A3B1_E000_0000));
        (h as f64) < (target as f64 / n as f64) * 18446744073709551616.0
    }

    /// Adds the host-side part of a chunk: counts, summaries, parameters,
    /// co-moments, subsample, checksum, and (when `res` carries them) the
    /// trajectories.
    pub fn add_chunk(&mut self, lo: u64, cols: &[Vec<f64>], redraws: u64, res: &Results) {
        self.add_block(
            lo,
            cols,
            redraws,
            &res.status,
            &res.summary,
            res.trajectories.as_ref(),
        );
    }

    /// As [`Accum::add_chunk`], from the parts of a result of either engine.
    fn add_block(
        &mut self,
        lo: u64,
        cols: &[Vec<f64>],
        redraws: u64,
        status: &[Status],
        sm: &crate::results::Summary,
        trajectories: Option<&crate::results::Trajectories>,
    ) {
        let m = status.len();
        let ok: Vec<bool> = status.iter().map(|s| *s == Status::Ok).collect();
        for s in status {
            match s {
                Status::Ok => self.n_ok += 1,
                Status::InvalidInput => self.n_invalid += 1,
                Status::Diverged { .. } => self.n_diverged += 1,
            }
        }
        self.redraws += redraws;
        self.checksum = self.checksum.wrapping_add(sample::checksum(lo, cols));
        self.push_range(lo, lo + m as u64);
        let sums = summary_columns(sm);
        for (s, v) in sums.iter().enumerate() {
            let it = v.iter().zip(&ok).filter(|(_, &k)| k).map(|(x, _)| *x);
            self.summary[s].merge(&Moments::of(it.clone()));
            for x in it {
                self.summary_hist[s].add(x);
            }
        }
        for (d, c) in cols.iter().enumerate() {
            self.param_moments[d].merge(&Moments::of(
                c.iter().zip(&ok).filter(|(_, &k)| k).map(|(x, _)| *x),
            ));
        }
        let all: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).chain(sums).collect();
        self.co.merge(&CoMoments::of(&all, &ok));
        let last = self.sub.last().map(|x| x.0);
        for j in 0..m {
            let i = lo + j as u64;
            if ok[j] && self.keep_in_subsample(i) {
                self.sub.push((i, all.iter().map(|c| c[j]).collect()));
            }
        }
        if last.is_some_and(|l| l > lo) {
            // a resumed gap before indices already kept: keep the order
            self.sub.sort_by_key(|(i, _)| *i);
        }
        if let Some(so) = &mut self.sobol {
            let nrec = self.times.len();
            let traj = trajectories.map(|t| &t.data);
            so.add(lo, &ok, &|q, k| {
                if q < sums.len() {
                    sums[q][k]
                } else {
                    let (c, r) = ((q - sums.len()) / nrec, (q - sums.len()) % nrec);
                    traj.map_or(f64::NAN, |d| d[c][r * m + k])
                }
            });
        }
        if let Some(t) = trajectories {
            let nrec = t.times.len();
            for c in 0..t.channels.len() {
                for r in 0..nrec {
                    let row = &t.data[c][r * m..(r + 1) * m];
                    let it = row.iter().zip(&ok).filter(|(_, &k)| k).map(|(x, _)| *x);
                    self.traj[c][r].merge(&Moments::of(it.clone()));
                    let h = &mut self.traj_hist[c][r];
                    for x in it {
                        h.add(x);
                    }
                }
            }
        }
    }

    /// Adds device-reduced rows (row = record × n_channels + channel).
    pub fn add_rows(&mut self, rows: &crate::backend::gpu_reduce::RowPartials) {
        let nch = self.channels.len();
        for (row, (mo, h)) in rows.moments.iter().zip(&rows.hist).enumerate() {
            let (r, c) = (row / nch, row % nch);
            self.traj[c][r].merge(mo);
            for (a, b) in self.traj_hist[c][r].counts.iter_mut().zip(h) {
                *a += b;
            }
        }
    }

    /// Records that `[lo, hi)` is done, joining it to a range it touches.
    fn push_range(&mut self, lo: u64, hi: u64) {
        if lo == hi {
            return;
        }
        match self.ranges.last_mut() {
            Some(last) if last.1 == lo => last.1 = hi,
            _ => self.ranges.push((lo, hi)),
        }
    }

    /// Index ranges of `span` not done yet, in order.
    pub fn missing(&self) -> Vec<(u64, u64)> {
        let mut done = self.ranges.clone();
        done.sort();
        let (mut at, end) = self.span;
        let mut out = Vec::new();
        for (a, b) in done {
            if b <= at || a >= end {
                continue;
            }
            if a > at {
                out.push((at, a));
            }
            at = at.max(b);
        }
        if at < end {
            out.push((at, end));
        }
        out
    }

    /// Why `o` is not a part of the same study as `self` (`None` if it is):
    /// names the first field that differs, with both values where short.
    pub fn differs(&self, o: &Accum) -> Option<String> {
        let pair = |f: &str, x: String, y: String| Some(format!("`{f}` differs ({x} vs {y})"));
        if let Some((f, x, y)) = self.settings.first_difference(&o.settings) {
            return pair(f, x, y);
        }
        if self.model != o.model {
            return pair("model", self.model.clone(), o.model.clone());
        }
        if self.params != o.params {
            return pair("distributions", self.params.join(","), o.params.join(","));
        }
        if self.channels != o.channels {
            return pair(
                "protocol.record.channels",
                self.channels.join(","),
                o.channels.join(","),
            );
        }
        match identity_difference(
            (&self.identity, self.fingerprint),
            (&o.identity, o.fingerprint),
        ) {
            Some(Some(k)) => return Some(format!("`{k}` differs (another spec)")),
            Some(None) => {
                return Some(
                    "the study's identity differs (another spec or hillbatch version)".into(),
                )
            }
            None => {}
        }
        if self.times != o.times {
            return Some("`protocol.record` times differ".into());
        }
        None
    }

    /// Merges another accumulator of the same study over disjoint indices.
    pub fn merge(&mut self, o: &Accum) -> Result<()> {
        if let Some(why) = self.differs(o) {
            return Err(Error::setting(
                "merge",
                format!("the results come from different studies: {why}"),
            ));
        }
        let mut mine = self.ranges.clone();
        mine.sort();
        for &(a, b) in &o.ranges {
            // the first of mine ending after a
            let k = mine.partition_point(|&(_, d)| d <= a);
            if let Some(&(c, d)) = mine.get(k).filter(|&&(c, _)| c < b) {
                return Err(Error::setting(
                    "merge",
                    format!(
                        "index ranges overlap: [{a}, {b}) and [{c}, {d}) (the same shard twice?)"
                    ),
                ));
            }
        }
        for c in 0..self.traj.len() {
            for r in 0..self.traj[c].len() {
                self.traj[c][r].merge(&o.traj[c][r]);
                self.traj_hist[c][r].merge(&o.traj_hist[c][r])?;
            }
        }
        for s in 0..self.summary.len() {
            self.summary[s].merge(&o.summary[s]);
            self.summary_hist[s].merge(&o.summary_hist[s])?;
        }
        for d in 0..self.param_moments.len() {
            self.param_moments[d].merge(&o.param_moments[d]);
        }
        match (&mut self.sobol, &o.sobol) {
            (Some(a), Some(b)) => a.merge(b)?,
            (None, None) => {}
            _ => {
                return Err(Error::setting(
                    "merge",
                    "one state has Sobol' sums and the other not (another study)",
                ))
            }
        }
        self.co.merge(&o.co);
        // both are sorted by index: a linear merge
        let mine = std::mem::take(&mut self.sub);
        let mut merged = Vec::with_capacity(mine.len() + o.sub.len());
        let (mut x, mut y) = (mine.into_iter().peekable(), o.sub.iter().peekable());
        loop {
            let take_x = match (x.peek(), y.peek()) {
                (Some(a), Some(b)) => a.0 <= b.0,
                (Some(_), None) => true,
                (None, Some(_)) => false,
                (None, None) => break,
            };
            if take_x {
                merged.extend(x.next());
            } else {
                merged.extend(y.next().cloned());
            }
        }
        self.sub = merged;
        let mut all: Vec<(u64, u64)> = self
            .ranges
            .drain(..)
            .chain(o.ranges.iter().copied())
            .collect();
        all.sort();
        for (a, b) in all {
            self.push_range(a, b);
        }
        self.span = (self.span.0.min(o.span.0), self.span.1.max(o.span.1));
        self.n_ok = self.n_ok.saturating_add(o.n_ok);
        self.n_invalid = self.n_invalid.saturating_add(o.n_invalid);
        self.n_diverged = self.n_diverged.saturating_add(o.n_diverged);
        self.redraws = self.redraws.saturating_add(o.redraws);
        self.checksum = self.checksum.wrapping_add(o.checksum);
        if self.backend != o.backend {
            self.backend = format!("{}+{}", self.backend, o.backend);
        }
        Ok(())
    }
}

/// How to run a study.
pub enum Engine {
    /// A CPU (or any) backend: trajectories come back per chunk and are
    /// reduced on the host.
    Host(Box<dyn Backend>),
    /// The gpu backend with device-side reduction.
    Gpu(Box<GpuReducer>),
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Engine({})", self.name())
    }
}

impl Engine {
    /// Backend name.
    pub fn name(&self) -> &'static str {
        match self {
            Engine::Host(b) => b.name(),
            Engine::Gpu(_) => "gpu",
        }
    }
    /// Opens an engine for a backend kind (gpu → device reduction).
    pub fn open(kind: crate::BackendKind) -> Result<(Engine, String)> {
        Ok(Engine::from_opened(crate::backend::open(kind)?))
    }
    /// The engine on what [`crate::backend::open`] opened: its GPU context
    /// (device reduction), else its CPU backend; and why it was chosen.
    pub fn from_opened(o: crate::backend::Opened) -> (Engine, String) {
        match o.gpu {
            Some(ctx) => {
                let g = crate::backend::gpu::GpuBackend::with_context(ctx);
                (Engine::Gpu(Box::new(GpuReducer::new(g))), o.why)
            }
            None => (Engine::Host(o.backend), o.why),
        }
    }
}

/// What one block of muscles gave: status, summaries, host trajectories,
/// and the device-reduced rows (muscle models on the gpu engine).
struct Block {
    status: Vec<Status>,
    summary: crate::results::Summary,
    trajectories: Option<crate::results::Trajectories>,
    rows: Option<crate::backend::gpu_reduce::RowPartials>,
}

impl Block {
    fn of(r: Results, rows: Option<crate::backend::gpu_reduce::RowPartials>) -> Block {
        Block {
            status: r.status,
            summary: r.summary,
            trajectories: r.trajectories,
            rows,
        }
    }
}

/// Device reduction inputs: shifts, histogram edges, bins.
type DeviceReduce<'a> = (&'a [f32], &'a [[f32; 2]], usize);

/// Runs the `m` muscles of the sampled columns `cols` on the engine; with
/// `device`, a muscle study on the gpu engine reduces its trajectories there.
fn run_block(
    study: &Study,
    engine: &mut Engine,
    cols: &[Vec<f64>],
    m: usize,
    device: Option<DeviceReduce>,
) -> Result<Block> {
    if let Nominal::Chain { protocol, .. } = &study.nominal {
        return run_chain_block(study, protocol, engine, cols, m);
    }
    let (pop, proto) = study.chunk(cols, m)?;
    Ok(match (engine, device) {
        (Engine::Host(b), _) => Block::of(b.run(&pop, &proto)?, None),
        (Engine::Gpu(g), Some((shifts, edges, bins))) => {
            let (res, rows) = g.run_chunk(&pop, &proto, shifts, edges, bins)?;
            Block::of(res, Some(rows))
        }
        (Engine::Gpu(g), None) => Block::of(g.backend_mut().run(&pop, &proto)?, None),
    })
}

/// A chain study's block: the valid draws run on the engine's CPU kind or
/// its GPU context (trajectories reduced on the host); invalid draws are
/// flagged, with zero summaries and trajectories, as the muscle engine does.
fn run_chain_block(
    study: &Study,
    proto: &crate::chain::ChainProtocol,
    engine: &mut Engine,
    cols: &[Vec<f64>],
    m: usize,
) -> Result<Block> {
    use crate::BackendKind;
    let (pop, at) = study.chain_chunk(cols, m)?;
    // families were expanded when the study was read
    let names = proto.channels.clone();
    let times: Vec<f64> = (0..proto.n_records())
        .map(|r| (r as u64 * proto.every as u64) as f64 * proto.dt)
        .collect();
    let mut summary = crate::results::Summary::zeros(m, 2);
    let mut status = vec![Status::InvalidInput; m];
    let mut data = vec![vec![0.0; times.len() * m]; names.len()];
    if !pop.is_empty() {
        let r = match engine {
            Engine::Host(b) => {
                let cb = match b.name() {
                    "cpu-f64" => BackendKind::CpuF64,
                    "cpu-f32" => BackendKind::CpuF32,
                    other => {
                        return Err(Error::setting(
                            "backend",
                            format!(
                            "a gunther2012-chain study runs on cpu-f64, cpu-f32 or the gpu engine \
                                 (Engine::open), not on a host `{other}` backend"
                        ),
                        ))
                    }
                };
                crate::chain::run_on(&pop, proto, cb, None)?
            }
            Engine::Gpu(g) => {
                let ctx = g.backend_mut().context().clone();
                crate::chain::run_on(&pop, proto, BackendKind::Gpu, Some(&ctx))?
            }
        };
        let n = r.n;
        for (j, a) in at.iter().enumerate() {
            let Some(i) = *a else { continue };
            status[j] = r.status[i];
            for ((_, to), (_, from)) in summary.scalars_mut().into_iter().zip(r.summary.scalars()) {
                to[j] = from[i];
            }
            for q in 0..2 {
                summary.final_state[q][j] = r.summary.final_state[q][i];
            }
            if let Some(t) = &r.trajectories {
                for (c, col) in data.iter_mut().enumerate() {
                    for k in 0..times.len() {
                        col[k * m + j] = t.data[c][k * n + i];
                    }
                }
            }
        }
    }
    let trajectories = (!names.is_empty()).then_some(crate::results::Trajectories {
        channels: names,
        times,
        data,
    });
    Ok(Block {
        status,
        summary,
        trajectories,
        rows: None,
    })
}

/// Options of [`run`].
pub struct RunOptions<'a> {
    /// Global index range `[lo, hi)` to run (a shard; default all).
    pub range: Option<(u64, u64)>,
    /// Set to stop after the current chunk (Ctrl-C).
    pub stop: Option<&'a AtomicBool>,
    /// Progress `(muscles done in this range, range size)`.
    pub progress: &'a (dyn Fn(u64, u64) + Sync),
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        RunOptions {
            range: None,
            stop: None,
            progress: &|_, _| {},
        }
    }
}

/// Default upper bound on the chunk of host engines: 64 MiB of f64 trajectories.
fn host_chunk(rows: usize) -> usize {
    ((64usize << 20) / (8 * rows.max(1))).clamp(1024, 65536)
}

/// Seconds of work a chunk aims at when `[montecarlo] chunk` is not given:
/// a stop request (Ctrl-C) acts within about this time, and the progress
/// bar moves at least this often.
pub const CHUNK_SECONDS: f64 = 1.0;

/// Smallest time-sized chunk (fewer muscles per dispatch cost more than they gain).
const MIN_CHUNK: usize = 256;

/// The next time-sized chunk: `rate` muscles/s × [`CHUNK_SECONDS`], at most
/// 4 × the last one and at most `cap`.
fn timed_chunk(rate: f64, last: usize, cap: usize) -> usize {
    let want = if rate.is_finite() && rate > 0.0 {
        (rate * CHUNK_SECONDS) as usize
    } else {
        MIN_CHUNK
    };
    want.min(last.saturating_mul(4))
        .clamp(MIN_CHUNK.min(cap), cap.max(1))
}

/// Runs a study over `opts.range` (default all N muscles) and returns its
/// statistics. The pilot (muscles `0..pilot`, whatever the range) sets the
/// histogram edges and the shifts of the device sums. Without `[montecarlo]
/// chunk`, chunks are sized by time (about [`CHUNK_SECONDS`] of work each,
/// measured on the pilot and on every chunk), so `opts.stop` acts within
/// seconds on every backend.
pub fn run(study: &Study, engine: &mut Engine, opts: &RunOptions) -> Result<Accum> {
    run_from(study, engine, opts, None)
}

/// Continues a stopped (or partly merged) study from its state `prev`: runs
/// the index ranges of `prev.span` that `prev.ranges` lacks, on the same
/// backend, and returns the completed accumulator (counts and quantiles
/// equal an uninterrupted run's, moments up to round-off). `opts.range` is
/// ignored: the state says what is left.
pub fn resume(study: &Study, engine: &mut Engine, opts: &RunOptions, prev: Accum) -> Result<Accum> {
    run_from(study, engine, opts, Some(prev))
}

fn run_from(
    study: &Study,
    engine: &mut Engine,
    opts: &RunOptions,
    prev: Option<Accum>,
) -> Result<Accum> {
    study.validate()?;
    if let Some(p) = &prev {
        study.check_resume(p, Some(engine.name()))?;
    }
    let n = study.settings.samples;
    let (lo, hi) = match &prev {
        Some(p) => p.span,
        None => opts.range.unwrap_or((0, n)),
    };
    if lo > hi || hi > n {
        return Err(Error::setting(
            "shard",
            format!("index range [{lo}, {hi}) is not inside [0, {n})"),
        ));
    }
    let group = study.group();
    if lo % group != 0 || hi % group != 0 {
        return Err(Error::setting(
            "shard",
            format!(
                "index range [{lo}, {hi}) splits a Saltelli group of {group} muscles: \
                 a Sobol' study's ranges start and end at multiples of {group} (Study::shard_range)"
            ),
        ));
    }
    // a Sobol' study needs every muscle's trajectories on the host
    let sobol = study.settings.sobol.is_some();
    // pilot: histogram edges and shifts
    let np = (study.settings.pilot as u64).min(n) as usize;
    let (pcols, _) = study.sampler.block(0, np as u64);
    let t_pilot = std::time::Instant::now();
    let pres = run_block(study, engine, &pcols, np, None)?;
    let pilot_rate = np as f64 / t_pilot.elapsed().as_secs_f64().max(1e-6);
    let ok: Vec<bool> = pres.status.iter().map(|s| *s == Status::Ok).collect();
    let range_of = |v: &[f64]| {
        let m = Moments::of(
            v.iter()
                .zip(ok.iter().cycle())
                .filter(|(_, &k)| k)
                .map(|(x, _)| *x)
                .filter(|x| x.is_finite()),
        );
        (m, stats::nice_edges(m.min, m.max))
    };
    let (channels, times, traj_edges, shifts) = match &pres.trajectories {
        Some(t) => {
            let nrec = t.times.len();
            let mut edges = Vec::new();
            let mut shifts = vec![0.0f32; nrec * t.channels.len()];
            for c in 0..t.channels.len() {
                let mut ce = Vec::with_capacity(nrec);
                for r in 0..nrec {
                    let (m, e) = range_of(&t.data[c][r * np..(r + 1) * np]);
                    ce.push(e);
                    shifts[r * t.channels.len() + c] = if m.n > 0 { m.mean as f32 } else { 0.0 };
                }
                edges.push(ce);
            }
            (t.channels.clone(), t.times.clone(), edges, shifts)
        }
        None => (vec![], vec![], vec![], vec![]),
    };
    let sm = &pres.summary;
    let summary_edges: Vec<(f64, f64)> =
        summary_columns(sm).iter().map(|v| range_of(v).1).collect();
    let mut acc = Accum::new(
        study,
        engine.name(),
        channels.clone(),
        times.clone(),
        &traj_edges,
        &summary_edges,
    );
    let bins = study.settings.bins;
    let nch = channels.len();
    let gpu_edges: Vec<[f32; 2]> = (0..times.len() * nch)
        .map(|row| {
            let (a, b) = traj_edges[row % nch][row / nch];
            [a as f32, (bins as f64 / (b - a)) as f32]
        })
        .collect();
    if let Some(so) = &study.settings.sobol {
        // per quantity: the pilot's mean (the shift) and its largest
        // deviation from it (the grid's scale; a channel's records are
        // floored at 2^-20 of the channel's largest, the summaries at 2^-40
        // of their mean, so a record where the pilot barely varies keeps
        // headroom)
        let pm = |v: &[f64]| {
            let m = range_of(v).0;
            if m.n > 0 {
                (m.mean, (m.max - m.mean).max(m.mean - m.min))
            } else {
                (0.0, 0.0)
            }
        };
        let mut shift = Vec::new();
        let mut exps = Vec::new();
        for v in summary_columns(sm) {
            let (mean, dev) = pm(v);
            shift.push(mean);
            exps.push(saltelli::scale_exp(dev, mean.abs() * 2f64.powi(-40)));
        }
        if let Some(t) = &pres.trajectories {
            for c in 0..t.channels.len() {
                let rows: Vec<(f64, f64)> = (0..t.times.len())
                    .map(|r| pm(&t.data[c][r * np..(r + 1) * np]))
                    .collect();
                let top = rows.iter().fold(0.0f64, |a, r| a.max(r.1));
                for (mean, dev) in rows {
                    shift.push(mean);
                    exps.push(saltelli::scale_exp(dev, top * 2f64.powi(-20)));
                }
            }
        }
        acc.sobol = Some(saltelli::Sums::new(
            study.param_names.len(),
            so.second_order,
            study.settings.seed,
            shift,
            exps,
        ));
    }
    acc.span = (lo, hi);
    let todo = match prev {
        Some(p) => {
            if let Some(why) = acc.differs(&p) {
                return Err(Error::setting(
                    "--resume",
                    format!("the state is of another study: {why}"),
                ));
            }
            let edges = |a: &Accum| -> Vec<(f64, f64)> {
                a.traj_hist
                    .iter()
                    .flatten()
                    .chain(&a.summary_hist)
                    .map(|h| (h.lo, h.hi))
                    .collect()
            };
            if edges(&acc) != edges(&p) {
                return Err(Error::setting(
                    "--resume",
                    format!(
                        "the state was written on backend `{}` (its pilot set other histogram edges than `{}` does): resume with --backend {}",
                        p.backend,
                        engine.name(),
                        p.backend.split('+').next().unwrap_or("")
                    ),
                ));
            }
            acc = p;
            acc.missing()
        }
        None => vec![(lo, hi)],
    };
    let total = hi - lo;
    let done_in_span = |a: &Accum| {
        a.ranges
            .iter()
            .map(|&(x, y)| y.min(hi).saturating_sub(x.max(lo)))
            .sum::<u64>()
    };
    // chunk size: as given, else by time
    let fixed = match (&*engine, &study.nominal, study.settings.chunk) {
        (Engine::Gpu(g), Nominal::Muscle { .. }, c) => {
            let (ppop, pproto) = study.chunk(&pcols, np)?;
            let mut cap = g.max_chunk(&ppop, &pproto)?;
            if sobol {
                cap = cap.min(host_chunk(times.len() * nch));
            }
            c.map(|c| c.min(cap)).ok_or(cap)
        }
        (_, _, Some(c)) => Ok(c),
        (_, _, None) => Err(host_chunk(times.len() * nch)),
    };
    let mut chunk = match fixed {
        Ok(c) => c,
        Err(cap) => timed_chunk(pilot_rate, cap, cap),
    };
    'ranges: for (rlo, rhi) in todo {
        let mut at = rlo;
        while at < rhi {
            if opts.stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                break 'ranges;
            }
            let step = (chunk as u64 / group).max(1) * group;
            let end = (at + step).min(rhi);
            let m = (end - at) as usize;
            let t0 = std::time::Instant::now();
            let (cols, redraws) = study.sampler.block(at, end);
            let device = (!sobol).then_some((&shifts[..], &gpu_edges[..], bins));
            let b = run_block(study, engine, &cols, m, device)?;
            acc.add_block(
                at,
                &cols,
                redraws,
                &b.status,
                &b.summary,
                b.trajectories.as_ref(),
            );
            if let Some(rows) = &b.rows {
                acc.add_rows(rows);
            }
            if let Err(cap) = fixed {
                let rate = m as f64 / t0.elapsed().as_secs_f64().max(1e-6);
                chunk = timed_chunk(rate, chunk, cap);
            }
            at = end;
            (opts.progress)(done_in_span(&acc), total);
        }
    }
    Ok(acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_columns_take_each_summary_by_its_name() {
        let mut s = crate::results::Summary::zeros(1, 0);
        s.peak_force[0] = 1.0;
        s.time_of_peak[0] = 2.0;
        s.final_force[0] = 3.0;
        s.impulse[0] = 4.0;
        let got: Vec<f64> = summary_columns(&s).iter().map(|c| c[0]).collect();
        // SUMMARIES: peak_force, time_of_peak, impulse, final_force
        assert_eq!(
            SUMMARIES,
            ["peak_force", "time_of_peak", "impulse", "final_force"]
        );
        assert_eq!(got, [1.0, 2.0, 4.0, 3.0]);
    }
}
