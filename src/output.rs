//! Writers: results as CSV, NumPy `.npy` and `.npz`, and a short summary for
//! the terminal.
//!
//! The summary table has one row per muscle and these columns, in order
//! ([`summary_columns`]):
//!
//! `muscle, status, diverged_step, peak_force_N, time_of_peak_s,
//! final_force_N, impulse_Ns, final_<state>[_<unit>]...`
//!
//! with `status` 0 ok, 1 diverged, 2 invalid input (`ok`, `diverged`,
//! `invalid` in CSV), `diverged_step` the 1-based step of divergence or −1,
//! and one `final_<state>` column per public state of the model, suffixed by
//! its unit unless dimensionless (`final_a`, `final_l_ce_m`); a state whose
//! column would repeat a summary's is written `final_state_<state>`
//! (linear-hill: `final_state_force_N`).
//!
//! - `.csv`: that table with a header, with a `name` column (the muscle's
//!   name from the imported model, else `muscle_<i>`) after `muscle`; with
//!   trajectories also `<stem>_traj.csv`, long format
//!   `muscle,name,time_s,<channel>...`
//!   (muscle-major: all records of muscle 0, then muscle 1, …).
//! - `.npy`: that table as one float64 array of shape `(n, columns)`
//!   (summaries only; trajectories need `.npz` or `.csv`).
//! - `.npz`: one array per quantity: `peak_force`, `time_of_peak`,
//!   `final_force`, `impulse` (float64, `(n,)`), `status` (int32),
//!   `diverged_step` (int64, −1 if none), `clamped_steps` (int64: steps
//!   whose state had the model's algebraic solve on a bound, see
//!   `Summary::clamped_steps`; the CLI warns when any is nonzero), `names` (`<U`, NumPy `str`: each
//!   muscle's name, else `muscle_<i>`), `final_<state>` (float64;
//!   `final_state_<state>` where that would repeat a summary's name), and
//!   with trajectories `time` (`(n_records,)`, s) and one `<channel>` array
//!   of shape `(n_records, n)` per recorded channel (`traj_<channel>` if that
//!   would repeat another array's name).

use crate::error::{Error, Result};
use crate::results::{Results, Status};
use npyz::WriterBuilder;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `r` to `path`, choosing the format by extension (`.csv`, `.npy`,
/// `.npz`); returns every file written (a trajectory CSV may come with a
/// summary CSV).
pub fn write_results(path: &Path, r: &Results) -> Result<Vec<PathBuf>> {
    write_results_impl(path, r, &[])
}

// ---- per-muscle parameters (issue 12): `param_<name>_<unit>` CSV columns and
// `param_<name>` .npz arrays, in SI units, after every other column/array ----

/// A per-muscle parameter column: CSV header, `.npz` array name, values.
type ParamColumn<'a> = (String, String, &'a [f64]);

/// The parameter columns of `pop` (one per model parameter, storage order).
fn param_columns(pop: &crate::population::Population) -> Vec<ParamColumn<'_>> {
    let info = pop.model().info();
    info.params
        .iter()
        .zip(pop.params())
        .map(|(p, col)| {
            (
                format!("param_{}{}", p.name, unit_suffix(p.unit)),
                format!("param_{}", p.name),
                col.as_slice(),
            )
        })
        .collect()
}

/// As [`write_results`], and also writes the parameters each muscle ran with
/// (after `[spread]` or sampling; SI units): columns
/// `param_<name>[_<unit>]` at the end of the CSV summary table, arrays
/// `param_<name>` (float64, `(n,)`) in the `.npz` (`.npy` keeps the summary
/// table only). `pop` must be the population that produced `r`.
pub fn write_results_with_params(
    path: &Path,
    r: &Results,
    pop: &crate::population::Population,
) -> Result<Vec<PathBuf>> {
    if pop.len() != r.n {
        return Err(Error::setting(
            "population",
            format!("has {} muscles but the results {}", pop.len(), r.n),
        ));
    }
    write_results_impl(path, r, &param_columns(pop))
}

fn write_results_impl(path: &Path, r: &Results, extra: &[ParamColumn]) -> Result<Vec<PathBuf>> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("csv") => write_csv(path, r, extra),
        Some("npy") => write_npy(path, r).map(|()| vec![path.to_path_buf()]),
        Some("npz") => write_npz(path, r, extra).map(|()| vec![path.to_path_buf()]),
        _ => Err(Error::setting(
            "--out",
            format!(
                "cannot tell the format of `{}`: the file name must end in .csv, .npy or .npz",
                path.display()
            ),
        )),
    }
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

fn unit_suffix(unit: &str) -> String {
    if unit == "1" || unit.is_empty() {
        return String::new();
    }
    let mut s = String::from("_");
    for ch in unit.replace('/', "_per_").chars() {
        s.push(if ch.is_ascii_alphanumeric() || ch == '_' {
            ch
        } else {
            '_'
        });
    }
    s
}

/// Column names of the summary table (CSV header and `.npy` column order).
pub fn summary_columns(r: &Results) -> Vec<String> {
    let states = r.model.states();
    let mut cols: Vec<String> = [
        "muscle",
        "status",
        "diverged_step",
        "peak_force_N",
        "time_of_peak_s",
        "final_force_N",
        "impulse_Ns",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (k, name) in r.state_names.iter().enumerate() {
        let unit = states.get(k).map(|s| s.unit).unwrap_or("1");
        let col = format!("final_{name}{}", unit_suffix(unit));
        // a state named like a summary (linear-hill's `force`) gets `final_state_`
        let col = if cols.contains(&col) {
            format!("final_state_{name}{}", unit_suffix(unit))
        } else {
            col
        };
        cols.push(col);
    }
    cols
}

/// Names of the `.npz` arrays of the final states, in state order:
/// `final_<state>`, or `final_state_<state>` where that would shadow a
/// summary array (linear-hill's state `force`).
pub fn final_state_keys(r: &Results) -> Vec<String> {
    r.state_names
        .iter()
        .map(|name| {
            let key = format!("final_{name}");
            if summary_keys().any(|k| k == key) {
                format!("final_state_{name}")
            } else {
                key
            }
        })
        .collect()
}

/// Names of the per-muscle summary arrays of an `.npz` file (besides the
/// final states), plus `time`, in the order they are written.
fn summary_keys() -> impl Iterator<Item = &'static str> {
    crate::results::Summary::SCALARS.into_iter().chain([
        "status",
        "diverged_step",
        "clamped_steps",
        "time",
    ])
}

/// Text of an f64 that reads back exactly, with an exponent when very large
/// or very small (`1e87`, not 88 digits).
pub fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Text of a result of an f32 backend: its shortest f32 digits (`0.15`,
/// not `0.15000000596046448`), which read back to the same f32 value.
pub fn fmt_f32(x: f64) -> String {
    let f = x as f32;
    if f as f64 != x {
        return fmt_f64(x);
    }
    let a = f.abs();
    if f.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{f:e}")
    } else {
        format!("{f}")
    }
}

/// The number format of a run's values: f32 digits for the f32 backends.
fn number_format(r: &Results) -> fn(f64) -> String {
    if r.backend.starts_with("cpu-f64") {
        fmt_f64
    } else {
        fmt_f32
    }
}

fn status_word(s: Status) -> &'static str {
    match s {
        Status::Ok => "ok",
        Status::Diverged { .. } => "diverged",
        Status::InvalidInput => "invalid",
    }
}

fn write_csv(path: &Path, r: &Results, extra: &[ParamColumn]) -> Result<Vec<PathBuf>> {
    let e = io_err(path);
    let num = number_format(r);
    let af = crate::atomic::AtomicFile::create(path)?;
    let mut w = af.writer()?;
    let mut header = summary_columns(r);
    header.extend(extra.iter().map(|(h, _, _)| h.clone()));
    writeln!(w, "{}", csv_header(header)).map_err(&e)?;
    let s = &r.summary;
    let mut line = String::new();
    for i in 0..r.n {
        line.clear();
        let st = r.status[i];
        let _ = write!(
            line,
            "{i},{},{},{}",
            csv_name(r, i),
            status_word(st),
            st.step()
        );
        let cols = s.scalars().map(|(_, col)| col);
        for col in cols.into_iter().chain(&s.final_state) {
            let _ = write!(line, ",{}", num(col[i]));
        }
        for (_, _, col) in extra {
            let _ = write!(line, ",{}", col[i]);
        }
        writeln!(w, "{line}").map_err(&e)?;
    }
    w.flush().map_err(&e)?;
    drop(w);
    let mut written = vec![path.to_path_buf()];
    let mut parts = vec![af];
    if let Some(tr) = &r.trajectories {
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("results");
        let tpath = path.with_file_name(format!("{stem}_traj.csv"));
        let e = io_err(&tpath);
        let taf = crate::atomic::AtomicFile::create(&tpath)?;
        let mut w = taf.writer()?;
        let mut header = String::from("muscle,name,time_s");
        for c in &tr.channels {
            header.push(',');
            header.push_str(c);
        }
        writeln!(w, "{header}").map_err(&e)?;
        let n = r.n;
        for i in 0..n {
            let name = csv_name(r, i);
            for (k, t) in tr.times.iter().enumerate() {
                line.clear();
                let _ = write!(line, "{i},{name},{}", fmt_f64(*t));
                for col in &tr.data {
                    let _ = write!(line, ",{}", num(col[k * n + i]));
                }
                writeln!(w, "{line}").map_err(&e)?;
            }
        }
        w.flush().map_err(&e)?;
        drop(w);
        drop(e);
        parts.push(taf);
        written.push(tpath);
    }
    // rename only once every part is complete
    for af in parts {
        af.commit()?;
    }
    Ok(written)
}

/// The CSV header: the summary columns with `name` after `muscle`.
fn csv_header(mut cols: Vec<String>) -> String {
    cols.insert(1, "name".into());
    cols.join(",")
}

/// Muscle `i`'s name as a CSV cell (quoted when it holds a comma or a quote).
fn csv_name(r: &Results, i: usize) -> String {
    let n = r.name(i);
    if n.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", n.replace('"', "\"\""))
    } else {
        n
    }
}

/// An `.npz` archive being written: a zip of `NAME.npy` arrays, stored
/// uncompressed, as NumPy's `savez` writes it. (npyz's own writer comes
/// with its `npz` feature, whose zip brings zstd, bzip2 and AES: build time
/// for compressors the archives never use.)
pub(crate) struct NpzWriter<W: std::io::Write + std::io::Seek> {
    zip: zip::ZipWriter<W>,
}

impl<W: std::io::Write + std::io::Seek> NpzWriter<W> {
    /// An empty archive on `writer`.
    pub(crate) fn new(writer: W) -> Self {
        NpzWriter {
            zip: zip::ZipWriter::new(writer),
        }
    }

    /// Starts array `name` (the entry `name.npy`): a writer to give its
    /// dtype and shape.
    pub(crate) fn array<T: npyz::Serialize + ?Sized>(
        &mut self,
        name: &str,
        options: zip::write::FileOptions,
    ) -> std::io::Result<
        npyz::write_options::WithWriter<&mut zip::ZipWriter<W>, npyz::WriteOptions<T>>,
    > {
        self.zip.start_file(format!("{name}.npy"), options)?;
        Ok(npyz::WriteOptions::new().writer(&mut self.zip))
    }

    /// The zip writer, to finish the archive.
    pub(crate) fn zip_writer(&mut self) -> &mut zip::ZipWriter<W> {
        &mut self.zip
    }
}

/// Writes the `names` array of an `.npz` archive (`<U` unicode, NumPy's `str`).
fn npz_put_names<W: std::io::Write + std::io::Seek>(
    npz: &mut NpzWriter<W>,
    r: &Results,
) -> std::io::Result<()> {
    let names: Vec<String> = (0..r.n).map(|i| r.name(i)).collect();
    let width = names
        .iter()
        .map(|s| s.chars().count())
        .max()
        .unwrap_or(1)
        .max(1);
    let ts: npyz::TypeStr = format!("<U{width}").parse().expect("a valid type string");
    let bytes = (names.len() * width * 4) as u64;
    let opts = zip::write::FileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .large_file(bytes >= (u32::MAX as u64) / 2);
    let mut w = npz
        .array::<String>("names", opts)?
        .dtype(npyz::DType::Plain(ts))
        .shape(&[names.len() as u64])
        .begin_nd()?;
    for n in &names {
        w.push(n)?;
    }
    w.finish()
}

/// The summary table as rows of f64, row-major (`n × summary_columns(r).len()`).
fn summary_rows(r: &Results) -> impl Iterator<Item = f64> + '_ {
    let s = &r.summary;
    (0..r.n).flat_map(move |i| {
        let st = r.status[i];
        [i as f64, st.code() as f64, st.step() as f64]
            .into_iter()
            .chain(s.scalars().map(|(_, c)| c[i]))
            .chain(s.final_state.iter().map(move |c| c[i]))
    })
}

fn write_npy(path: &Path, r: &Results) -> Result<()> {
    let e = io_err(path);
    let cols = summary_columns(r).len() as u64;
    let af = crate::atomic::AtomicFile::create(path)?;
    let file = af.writer()?;
    let mut w = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(&[r.n as u64, cols])
        .writer(file)
        .begin_nd()
        .map_err(&e)?;
    w.extend(summary_rows(r)).map_err(&e)?;
    w.finish().map_err(&e)?;
    af.commit().map(|_| ())
}

/// Writes one array of an `.npz` archive (stored, zip64 when large).
pub(crate) fn npz_put<T: npyz::AutoSerialize + Copy, W: std::io::Write + std::io::Seek>(
    npz: &mut NpzWriter<W>,
    name: &str,
    shape: &[u64],
    data: impl IntoIterator<Item = T>,
) -> std::io::Result<()> {
    let bytes = shape.iter().product::<u64>() * std::mem::size_of::<T>() as u64;
    let opts = zip::write::FileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .large_file(bytes >= (u32::MAX as u64) / 2);
    let mut w = npz
        .array::<T>(name, opts)?
        .default_dtype()
        .shape(shape)
        .begin_nd()?;
    w.extend(data)?;
    w.finish()
}

fn write_npz(path: &Path, r: &Results, extra: &[ParamColumn]) -> Result<()> {
    let e = io_err(path);
    let af = crate::atomic::AtomicFile::create(path)?;
    let mut npz = NpzWriter::new(af.writer()?);
    let n = r.n as u64;
    let s = &r.summary;

    // the summaries, in summary_keys() order: the f64 columns, the status
    // code (i32), then the i64 columns
    for (key, col) in s.scalars() {
        npz_put(&mut npz, key, &[n], col.iter().copied()).map_err(&e)?;
    }
    npz_put(
        &mut npz,
        "status",
        &[n],
        r.status.iter().map(|st| st.code()),
    )
    .map_err(&e)?;
    let clamped = |i: usize| s.clamped_steps.get(i).copied().unwrap_or(0) as i64;
    for (key, col) in [
        (
            "diverged_step",
            r.status.iter().map(|st| st.step()).collect::<Vec<i64>>(),
        ),
        ("clamped_steps", (0..r.n).map(clamped).collect()),
    ] {
        npz_put(&mut npz, key, &[n], col).map_err(&e)?;
    }
    npz_put_names(&mut npz, r).map_err(&e)?;
    let mut names: Vec<String> = summary_keys().map(String::from).collect();
    names.push("names".into());
    for (key, col) in final_state_keys(r).into_iter().zip(&s.final_state) {
        npz_put(&mut npz, &key, &[n], col.iter().copied()).map_err(&e)?;
        names.push(key);
    }
    for (_, key, col) in extra {
        npz_put(&mut npz, key, &[n], col.iter().copied()).map_err(&e)?;
        names.push(key.clone());
    }
    if let Some(tr) = &r.trajectories {
        let nr = tr.times.len() as u64;
        npz_put(&mut npz, "time", &[nr], tr.times.iter().copied()).map_err(&e)?;
        for (c, col) in tr.channels.iter().zip(&tr.data) {
            // a channel never shadows a summary array
            let key = if names.contains(c) {
                format!("traj_{c}")
            } else {
                c.clone()
            };
            npz_put(&mut npz, &key, &[nr, n], col.iter().copied()).map_err(&e)?;
            names.push(key);
        }
    }
    let mut w = npz.zip_writer().finish().map_err(|z| Error::Io {
        path: path.display().to_string(),
        source: z.into(),
    })?;
    w.flush().map_err(&e)?;
    drop(w);
    af.commit().map(|_| ())
}

/// Mean, min and max of the finite values of `xs` at `idx`.
fn stats(xs: &[f64], idx: &[usize]) -> Option<(f64, f64, f64)> {
    let mut sum = 0.0;
    let mut k = 0usize;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &i in idx {
        let v = xs[i];
        if v.is_finite() {
            sum += v;
            k += 1;
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (k > 0).then(|| (sum / k as f64, lo, hi))
}

/// A short human summary of a run for the terminal: the number of muscles,
/// how many ran to the end and how many were flagged, and mean/min/max of
/// peak force (N), impulse (N·s) and final force (N) over the muscles that
/// ran to the end.
pub fn summary_table(r: &Results) -> String {
    let ok: Vec<usize> = (0..r.n).filter(|&i| r.status[i] == Status::Ok).collect();
    let diverged = r
        .status
        .iter()
        .filter(|s| matches!(s, Status::Diverged { .. }))
        .count();
    let invalid = r
        .status
        .iter()
        .filter(|s| matches!(s, Status::InvalidInput))
        .count();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} muscles of {}, {} steps of {} s on {} ({}) in {:.3} s ({:.3e} muscle-steps/s)",
        r.n,
        r.model,
        r.steps,
        r.dt,
        r.backend,
        r.device,
        r.seconds,
        r.muscle_steps_per_s()
    );
    let _ = writeln!(
        out,
        "ok: {}   flagged: {} (diverged {diverged}, invalid {invalid})",
        ok.len(),
        r.n_flagged()
    );
    if ok.is_empty() {
        let _ = writeln!(out, "no muscle ran to the end: no statistics");
        return out;
    }
    let _ = writeln!(
        out,
        "{:<18} {:>14} {:>14} {:>14}",
        "over ok muscles", "mean", "min", "max"
    );
    let s = &r.summary;
    for (name, xs) in [
        ("peak force [N]", &s.peak_force),
        ("impulse [N s]", &s.impulse),
        ("final force [N]", &s.final_force),
    ] {
        match stats(xs, &ok) {
            Some((m, lo, hi)) => {
                let _ = writeln!(out, "{name:<18} {m:>14.6} {lo:>14.6} {hi:>14.6}");
            }
            None => {
                let _ = writeln!(out, "{name:<18} {:>14}", "(not finite)");
            }
        }
    }
    out
}
