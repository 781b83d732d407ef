//! `hillbatch import FILE.osim [--json]`: the muscles of an OpenSim model and
//! the hillbatch parameters they map to.

use anyhow::{Context, Result};
use hillbatch::osim::{ImportedMuscle, OsimImport};
use std::path::PathBuf;

/// Arguments of `hillbatch import`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The OpenSim model file (.osim, XML).
    file: PathBuf,
    /// Print one JSON object per muscle (one a line) instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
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

fn muscle_json(m: &ImportedMuscle) -> serde_json::Value {
    let params: serde_json::Map<String, serde_json::Value> = m
        .params
        .iter()
        .map(|(n, v)| (n.clone(), serde_json::json!(v)))
        .collect();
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
    m.param(name)
        .map(|v| format!("{v}"))
        .unwrap_or_else(|| "-".into())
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
    let mut o = String::new();
    let model = if imp.model_name.is_empty() {
        String::new()
    } else {
        format!("model `{}`, ", imp.model_name)
    };
    o.push_str(&format!(
        "{}: {model}{} muscle(s) imported, {} skipped\n",
        imp.source,
        imp.muscles.len(),
        imp.skipped.len()
    ));
    // notes shared by several muscles are printed once
    let mut notes: Vec<&str> = Vec::new();
    let mut rows = Vec::new();
    for m in &imp.muscles {
        let mut refs = Vec::new();
        for n in &m.notes {
            let k = match notes.iter().position(|x| *x == n.as_str()) {
                Some(k) => k,
                None => {
                    notes.push(n);
                    notes.len() - 1
                }
            };
            refs.push(format!("[{}]", k + 1));
        }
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
            refs.join(""),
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
    if !notes.is_empty() {
        o.push_str("notes:\n");
        for (k, n) in notes.iter().enumerate() {
            o.push_str(&format!("  [{}] {n}\n", k + 1));
        }
    }
    if !imp.skipped.is_empty() {
        o.push_str("skipped (class not imported):\n");
        let rows: Vec<Vec<String>> = imp
            .skipped
            .iter()
            .map(|(n, c)| vec![n.clone(), c.clone()])
            .collect();
        o.push_str(&render(&["name", "class"], &rows));
    }
    o.push_str(
        "path geometry (GeometryPath, wrapping) is not imported: give each muscle's \
         musculotendon length as a length path ([protocol.length] in a spec).\n",
    );
    o
}
