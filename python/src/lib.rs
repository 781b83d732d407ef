//! `hillbatch._hillbatch`: the compiled half of the Python package
//! `hillbatch` (PyO3 + rust-numpy). The Python half (`python/hillbatch/`)
//! wraps these functions in documented classes; call those, not these.
//!
//! Conventions:
//! - Every long call runs in a worker thread while the calling thread waits
//!   with the GIL released ([`Python::detach`]) and checks for signals every
//!   50 ms, so other Python threads run meanwhile and Ctrl-C raises
//!   `KeyboardInterrupt` at once (a Monte Carlo study stops after its
//!   current chunk; a run or a session call finishes in the background and
//!   its result is dropped).
//! - Library errors keep the library's message (the one the CLI prints as
//!   `caused by:`): bad input raises `ValueError`, a file that cannot be read
//!   `OSError`, a GPU failure `RuntimeError`.
//! - Arrays are handed over without a copy: each `Vec<f64>` the library
//!   returns becomes the numpy array's buffer (`PyArray::from_vec`);
//!   trajectories `(records × muscles)` are reshaped views of that buffer.
//!   Units are SI (m, s, N) everywhere, as in the library.

use hillbatch::chain;
use hillbatch::error::Error;
use hillbatch::montecarlo::{self, report, shard, Accum, Engine, RunOptions, Study};
use hillbatch::session::{Objective, Session, SummaryKind};
use hillbatch::spec::{AnySpec, Spec};
use hillbatch::{BackendKind, ModelId};
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The library's error as a Python exception with the same message.
fn py_err(e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::Io { .. } => PyOSError::new_err(msg),
        Error::NoAdapter(_) | Error::GpuValidation(_) | Error::Device(_) => {
            PyRuntimeError::new_err(msg)
        }
        _ => PyValueError::new_err(msg),
    }
}

/// Runs `f` in a worker thread; the caller waits with the GIL released and
/// checks signals every 50 ms. On a signal (KeyboardInterrupt) `stop` is
/// raised; with `wait_after_stop` the caller then waits (GIL released) for
/// `f` to return before re-raising (a Monte Carlo study stops after its
/// chunk), else it returns at once and `f` finishes unobserved.
fn interruptible<T, F>(
    py: Python<'_>,
    stop: Option<Arc<AtomicBool>>,
    wait_after_stop: bool,
    f: F,
) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = sync_channel::<std::thread::Result<T>>(1);
    std::thread::Builder::new()
        .name("hillbatch-call".into())
        .spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
            let _ = tx.send(r);
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    let unpanic = |r: std::thread::Result<T>| {
        r.map_err(|p| {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            PyRuntimeError::new_err(format!(
                "hillbatch panicked (a bug, please report it): {msg}"
            ))
        })
    };
    // the receiver moves into each detached wait and back (it is Send, not Sync)
    let mut rx = rx;
    loop {
        let (got, back) = py.detach(move || (rx.recv_timeout(Duration::from_millis(50)), rx));
        rx = back;
        match got {
            Ok(r) => return unpanic(r),
            Err(RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err("hillbatch worker thread vanished"))
            }
            Err(RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    if let Some(s) = &stop {
                        s.store(true, Ordering::SeqCst);
                    }
                    if wait_after_stop {
                        let _ = py.detach(move || rx.recv());
                    }
                    return Err(e);
                }
            }
        }
    }
}

fn backend_kind(s: &str) -> PyResult<BackendKind> {
    s.parse::<BackendKind>().map_err(py_err)
}

/// Where a spec comes from: a file, or TOML text.
fn read_spec_text(spec: &str, is_path: bool) -> PyResult<String> {
    if is_path {
        std::fs::read_to_string(spec).map_err(|source| {
            py_err(Error::Io {
                path: spec.to_string(),
                source,
            })
        })
    } else {
        Ok(spec.to_string())
    }
}

fn parse_spec(spec: &str, is_path: bool) -> PyResult<Spec> {
    // one read, routed on `model` (the same loader as `hillbatch run`)
    let any = if is_path {
        hillbatch::spec::load(spec)
    } else {
        hillbatch::spec::load_str(spec, std::path::Path::new(""))
    }
    .map_err(py_err)?;
    match any {
        hillbatch::spec::AnySpec::Muscle(s) => Ok(s),
        hillbatch::spec::AnySpec::Chain(_) => Err(PyValueError::new_err(format!(
            "`model`: a {} spec does not run through `hb.run`; evaluate it with `hb.Session(spec, vary, ...)` (chains are supported there) or run it with the CLI, `hillbatch run`",
            hillbatch::chain::CHAIN_ID
        ))),
    }
}

/// Converts JSON text (a Python dict dumped by `json.dumps`) into TOML text
/// with the same keys, so that a dict spec goes through the same parser
/// (and the same error messages) as a TOML file.
#[pyfunction]
fn json_to_toml(json: &str) -> PyResult<String> {
    let v: serde_json::Value = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("spec error: {e}")))?;
    let t =
        toml::Value::try_from(v).map_err(|e| PyValueError::new_err(format!("spec error: {e}")))?;
    if !t.is_table() {
        return Err(PyValueError::new_err(
            "spec error: a spec must be a dict (a TOML table)",
        ));
    }
    toml::to_string(&t).map_err(|e| PyValueError::new_err(format!("spec error: {e}")))
}

fn arr<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    v.into_pyarray(py)
}

/// Runs a spec (TOML text, or a file when `is_path`) on `backend`; returns a
/// dict of numpy arrays and metadata (see `hillbatch.RunResult`).
#[pyfunction]
#[pyo3(signature = (spec, is_path, backend="auto"))]
fn run<'py>(
    py: Python<'py>,
    spec: &str,
    is_path: bool,
    backend: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = backend_kind(backend)?;
    let spec = parse_spec(spec, is_path)?;
    let pop = spec.population.clone();
    let proto = spec.protocol.clone();
    let (res, why) = interruptible(py, None, false, move || {
        let (mut b, why) = hillbatch::backend::open(kind)?.into_parts();
        let r = b.run(&pop, &proto)?;
        Ok::<_, Error>((r, why))
    })?
    .map_err(py_err)?;

    let d = PyDict::new(py);
    let n = res.n;
    d.set_item("model", res.model.id())?;
    d.set_item("n", n)?;
    d.set_item("steps", res.steps)?;
    d.set_item("dt", res.dt)?;
    d.set_item("backend", &res.backend)?;
    d.set_item("backend_reason", why)?;
    d.set_item("device", &res.device)?;
    d.set_item("seconds", res.seconds)?;
    d.set_item("state_names", res.state_names.clone())?;
    // the names from the model file (.osim, MJCF), else `muscle_<i>`, as
    // the CLI's `name` column and `names` array
    d.set_item(
        "muscle_names",
        (0..n).map(|i| res.name(i)).collect::<Vec<_>>(),
    )?;
    let status: Vec<i32> = res.status.iter().map(|s| s.code()).collect();
    let step: Vec<i64> = res.status.iter().map(|s| s.step()).collect();
    d.set_item("status", status.into_pyarray(py))?;
    d.set_item("diverged_step", step.into_pyarray(py))?;
    let clamped: Vec<i64> = (0..n)
        .map(|i| res.summary.clamped_steps.get(i).copied().unwrap_or(0) as i64)
        .collect();
    d.set_item("clamped_steps", clamped.into_pyarray(py))?;

    // summaries, keyed as in the CLI's .npz
    let keys = hillbatch::output::final_state_keys(&res);
    let summ = PyDict::new(py);
    let mut s = res.summary;
    for (k, col) in s.scalars_mut() {
        summ.set_item(k, arr(py, std::mem::take(col)))?;
    }
    for (k, col) in keys.into_iter().zip(s.final_state) {
        summ.set_item(k, arr(py, col))?;
    }
    d.set_item("summaries", summ)?;

    // parameters per muscle, in the model's order
    let info = spec.population.model().info();
    let params = PyDict::new(py);
    for (p, col) in info.params.iter().zip(spec.population.params()) {
        params.set_item(p.name, arr(py, col.clone()))?;
    }
    d.set_item("params", params)?;

    let traj = PyDict::new(py);
    match res.trajectories {
        Some(t) => {
            let nrec = t.times.len();
            d.set_item("time", arr(py, t.times))?;
            for (c, data) in t.channels.iter().zip(t.data) {
                let a = arr(py, data).reshape([nrec, n])?;
                traj.set_item(c, a)?;
            }
        }
        None => d.set_item("time", arr(py, Vec::new()))?,
    }
    d.set_item("trajectories", traj)?;
    Ok(d)
}

/// The model ids.
#[pyfunction]
fn models() -> Vec<&'static str> {
    hillbatch::model::MODEL_IDS.to_vec()
}

fn quantities<'py>(
    py: Python<'py>,
    q: &[hillbatch::model::NamedQuantity],
) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for x in q {
        let d = PyDict::new(py);
        d.set_item("name", x.name)?;
        d.set_item("unit", x.unit)?;
        d.set_item("doc", x.doc)?;
        l.append(d)?;
    }
    Ok(l)
}

/// A model's description: parameters (units, defaults, ranges), states,
/// channels, curves, presets.
#[pyfunction]
fn model_info<'py>(py: Python<'py>, id: &str) -> PyResult<Bound<'py, PyDict>> {
    let m: ModelId = id.parse().map_err(py_err)?;
    let info = m.info();
    let d = PyDict::new(py);
    d.set_item("id", info.id)?;
    d.set_item("title", info.title)?;
    d.set_item("source", info.source)?;
    d.set_item("drive", info.drive.name())?;
    d.set_item("length_param", info.length_param)?;
    d.set_item("force_param", info.force_param)?;
    d.set_item("default_substeps", info.default_substeps)?;
    let ps = PyList::empty(py);
    for p in info.params {
        let e = PyDict::new(py);
        e.set_item("name", p.name)?;
        e.set_item("unit", p.unit)?;
        e.set_item("default", p.default)?;
        e.set_item("min", p.min)?;
        e.set_item("max", p.max)?;
        e.set_item("nonzero", p.nonzero)?;
        e.set_item("doc", p.doc)?;
        ps.append(e)?;
    }
    d.set_item("params", ps)?;
    d.set_item("states", quantities(py, info.states)?)?;
    let mut ch: Vec<hillbatch::model::NamedQuantity> = hillbatch::model::ENGINE_CHANNELS.to_vec();
    ch.extend_from_slice(info.channels);
    d.set_item("channels", quantities(py, &ch)?)?;
    let cs = PyList::empty(py);
    for c in info.curves {
        let e = PyDict::new(py);
        e.set_item("name", c.name)?;
        e.set_item("x", c.x)?;
        e.set_item("y", c.y)?;
        cs.append(e)?;
    }
    d.set_item("curves", cs)?;
    let pr = PyList::empty(py);
    for p in info.presets {
        let e = PyDict::new(py);
        e.set_item("name", p.name)?;
        e.set_item("doc", p.doc)?;
        let v = PyDict::new(py);
        for (k, x) in p.values {
            v.set_item(*k, *x)?;
        }
        e.set_item("values", v)?;
        pr.append(e)?;
    }
    d.set_item("presets", pr)?;
    Ok(d)
}

/// One of a model's normalised curves at the points `x`, with parameters
/// `params` (SI units; others at their defaults).
#[pyfunction]
#[pyo3(signature = (model, name, x, params=None))]
fn curve<'py>(
    py: Python<'py>,
    model: &str,
    name: &str,
    x: Vec<f64>,
    params: Option<Vec<(String, f64)>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    use hillbatch::integrate::PlanT;
    use hillbatch::model::Curves;
    let m: ModelId = model.parse().map_err(py_err)?;
    let mut b = hillbatch::Population::builder(m, 1);
    for (k, v) in params.unwrap_or_default() {
        b = b.set(&k, v);
    }
    let pop = b.build().map_err(py_err)?;
    // a trivial protocol packs the population's load curves into slots and tables
    let lref = pop.reference_lengths()[0];
    let proto = hillbatch::Protocol::new(
        1e-3,
        1e-3,
        hillbatch::Path::Constant { value: lref },
        hillbatch::Path::Constant { value: 0.0 },
    );
    let plan = hillbatch::plan::Plan::new(&pop, &proto).map_err(py_err)?;
    let pt = PlanT::<f64>::new(&plan);
    let cv = Curves {
        slots: pt.slots,
        tables: &pt.tables,
    };
    let p = pop.muscle_params(0);
    let ys = x
        .iter()
        .map(|&xq| m.curve(name, xq, &p, &cv))
        .collect::<Result<Vec<_>, _>>()
        .map_err(py_err)?;
    Ok(ys.into_pyarray(py))
}

/// The muscles of an OpenSim model file and the parameters they map to.
#[pyfunction]
fn import_osim<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let imp = hillbatch::osim::import_osim(path).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("source", &imp.source)?;
    d.set_item("model_name", &imp.model_name)?;
    let ms = PyList::empty(py);
    for m in &imp.muscles {
        let e = PyDict::new(py);
        e.set_item("name", &m.name)?;
        e.set_item("class", &m.class)?;
        e.set_item("model", m.model.id())?;
        e.set_item("line", m.line)?;
        let p = PyDict::new(py);
        for (k, v) in &m.params {
            p.set_item(k, *v)?;
        }
        e.set_item("params", p)?;
        e.set_item("not_in_model", m.unmapped(m.model))?;
        e.set_item("notes", m.notes.clone())?;
        ms.append(e)?;
    }
    d.set_item("muscles", ms)?;
    d.set_item("skipped", imp.skipped.clone())?;
    Ok(d)
}

/// A persistent evaluation session (see `hillbatch.Session`).
#[pyclass(name = "_Session", module = "hillbatch._hillbatch")]
struct PySession {
    inner: Arc<Mutex<Session>>,
    batch: usize,
    vary: Vec<String>,
    backend: String,
    samples: usize,
    dt: f64,
    times_gradient: Result<(), String>,
}

fn summary_kind(s: &str) -> Option<SummaryKind> {
    Some(match s {
        "peak_force" => SummaryKind::PeakForce,
        "impulse" => SummaryKind::Impulse,
        "final_force" => SummaryKind::FinalForce,
        _ => return None,
    })
}

#[pymethods]
impl PySession {
    #[new]
    #[pyo3(signature = (spec, is_path, vary, batch, objective, target=None, weights=None, window=None, backend="auto"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        spec: &str,
        is_path: bool,
        vary: Vec<String>,
        batch: usize,
        objective: &str,
        target: Option<Vec<f64>>,
        weights: Option<Vec<f64>>,
        window: Option<(f64, f64)>,
        backend: &str,
    ) -> PyResult<Self> {
        let kind = backend_kind(backend)?;
        // a session describes one muscle: `muscles` may be left out
        let text = read_spec_text(spec, is_path)?;
        let mut table: toml::Table = toml::from_str(&text)
            .map_err(|e| py_err(Error::Spec(e.to_string().trim_end().to_string())))?;
        if table.contains_key("osim") {
            return Err(PyValueError::new_err(
                "`osim`: a session's muscle is given by `model` (and `preset`, [params]), not [osim]",
            ));
        }
        table.entry("muscles").or_insert(toml::Value::Integer(1));
        // one muscle, not silently the first of several
        if let Some(v) = table.get("muscles").filter(|v| v.as_integer() != Some(1)) {
            return Err(PyValueError::new_err(format!(
                "`muscles`: a session describes one muscle (its candidates are the `batch` rows of `x`), got {v}: \
                 give muscles = 1 or leave it out, and one value per parameter"
            )));
        }
        let obj = match (objective, target) {
            ("sse", Some(t)) => {
                let mut o = Objective::sse(t);
                if let Some(w) = weights {
                    o = o.with_weights(w);
                }
                if let Some((t0, t1)) = window {
                    o = o.with_window(t0, t1);
                }
                o
            }
            ("sse", None) => {
                return Err(PyValueError::new_err(
                    "`objective.target`: the sse objective needs a target force trajectory [N] (steps + 1 values)",
                ))
            }
            (s, _) => Objective::Summary(summary_kind(s).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "`objective`: unknown objective `{s}` (use sse, peak_force, impulse or final_force)"
                ))
            })?),
        };
        let vary_ref: Vec<&str> = vary.iter().map(String::as_str).collect();
        // the library's one loader routes the spec: a muscle model's, or the chain's
        let text = toml::to_string(&table).map_err(|e| py_err(Error::Spec(e.to_string())))?;
        let spec = hillbatch::spec::load_str(&text, std::path::Path::new("")).map_err(py_err)?;
        let (b, dt) = match spec {
            AnySpec::Chain(parsed) => {
                let mut b = Session::chain_builder(parsed.protocol.clone(), batch)
                    .vary(&vary_ref)
                    .objective(obj);
                // the spec's chain 0 gives the fixed parameters
                for (p, v) in chain::PARAMS.iter().zip(parsed.population.params(0)) {
                    b = b.set(p.name, *v);
                }
                (b, parsed.protocol.dt)
            }
            AnySpec::Muscle(parsed) => {
                let info = parsed.population.model().info();
                let mut b =
                    Session::builder(parsed.population.model(), parsed.protocol.clone(), batch)
                        .vary(&vary_ref)
                        .objective(obj);
                // the spec's muscle 0 gives the fixed parameters
                for (p, col) in info.params.iter().zip(parsed.population.params()) {
                    b = b.set(p.name, col[0]);
                }
                (b, parsed.protocol.dt)
            }
        };
        let s = interruptible(py, None, false, move || b.build(kind))?.map_err(py_err)?;
        Ok(PySession {
            batch: s.batch(),
            vary: s.vary().iter().map(|s| s.to_string()).collect(),
            backend: s.backend().to_string(),
            samples: s.samples(),
            times_gradient: s.gradient_support(),
            dt,
            inner: Arc::new(Mutex::new(s)),
        })
    }

    /// Candidates per call.
    #[getter]
    fn batch(&self) -> usize {
        self.batch
    }
    /// Varied parameter names, in candidate-vector order.
    #[getter]
    fn vary(&self) -> Vec<String> {
        self.vary.clone()
    }
    /// Backend that evaluates: cpu-f64, cpu-f32 or gpu.
    #[getter]
    fn backend(&self) -> String {
        self.backend.clone()
    }
    /// Force samples per candidate (steps + 1).
    #[getter]
    fn samples(&self) -> usize {
        self.samples
    }
    /// Time step [s] of the force samples.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }
    /// None when gradients are available, else why not.
    #[getter]
    fn gradient_unavailable(&self) -> Option<String> {
        self.times_gradient.clone().err()
    }

    /// Objective values (B,) for candidates (B, P) [SI]; with `gradient`
    /// also the gradients (B, P).
    #[pyo3(signature = (candidates, gradient=false))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        candidates: PyReadonlyArrayDyn<'py, f64>,
        gradient: bool,
    ) -> PyResult<Py<PyAny>> {
        let p = self.vary.len();
        let shape = candidates.shape().to_vec();
        let ok = match shape.as_slice() {
            [b, q] => *b == self.batch && *q == p,
            [q] => self.batch == 1 && *q == p,
            _ => false,
        };
        if !ok {
            return Err(PyValueError::new_err(format!(
                "`session.candidates`: got an array of shape {shape:?}; this session takes ({}, {p}) candidates x parameters ({})",
                self.batch,
                self.vary.join(", ")
            )));
        }
        let x: Vec<f64> = match candidates.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => candidates.as_array().iter().copied().collect(),
        };
        let inner = self.inner.clone();
        if gradient {
            let (v, g) = interruptible(py, None, false, move || {
                let mut s = inner.lock().unwrap_or_else(|e| e.into_inner());
                s.evaluate_with_gradient(&x)
            })?
            .map_err(py_err)?;
            let g = g.into_pyarray(py).reshape([self.batch, p])?;
            Ok((v.into_pyarray(py), g)
                .into_pyobject(py)?
                .into_any()
                .unbind())
        } else {
            let v = interruptible(py, None, false, move || {
                let mut s = inner.lock().unwrap_or_else(|e| e.into_inner());
                s.evaluate(&x)
            })?
            .map_err(py_err)?;
            Ok(v.into_pyarray(py).into_any().unbind())
        }
    }

    /// Replaces the sse target (same length).
    fn set_target(&self, py: Python<'_>, target: Vec<f64>) -> PyResult<()> {
        let inner = self.inner.clone();
        interruptible(py, None, false, move || {
            inner
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .set_target(target)
        })?
        .map_err(py_err)
    }

    /// Times `reps` calls of the library's `Session::evaluate` inside this
    /// extension (no Python in the loop): seconds per call. The reference
    /// figure for the Python per-call overhead (same build, same machine).
    #[pyo3(signature = (candidates, reps, gradient=false))]
    fn _rust_seconds_per_call(
        &self,
        py: Python<'_>,
        candidates: Vec<f64>,
        reps: usize,
        gradient: bool,
    ) -> PyResult<f64> {
        let inner = self.inner.clone();
        interruptible(py, None, false, move || {
            let mut s = inner.lock().unwrap_or_else(|e| e.into_inner());
            let t0 = std::time::Instant::now();
            for _ in 0..reps.max(1) {
                if gradient {
                    s.evaluate_with_gradient(&candidates)?;
                } else {
                    s.evaluate(&candidates)?;
                }
            }
            Ok::<_, Error>(t0.elapsed().as_secs_f64() / reps.max(1) as f64)
        })?
        .map_err(py_err)
    }

    fn __repr__(&self) -> String {
        format!(
            "Session(backend={:?}, batch={}, vary={:?})",
            self.backend, self.batch, self.vary
        )
    }
}

/// Runs a Monte Carlo study (TOML text, or a file when `is_path`), or one
/// shard `(k, n)` of it; returns the mergeable state: the bytes of the
/// binary, checksummed `state.bin` ([`hillbatch::montecarlo::state`]).
#[pyfunction]
#[pyo3(signature = (study, is_path, samples=None, seed=None, shard=None, chunk=None, backend="auto"))]
#[allow(clippy::too_many_arguments)]
fn montecarlo_state<'py>(
    py: Python<'py>,
    study: &str,
    is_path: bool,
    samples: Option<u64>,
    seed: Option<u64>,
    shard: Option<(u64, u64)>,
    chunk: Option<usize>,
    backend: &str,
) -> PyResult<Bound<'py, PyBytes>> {
    let kind = backend_kind(backend)?;
    let mut st = if is_path {
        Study::from_file(study)
    } else {
        Study::from_toml_str(study)
    }
    .map_err(py_err)?;
    if let Some(n) = samples {
        st = st.with_samples(n);
    }
    if let Some(s) = seed {
        st = st.with_seed(s);
    }
    if let Some(c) = chunk {
        if c == 0 {
            return Err(PyValueError::new_err("`chunk`: must be at least 1"));
        }
        st.settings.chunk = Some(c);
    }
    st.validate().map_err(py_err)?;
    let range = match shard {
        Some((k, n)) => {
            if n == 0 || k >= n {
                return Err(PyValueError::new_err(format!(
                    "`shard`: expected (k, n) with 0 <= k < n, got ({k}, {n})"
                )));
            }
            Some(st.shard_range(k, n))
        }
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let acc = interruptible(py, Some(stop), true, move || {
        let (mut engine, _why) = Engine::open(kind)?;
        montecarlo::run(
            &st,
            &mut engine,
            &RunOptions {
                range,
                stop: Some(&stop2),
                progress: &|_, _| {},
            },
        )
    })?
    .map_err(py_err)?;
    Ok(PyBytes::new(py, &montecarlo::state::encode(&acc)))
}

/// Decodes a state (checksum, version and shapes checked; a bad one is a
/// `ValueError` with the library's message).
fn load_acc(bytes: &[u8]) -> PyResult<Accum> {
    montecarlo::state::decode(bytes).map_err(py_err)
}

/// Merges Monte Carlo states (the bytes of `state.bin`) of disjoint shards,
/// or of merged states, of one study.
#[pyfunction]
fn merge_states<'py>(py: Python<'py>, states: Vec<Vec<u8>>) -> PyResult<Bound<'py, PyBytes>> {
    let bytes = py.detach(|| {
        let accs = states
            .iter()
            .map(|s| load_acc(s))
            .collect::<PyResult<Vec<_>>>()?;
        let acc = shard::merge_all(accs).map_err(py_err)?;
        Ok::<_, PyErr>(montecarlo::state::encode(&acc))
    })?;
    Ok(PyBytes::new(py, &bytes))
}

fn series<'py>(py: Python<'py>, mut s: report::Series) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let npts = s.mean.len();
    d.set_item("count", std::mem::take(&mut s.count).into_pyarray(py))?;
    for (k, col) in s.moments_mut() {
        d.set_item(k, arr(py, std::mem::take(col)))?;
    }
    let nq = s.quantiles.len();
    let q: Vec<f64> = s.quantiles.into_iter().flatten().collect();
    d.set_item("quantiles", arr(py, q).reshape([nq, npts])?)?;
    d.set_item("bin_width", arr(py, s.bin_width))?;
    Ok(d)
}

/// The statistics of a Monte Carlo state (`state.bin` bytes) as numpy arrays.
#[pyfunction]
fn montecarlo_report<'py>(py: Python<'py>, state: &[u8]) -> PyResult<Bound<'py, PyDict>> {
    let acc = load_acc(state)?;
    let r = report::report(&acc);
    let d = PyDict::new(py);
    d.set_item("model", &acc.model)?;
    d.set_item("backend", &acc.backend)?;
    d.set_item("samples", acc.settings.samples)?;
    d.set_item("seed", acc.settings.seed)?;
    d.set_item("n_done", acc.n_done())?;
    d.set_item("n_ok", acc.n_ok)?;
    d.set_item("n_invalid", acc.n_invalid)?;
    d.set_item("n_diverged", acc.n_diverged)?;
    d.set_item("ranges", acc.ranges.clone())?;
    d.set_item("params", r.params.clone())?;
    d.set_item("nominal", arr(py, acc.nominal.clone()))?;
    d.set_item("time", arr(py, r.times))?;
    d.set_item("levels", arr(py, r.levels))?;
    let ch = PyDict::new(py);
    for s in r.channels {
        let name = s.name.clone();
        ch.set_item(name, series(py, s)?)?;
    }
    d.set_item("channels", ch)?;
    let su = PyDict::new(py);
    for s in r.summaries {
        let name = s.name.clone();
        su.set_item(name, series(py, s)?)?;
    }
    d.set_item("summaries", su)?;
    d.set_item("summary_names", montecarlo::SUMMARIES.to_vec())?;
    d.set_item("summary_units", montecarlo::SUMMARY_UNITS.to_vec())?;
    let p = r.params.len();
    let ns = r.src.len();
    let src: Vec<f64> = r.src.into_iter().flatten().collect();
    let sp: Vec<f64> = r.spearman.into_iter().flatten().collect();
    d.set_item("src", arr(py, src).reshape([ns, p])?)?;
    d.set_item("spearman", arr(py, sp).reshape([ns, p])?)?;
    let k = acc.sub.len();
    let idx: Vec<i64> = acc.sub.iter().map(|(i, _)| *i as i64).collect();
    let vals: Vec<f64> = acc
        .sub
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .collect();
    d.set_item("subsample_index", idx.into_pyarray(py))?;
    d.set_item("subsample", arr(py, vals).reshape([k, p + ns])?)?;
    if let Some(so) = r.sobol {
        let sd = PyDict::new(py);
        sd.set_item("base", so.base)?;
        sd.set_item("groups", so.groups)?;
        sd.set_item("groups_used", so.groups_used)?;
        sd.set_item("second_order", so.second_order)?;
        sd.set_item("bootstrap", so.bootstrap)?;
        sd.set_item("confidence", so.confidence)?;
        let names = montecarlo::saltelli::NAMES;
        for (k, name) in names.iter().enumerate() {
            let v: Vec<f64> = so
                .summaries
                .iter()
                .flat_map(|x| x.named()[k].1.to_vec())
                .collect();
            sd.set_item(*name, arr(py, v).reshape([ns, p])?)?;
        }
        if so.second_order {
            for (name, conf) in [("S2", false), ("S2_conf", true)] {
                sd.set_item(name, arr(py, so.s2_dense(p, conf)).reshape([ns, p, p])?)?;
            }
        }
        let chd = PyDict::new(py);
        for (c, name) in acc.channels.iter().enumerate() {
            let cd = PyDict::new(py);
            let nr = so.channels[c].len();
            for (k, key) in names.iter().enumerate() {
                let v: Vec<f64> = so.channels[c]
                    .iter()
                    .flat_map(|x| x.named()[k].1.to_vec())
                    .collect();
                cd.set_item(*key, arr(py, v).reshape([nr, p])?)?;
            }
            chd.set_item(name, cd)?;
        }
        sd.set_item("channels", chd)?;
        d.set_item("sobol", sd)?;
    }
    Ok(d)
}

/// The package's compiled module.
#[pymodule]
fn _hillbatch(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // a copy compiled for a newer CPU than this one (hillbatch/_simd.py
    // loads the widest copy the CPU runs): an ImportError, not SIGILL
    if let Some(why) = hillbatch::backend::cpu::cpu_check() {
        return Err(pyo3::exceptions::PyImportError::new_err(why));
    }
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("__simd__", hillbatch::backend::cpu::SIMD_LEVEL)?;
    m.add_function(wrap_pyfunction!(json_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(models, m)?)?;
    m.add_function(wrap_pyfunction!(model_info, m)?)?;
    m.add_function(wrap_pyfunction!(curve, m)?)?;
    m.add_function(wrap_pyfunction!(import_osim, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_state, m)?)?;
    m.add_function(wrap_pyfunction!(merge_states, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_report, m)?)?;
    m.add_class::<PySession>()?;
    Ok(())
}
