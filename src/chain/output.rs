//! Writers for chain results, in the same layout as [`crate::output`]:
//!
//! - `.csv`: `muscle, status, diverged_step, peak_force_N, time_of_peak_s,
//!   final_force_N, impulse_Ns, final_v_free_m_per_s, final_l_m_m` (forces
//!   are the fixed-end force); with trajectories `<stem>_traj.csv`, long
//!   format `muscle,time_s,<channel>...`.
//! - `.npz`: `peak_force`, `time_of_peak`, `final_force`, `impulse`,
//!   `final_v_free`, `final_l_m` (float64, `(n,)`), `status` (int32),
//!   `diverged_step` (int64), and with trajectories `time` and one
//!   `(n_records, n)` array per channel.
//! - `.npy`: the summary table as one float64 `(n, 9)` array.

use super::ChainResults;
use crate::error::{Error, Result};
use crate::results::Status;
use npyz::WriterBuilder;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Summary column names.
pub const COLUMNS: [&str; 9] = [
    "muscle",
    "status",
    "diverged_step",
    "peak_force_N",
    "time_of_peak_s",
    "final_force_N",
    "impulse_Ns",
    "final_v_free_m_per_s",
    "final_l_m_m",
];

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

fn word(s: Status) -> &'static str {
    match s {
        Status::Ok => "ok",
        Status::Diverged { .. } => "diverged",
        Status::InvalidInput => "invalid",
    }
}

fn row(r: &ChainResults, i: usize) -> [f64; 9] {
    let s = &r.summary;
    [
        i as f64,
        r.status[i].code() as f64,
        r.status[i].step() as f64,
        s.peak_force[i],
        s.time_of_peak[i],
        s.final_force[i],
        s.impulse[i],
        s.final_state[0][i],
        s.final_state[1][i],
    ]
}

/// Writes by extension (`.csv`, `.npy`, `.npz`); returns the files written.
pub fn write_results(path: &Path, r: &ChainResults) -> Result<Vec<PathBuf>> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let e = io_err(path);
    match ext.as_deref() {
        Some("csv") => {
            let af = crate::atomic::AtomicFile::create(path)?;
            let mut w = af.writer()?;
            writeln!(w, "{}", COLUMNS.join(",")).map_err(&e)?;
            for i in 0..r.n {
                let v = row(r, i);
                writeln!(
                    w,
                    "{i},{},{},{},{},{},{},{},{}",
                    word(r.status[i]),
                    v[2],
                    v[3],
                    v[4],
                    v[5],
                    v[6],
                    v[7],
                    v[8]
                )
                .map_err(&e)?;
            }
            w.flush().map_err(&e)?;
            drop(w);
            let mut parts = vec![af];
            let mut files = vec![path.to_path_buf()];
            if let Some(tr) = &r.trajectories {
                let stem = path
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or("results");
                let tp = path.with_file_name(format!("{stem}_traj.csv"));
                let e = io_err(&tp);
                let taf = crate::atomic::AtomicFile::create(&tp)?;
                let mut w = taf.writer()?;
                writeln!(w, "muscle,time_s,{}", tr.channels.join(",")).map_err(&e)?;
                let mut line = String::new();
                for i in 0..r.n {
                    for (k, t) in tr.times.iter().enumerate() {
                        line.clear();
                        let _ = write!(line, "{i},{t}");
                        for col in &tr.data {
                            let _ = write!(line, ",{}", col[k * r.n + i]);
                        }
                        writeln!(w, "{line}").map_err(&e)?;
                    }
                }
                w.flush().map_err(&e)?;
                drop(w);
                parts.push(taf);
                files.push(tp.clone());
            }
            // rename only once every part is complete
            for af in parts {
                af.commit()?;
            }
            Ok(files)
        }
        Some("npy") => {
            let af = crate::atomic::AtomicFile::create(path)?;
            let file = af.writer()?;
            let mut w = npyz::WriteOptions::<f64>::new()
                .default_dtype()
                .shape(&[r.n as u64, COLUMNS.len() as u64])
                .writer(file)
                .begin_nd()
                .map_err(&e)?;
            w.extend((0..r.n).flat_map(|i| row(r, i))).map_err(&e)?;
            w.finish().map_err(&e)?;
            af.commit()?;
            Ok(vec![path.to_path_buf()])
        }
        Some("npz") => {
            write_npz(path, r)?;
            Ok(vec![path.to_path_buf()])
        }
        _ => Err(Error::setting(
            "--out",
            format!(
                "cannot tell the format of `{}`: the file name must end in .csv, .npy or .npz",
                path.display()
            ),
        )),
    }
}

fn write_npz(path: &Path, r: &ChainResults) -> Result<()> {
    let e = io_err(path);
    let af = crate::atomic::AtomicFile::create(path)?;
    let mut npz = npyz::npz::NpzWriter::new(af.writer()?);
    let n = r.n as u64;
    let s = &r.summary;
    for (name, col) in [
        ("peak_force", &s.peak_force),
        ("time_of_peak", &s.time_of_peak),
        ("final_force", &s.final_force),
        ("impulse", &s.impulse),
        ("final_v_free", &s.final_state[0]),
        ("final_l_m", &s.final_state[1]),
    ] {
        crate::output::npz_put(&mut npz, name, &[n], col.iter().copied()).map_err(&e)?;
    }
    crate::output::npz_put(&mut npz, "status", &[n], r.status.iter().map(|x| x.code()))
        .map_err(&e)?;
    crate::output::npz_put(
        &mut npz,
        "diverged_step",
        &[n],
        r.status.iter().map(|x| x.step()),
    )
    .map_err(&e)?;
    if let Some(tr) = &r.trajectories {
        let nr = tr.times.len() as u64;
        crate::output::npz_put(&mut npz, "time", &[nr], tr.times.iter().copied()).map_err(&e)?;
        for (c, col) in tr.channels.iter().zip(&tr.data) {
            crate::output::npz_put(&mut npz, c, &[nr, n], col.iter().copied()).map_err(&e)?;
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

/// A short summary for the terminal: one line per muscle (up to 20).
pub fn summary_table(r: &ChainResults, i_m: &[usize]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{} chains of {}, {} output steps of {} s on {} ({}) in {:.3} s",
        r.n,
        super::CHAIN_ID,
        r.steps,
        r.dt,
        r.backend,
        r.device,
        r.seconds
    );
    let _ = writeln!(
        o,
        "{:>6} {:>4} {:>14} {:>14} {:>14} {:>12} {:>12}",
        "muscle", "I_M", "status", "final F [N]", "v_free [m/s]", "l_m [m]", "steps"
    );
    for i in 0..r.n.min(20) {
        let _ = writeln!(
            o,
            "{:>6} {:>4} {:>14} {:>14.6e} {:>14.6} {:>12.6} {:>12}",
            i,
            i_m.get(i).copied().unwrap_or(0),
            r.status[i].label(),
            r.summary.final_force[i],
            r.summary.final_state[0][i],
            r.summary.final_state[1][i],
            r.integrator_steps[i]
        );
    }
    if r.n > 20 {
        let _ = writeln!(o, "… {} more", r.n - 20);
    }
    o
}
