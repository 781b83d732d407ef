//! `hillbatch import FILE.osim|FILE.xml [--compiled DUMP.json] [--json]`: the
//! muscles of an OpenSim model, or the muscle actuators of an MJCF (MuJoCo,
//! MyoSuite) model, and the hillbatch parameters they map to.

use anyhow::{Context, Result};
use hillbatch::osim::{ImportedMuscle, OsimImport};
use std::path::PathBuf;

/// Arguments of `hillbatch import`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model file: OpenSim (.osim) or MJCF (MuJoCo/MyoSuite .xml), told apart by its root element.
    file: PathBuf,
    /// MJCF only: MuJoCo's compiled actuator parameters (lengthrange, acc0), written by
    /// `python3 tools/mjcf_compiled.py MODEL.xml DUMP.json`.
    #[arg(long, value_name = "DUMP.json")]
    compiled: Option<PathBuf>,
    /// Print one JSON object per muscle (one a line) instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    let text = hillbatch::error::read_text(&a.file)?;
    if hillbatch::mjcf::is_mjcf(&text) {
        return mjcf(&a);
    }
    if a.compiled.is_some() {
        anyhow::bail!(
            "--compiled is for MJCF models; {} is not one",
            a.file.display()
        );
    }
    let imp = hillbatch::osim::import_osim(&a.file)
        .with_context(|| format!("importing {}", a.file.display()))?;
    if a.json {
        for m in &imp.muscles {
            outln!("{}", muscle_json(m));
        }
        for (name, class) in &imp.skipped {
            let o = serde_json::json!({
                "name": name,
                "class": class,
                "skipped": true,
                "reason": "class not imported (hillbatch imports Thelen2003Muscle, DeGrooteFregly2016Muscle, Millard2012EquilibriumMuscle)",
            });
            outln!("{o}");
        }
    } else {
        out!("{}", table(&imp));
    }
    Ok(())
}

/// Parameters by name as a JSON object.
fn params_json(params: &[(String, f64)]) -> serde_json::Map<String, serde_json::Value> {
    params
        .iter()
        .map(|(n, v)| (n.clone(), serde_json::json!(v)))
        .collect()
}

/// A parameter value as the tables show it (`-` when absent).
fn shown(v: Option<f64>) -> String {
    v.map(|v| format!("{v}")).unwrap_or_else(|| "-".into())
}

/// `model `NAME`, ` for a named model file, else nothing (the tables' first line).
fn model_part(name: &str) -> String {
    if name.is_empty() {
        String::new()
    } else {
        format!("model `{name}`, ")
    }
}

/// The first line of an import's table: `SOURCE: [model `NAME`, ]COUNTS`.
fn header(source: &str, model_name: &str, counts: String) -> String {
    format!("{source}: {}{counts}\n", model_part(model_name))
}

/// Notes numbered in order of first use, so that a note shared by several
/// muscles is printed once below the table.
#[derive(Default)]
struct Notes(Vec<String>);

impl Notes {
    /// The references (`[1][3]`) of a muscle's notes, numbering new ones.
    fn refs<'a>(&mut self, notes: impl IntoIterator<Item = &'a String>) -> String {
        let mut refs = String::new();
        for n in notes {
            let k = match self.0.iter().position(|x| x == n) {
                Some(k) => k,
                None => {
                    self.0.push(n.clone());
                    self.0.len() - 1
                }
            };
            refs.push_str(&format!("[{}]", k + 1));
        }
        refs
    }
    /// The numbered list, or nothing when there is no note.
    fn render(&self) -> String {
        if self.0.is_empty() {
            return String::new();
        }
        let mut o = String::from("notes:\n");
        for (k, n) in self.0.iter().enumerate() {
            o.push_str(&format!("  [{}] {n}\n", k + 1));
        }
        o
    }
}

/// The list of what was skipped under `heading`, two columns `name` and `col`.
fn skipped_table(heading: &str, col: &str, skipped: &[(String, String)]) -> String {
    if skipped.is_empty() {
        return String::new();
    }
    let rows: Vec<Vec<String>> = skipped
        .iter()
        .map(|(n, c)| vec![n.clone(), c.clone()])
        .collect();
    format!("{heading}\n{}", render(&["name", col], &rows))
}

fn muscle_json(m: &ImportedMuscle) -> serde_json::Value {
    let params = params_json(&m.params);
    serde_json::json!({
        "name": m.name,
        "class": m.class,
        "model": m.model.id(),
        "line": m.line,
        "params": params,
        "not_in_model": m.unmapped(m.model),
        "notes": m.notes,
    })
}

fn num(m: &ImportedMuscle, name: &str) -> String {
    shown(m.param(name))
}

fn render(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut w: Vec<usize> = head.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (k, c) in r.iter().enumerate() {
            w[k] = w[k].max(c.chars().count());
        }
    }
    let line = |cells: &[String]| -> String {
        let mut s = String::from("  ");
        for (k, c) in cells.iter().enumerate() {
            s.push_str(c);
            if k + 1 < cells.len() {
                s.push_str(&" ".repeat(w[k] - c.chars().count() + 2));
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(&head.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    for r in rows {
        out.push_str(&line(r));
    }
    out
}

/// The table `hillbatch import` prints, with numbered notes below it.
fn table(imp: &OsimImport) -> String {
    let counts = format!(
        "{} muscle(s) imported, {} skipped",
        imp.muscles.len(),
        imp.skipped.len()
    );
    let mut o = header(&imp.source, &imp.model_name, counts);
    let mut notes = Notes::default();
    let mut rows = Vec::new();
    for m in &imp.muscles {
        let refs = notes.refs(&m.notes);
        rows.push(vec![
            m.name.clone(),
            m.class.clone(),
            m.model.id().to_string(),
            num(m, "F_max"),
            num(m, "l_opt"),
            num(m, "l_slack"),
            num(m, "alpha_opt"),
            num(m, "v_max"),
            format!("{}/{}", num(m, "tau_act"), num(m, "tau_deact")),
            refs,
        ]);
    }
    if !rows.is_empty() {
        o.push_str(&render(
            &[
                "name",
                "class",
                "model",
                "F_max [N]",
                "l_opt [m]",
                "l_slack [m]",
                "alpha_opt [rad]",
                "v_max [l_opt/s]",
                "tau_act/tau_deact [s]",
                "notes",
            ],
            &rows,
        ));
    }
    o.push_str(&notes.render());
    o.push_str(&skipped_table(
        "skipped (class not imported):",
        "class",
        &imp.skipped,
    ));
    o.push_str(
        "path geometry (GeometryPath, wrapping) is not imported: give each muscle's \
         musculotendon length as a length path ([protocol.length] in a spec).\n",
    );
    o
}

fn mjcf(a: &Args) -> Result<()> {
    use hillbatch::mjcf::MjcfMuscle;
    let imp = hillbatch::mjcf::import_mjcf(&a.file, a.compiled.as_deref())
        .with_context(|| format!("importing {}", a.file.display()))?;
    let num = |m: &MjcfMuscle, n: &str| shown(m.param(n));
    if a.json {
        for m in &imp.muscles {
            let params = params_json(&m.params);
            let o = serde_json::json!({
                "name": m.name, "form": m.form, "model": "mujoco", "file": m.file, "line": m.line,
                "params": params, "needs_compiled": m.needs, "notes": m.notes,
            });
            outln!("{o}");
        }
        for (name, why) in &imp.skipped {
            outln!(
                "{}",
                serde_json::json!({"name": name, "skipped": true, "reason": why})
            );
        }
        return Ok(());
    }
    let compiled = imp
        .compiled
        .as_ref()
        .map(|c| format!("; compiled model: {c}"));
    let counts = format!(
        "{} muscle actuator(s) imported (model mujoco), {} other actuator(s) skipped{}",
        imp.muscles.len(),
        imp.skipped.len(),
        compiled.unwrap_or_default()
    );
    let mut o = header(&imp.source, &imp.model_name, counts);
    let mut notes = Notes::default();
    let mut rows = Vec::new();
    for m in &imp.muscles {
        let refs = notes.refs(m.notes.iter().chain(m.needs.iter()));
        let lr = match (m.param("lengthrange_lo"), m.param("lengthrange_span")) {
            (Some(lo), Some(s)) => format!("{lo}-{}", short(lo + s)),
            _ => "needs compiled".into(),
        };
        let range = match (m.param("range_lo"), m.param("range_span")) {
            (Some(lo), Some(s)) => format!("{lo}-{}", short(lo + s)),
            _ => "-".into(),
        };
        rows.push(vec![
            m.name.clone(),
            m.form.clone(),
            format!("{}", m.line),
            m.param("F0")
                .map(|v| format!("{v}"))
                .unwrap_or_else(|| "scale/acc0".into()),
            lr,
            range,
            format!("{}/{}", num(m, "lmin"), num(m, "lmax")),
            num(m, "vmax"),
            num(m, "fpmax"),
            num(m, "fvmax"),
            format!("{}/{}", num(m, "tau_act"), num(m, "tau_deact")),
            if m.needs.is_empty() {
                "yes".into()
            } else {
                "no".into()
            },
            refs,
        ]);
    }
    if !rows.is_empty() {
        o.push_str(&render(
            &[
                "name",
                "form",
                "line",
                "F0 [N]",
                "lengthrange [m]",
                "range",
                "lmin/lmax",
                "vmax [L0/s]",
                "fpmax",
                "fvmax",
                "tau_act/tau_deact [s]",
                "runnable",
                "notes",
            ],
            &rows,
        ));
    }
    o.push_str(&notes.render());
    if imp.muscles.iter().any(|m| !m.needs.is_empty()) {
        o.push_str(
            "muscles marked `runnable: no` need MuJoCo's compiled model: write a dump with \
             `python3 tools/mjcf_compiled.py MODEL.xml compiled.json` and pass --compiled compiled.json\n",
        );
    }
    o.push_str(&skipped_table(
        "skipped (not muscle actuators):",
        "why",
        &imp.skipped,
    ));
    o.push_str(
        "tendon and joint geometry is not imported: give each actuator's length (gear included) \
         as a length path ([protocol.length] in a spec).\n",
    );
    out!("{o}");
    Ok(())
}

/// A sum shown with 9 significant digits (lo + span is not always hi to the last bit).
fn short(x: f64) -> String {
    let s = format!("{x:.8e}");
    s.parse::<f64>().map(|v| format!("{v}")).unwrap_or(s)
}
