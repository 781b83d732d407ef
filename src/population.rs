//! A population: N muscles of one model, structure-of-arrays parameters and
//! optional initial states, validated on construction.

use crate::curves::validate_points;
use crate::error::{Error, Result};
use crate::model::{LoadCurve, ModelId, MAX_STATE};
use rand::{Rng, SeedableRng};

/// Values of one field across the population.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Every muscle has this value.
    Scalar(f64),
    /// Muscle `i` has `values[i]` (length = population size).
    PerMuscle(Vec<f64>),
}

/// N muscles of one model. Parameters are stored structure-of-arrays in
/// SI units: `params()[k][i]` is parameter `k` (in the order of
/// [`crate::model::ModelInfo::params`]) of muscle `i`.
///
/// ```
/// use hillbatch::{ModelId, Population};
/// let pop = Population::builder(ModelId::Martins1998, 3)
///     .set("F0", 1500.0)           // N
///     .set_each("L0", vec![0.09, 0.10, 0.11]) // m
///     .build()
///     .unwrap();
/// assert_eq!(pop.len(), 3);
/// assert_eq!(pop.param("F0").unwrap()[2], 1500.0);
/// ```
#[derive(Debug, Clone)]
pub struct Population {
    model: ModelId,
    n: usize,
    params: Vec<Vec<f64>>,
    init: Option<Vec<Vec<f64>>>,
    curves: Vec<LoadCurve>,
    invalid: Vec<(usize, String)>,
    names: Option<Vec<String>>,
}

/// Builds a [`Population`]; see [`Population::builder`].
#[derive(Debug)]
pub struct PopulationBuilder {
    model: ModelId,
    n: usize,
    params: Vec<Values>,
    init: Option<Vec<Values>>,
    curves: Vec<LoadCurve>,
    spread: Option<(f64, u64)>,
    errors: Vec<Error>,
    flag_invalid: bool,
    names: Option<Vec<String>>,
}

impl PopulationBuilder {
    /// Applies a named preset (sets several parameters).
    pub fn preset(mut self, name: &str) -> Self {
        match self.model.info().preset(name) {
            Ok(p) => {
                for (k, v) in p.values {
                    self = self.set(k, *v);
                }
            }
            Err(e) => self.errors.push(e),
        }
        self
    }
    /// Sets a parameter to the same value for every muscle.
    pub fn set(self, name: &str, value: f64) -> Self {
        self.values(name, Values::Scalar(value))
    }
    /// Sets a parameter muscle by muscle.
    pub fn set_each(self, name: &str, values: Vec<f64>) -> Self {
        self.values(name, Values::PerMuscle(values))
    }
    /// Sets a parameter.
    pub fn values(mut self, name: &str, v: Values) -> Self {
        match self
            .model
            .info()
            .param_index_for(format!("params.{name}"), name)
        {
            Ok(k) => self.params[k] = v,
            Err(e) => self.errors.push(e),
        }
        self
    }
    /// Gives the public initial state of every muscle, one `Values` per state
    /// (see [`crate::model::ModelInfo::states`]); without it each model starts
    /// from its default (e.g. isometric equilibrium).
    pub fn initial_state(mut self, states: Vec<Values>) -> Self {
        let ns = self.model.info().states.len();
        if states.len() != ns {
            self.errors.push(Error::setting(
                "initial_state",
                format!(
                    "model `{}` has {ns} states, {} were given",
                    self.model,
                    states.len()
                ),
            ));
        } else {
            self.init = Some(states);
        }
        self
    }
    /// Sets a load-curve slot (LS-DYNA's `sv`, `tl`, `tv`, `fpe`).
    pub fn curve(mut self, name: &str, c: LoadCurve) -> Self {
        let info = self.model.info();
        match info.curve_slots.iter().position(|s| s.name == name) {
            Some(k) => self.curves[k] = c,
            None => {
                let known: Vec<&str> = info.curve_slots.iter().map(|s| s.name).collect();
                self.errors.push(Error::unknown_name(
                    format!("curves.{name}"),
                    info.id,
                    ("load curve", name),
                    &known,
                ))
            }
        }
        self
    }
    /// Multiplies every parameter of every muscle by an independent uniform
    /// factor in `[1 − fraction, 1 + fraction]` (seeded; W1's ±20 % spread).
    pub fn spread(mut self, fraction: f64, seed: u64) -> Self {
        self.spread = Some((fraction, seed));
        self
    }
    /// Instead of failing on a muscle whose parameters or initial state are
    /// invalid, keep it in the population, flagged: it is not simulated (it
    /// runs with the model's defaults) and its status in the results is
    /// [`crate::Status::InvalidInput`] with zero summaries. Population-wide
    /// errors (size, curves, unknown names) still fail.
    pub fn flag_invalid(mut self, yes: bool) -> Self {
        self.flag_invalid = yes;
        self
    }
    /// Names the muscles (one per muscle, e.g. from an imported model);
    /// outputs carry them. Unnamed muscles are `muscle_<i>`.
    pub fn names(mut self, names: Vec<String>) -> Self {
        self.names = Some(names);
        self
    }
    /// Validates and builds.
    pub fn build(self) -> Result<Population> {
        if let Some(e) = self.errors.into_iter().next() {
            return Err(e);
        }
        let n = self.n;
        if n == 0 {
            return Err(Error::EmptyPopulation);
        }
        let info = self.model.info();
        let expand = |name: &str, v: &Values| -> Result<Vec<f64>> {
            match v {
                Values::Scalar(x) => Ok(vec![*x; n]),
                Values::PerMuscle(xs) if xs.len() == n => Ok(xs.clone()),
                Values::PerMuscle(xs) => Err(Error::setting(
                    name.to_string(),
                    format!("has {} values but the population has {n} muscles", xs.len()),
                )),
            }
        };
        let mut params = Vec::with_capacity(info.params.len());
        for (spec, v) in info.params.iter().zip(&self.params) {
            params.push(expand(&format!("params.{}", spec.name), v)?);
        }
        if let Some((frac, seed)) = self.spread {
            if !(0.0..1.0).contains(&frac) {
                return Err(Error::setting(
                    "spread",
                    format!("must lie in [0, 1), got {frac}"),
                ));
            }
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            for i in 0..n {
                for col in params.iter_mut() {
                    col[i] *= 1.0 + frac * (2.0 * rng.random::<f64>() - 1.0);
                }
            }
        }
        let init = match &self.init {
            None => None,
            Some(vs) => {
                let mut cols = Vec::new();
                for (q, v) in info.states.iter().zip(vs) {
                    cols.push(expand(&format!("initial_state.{}", q.name), v)?);
                }
                Some(cols)
            }
        };
        let mut pop = Population {
            model: self.model,
            n,
            params,
            init,
            curves: self.curves,
            invalid: Vec::new(),
            names: None,
        };
        if let Some(names) = self.names {
            pop.set_names(names)?;
        }
        if self.flag_invalid {
            // flag each bad muscle and give it runnable defaults
            let defaults = info.defaults();
            for i in 0..n {
                if let Err(e) = pop.validate_muscle(i) {
                    for (k, col) in pop.params.iter_mut().enumerate() {
                        col[i] = defaults[k];
                    }
                    if let Some(cols) = pop.init.as_mut() {
                        for col in cols.iter_mut() {
                            col[i] = 0.0;
                        }
                    }
                    pop.invalid.push((i, e.to_string()));
                }
            }
            if pop.init.is_some() && !pop.invalid.is_empty() {
                // a zero initial state may not be valid for the model: re-check
                pop.validate()?;
            }
            pop.validate_curves()?;
        } else {
            pop.validate()?;
        }
        Ok(pop)
    }
}

impl Population {
    /// The muscles' names, if they were given ([`PopulationBuilder::names`]).
    pub fn names(&self) -> Option<&[String]> {
        self.names.as_deref()
    }
    /// Muscle `i`'s name: the given one, else `muscle_<i>`.
    pub fn name(&self, i: usize) -> String {
        muscle_name(self.names.as_deref(), i)
    }
    /// Sets the muscles' names (exactly one per muscle, unique, not empty).
    pub fn set_names(&mut self, names: Vec<String>) -> Result<()> {
        if names.len() != self.n {
            return Err(Error::setting(
                "names",
                format!("{} names for {} muscles", names.len(), self.n),
            ));
        }
        for (i, n) in names.iter().enumerate() {
            if n.trim().is_empty() {
                return Err(Error::field(i, "name", "is empty"));
            }
            if let Some(j) = names[..i].iter().position(|m| m == n) {
                return Err(Error::field(
                    i,
                    "name",
                    format!("`{n}` is also muscle {j}'s name"),
                ));
            }
        }
        self.names = Some(names);
        Ok(())
    }
    /// Starts a population of `n` muscles of `model` with default parameters.
    pub fn builder(model: ModelId, n: usize) -> PopulationBuilder {
        let info = model.info();
        PopulationBuilder {
            model,
            n,
            params: info
                .params
                .iter()
                .map(|p| Values::Scalar(p.default))
                .collect(),
            init: None,
            curves: info.curve_slots.iter().map(|s| s.default_curve()).collect(),
            spread: None,
            errors: Vec::new(),
            flag_invalid: false,
            names: None,
        }
    }

    /// The model.
    pub fn model(&self) -> ModelId {
        self.model
    }
    /// Number of muscles.
    pub fn len(&self) -> usize {
        self.n
    }
    /// True when empty (never, for a built population).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// All parameters, `[param][muscle]`, SI units.
    pub fn params(&self) -> &[Vec<f64>] {
        &self.params
    }
    /// One parameter column by name.
    pub fn param(&self, name: &str) -> Option<&[f64]> {
        self.model
            .info()
            .param_index(name)
            .map(|k| self.params[k].as_slice())
    }
    /// Parameters of muscle `i`, in storage order.
    pub fn muscle_params(&self, i: usize) -> Vec<f64> {
        self.params.iter().map(|c| c[i]).collect()
    }
    /// Reference length \[m\] of every muscle (see [`crate::model::Model::reference_length`]).
    pub fn reference_lengths(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| self.model.reference_length(&self.muscle_params(i)))
            .collect()
    }
    /// The given initial states, `[state][muscle]`, if any.
    pub fn initial_state(&self) -> Option<&[Vec<f64>]> {
        self.init.as_deref()
    }
    /// Public initial state of muscle `i`, padded to `MAX_STATE`.
    pub fn muscle_init(&self, i: usize) -> Option<[f64; MAX_STATE]> {
        self.init.as_ref().map(|cols| {
            let mut s = [0.0; MAX_STATE];
            for (k, c) in cols.iter().enumerate() {
                s[k] = c[i];
            }
            s
        })
    }
    /// Muscles flagged as invalid input (see [`PopulationBuilder::flag_invalid`]):
    /// index and the reason, which names the field.
    pub fn invalid(&self) -> &[(usize, String)] {
        &self.invalid
    }
    /// Load curves, in the model's slot order.
    pub fn curves(&self) -> &[LoadCurve] {
        &self.curves
    }

    /// Checks every field of every muscle; the error names the first bad
    /// muscle and field.
    pub fn validate(&self) -> Result<()> {
        for i in 0..self.n {
            self.validate_muscle(i)?;
        }
        self.validate_curves()
    }

    /// Checks muscle `i` only.
    pub fn validate_muscle(&self, i: usize) -> Result<()> {
        let info = self.model.info();
        for (k, col) in self.params.iter().enumerate() {
            info.check_param(k, col[i])
                .map_err(|r| Error::field(i, info.params[k].name, r))?;
        }
        let p = self.muscle_params(i);
        crate::with_model!(self.model, M => <M as crate::model::Model>::check(&p))
            .map_err(|(f, r)| Error::field(i, f, r))?;
        if let Some(cols) = &self.init {
            for (q, c) in info.states.iter().zip(cols) {
                if !c[i].is_finite() {
                    return Err(Error::field(
                        i,
                        format!("initial_state.{}", q.name),
                        format!("must be finite, got {}", c[i]),
                    ));
                }
                if c[i] < q.min || c[i] > q.max {
                    return Err(Error::field(
                        i,
                        format!("initial_state.{}", q.name),
                        format!(
                            "must lie in [{}, {}] {}, got {}",
                            q.min, q.max, q.unit, c[i]
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn validate_curves(&self) -> Result<()> {
        let info = self.model.info();
        for (slot, c) in info.curve_slots.iter().zip(&self.curves) {
            match c {
                LoadCurve::Constant(v) if !v.is_finite() => {
                    return Err(Error::InvalidCurve {
                        name: slot.name.into(),
                        reason: format!("constant must be finite, got {v}"),
                    })
                }
                LoadCurve::Constant(_) => {}
                LoadCurve::Named(n) if !slot.allows_named.contains(&n.as_str()) => {
                    return Err(Error::InvalidCurve {
                        name: slot.name.into(),
                        reason: format!(
                            "`{n}` is not a form this curve takes (give a number, a table{})",
                            slot.allows_named
                                .iter()
                                .map(|s| format!(", or \"{s}\""))
                                .collect::<String>()
                        ),
                    })
                }
                LoadCurve::Named(_) => {}
                LoadCurve::Table { x, y } => validate_points(slot.name, x, y)?,
            }
        }
        Ok(())
    }
}

/// Muscle `i`'s name from an optional name list: the name, else `muscle_<i>`.
pub fn muscle_name(names: Option<&[String]>, i: usize) -> String {
    match names.and_then(|n| n.get(i)) {
        Some(n) => n.clone(),
        None => format!("muscle_{i}"),
    }
}
