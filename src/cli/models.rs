//! `hillbatch models [ID]`: list the models, or describe one.

use anyhow::Result;
use hillbatch::model::{LoadCurve, ModelId, ModelInfo};

/// Arguments of `hillbatch models`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A model id; without it, list all models.
    id: Option<String>,
}

/// Runs the subcommand.
pub fn main(a: Args) -> Result<()> {
    match a.id {
        None => {
            let w = ModelId::ALL
                .iter()
                .map(|m| m.id().len())
                .max()
                .unwrap_or(0)
                .max(hillbatch::chain::CHAIN_ID.len());
            for m in ModelId::ALL {
                let i = m.info();
                outln!("{:<w$}  {}", i.id, i.title);
                outln!("{:<w$}  source: {}", "", i.source);
            }
            outln!(
                "{:<w$}  Günther et al. 2012 Hill-type CE chain with distributed mass (own engine)",
                hillbatch::chain::CHAIN_ID
            );
            outln!(
                "{:<w$}  source: seed 003_445530c3b5c0eda2.txt; docs/models/gunther2012_chain.md",
                ""
            );
            outln!("\n`hillbatch models ID` describes one model.");
        }
        Some(id) if id == hillbatch::chain::CHAIN_ID => {
            out!("{}", super::chain::describe());
        }
        Some(id) => {
            let m: ModelId = id.parse()?;
            out!("{}", describe(m.info()));
        }
    }
    Ok(())
}

fn fmt_num(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:e}")
    }
}

fn table(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut w: Vec<usize> = head.iter().map(|h| h.len()).collect();
    for r in rows {
        for (k, c) in r.iter().enumerate() {
            w[k] = w[k].max(c.chars().count());
        }
    }
    let line = |cells: Vec<String>| -> String {
        let last = cells.len() - 1;
        let mut s = String::from("  ");
        for (k, c) in cells.into_iter().enumerate() {
            if k == last {
                s.push_str(&c);
            } else {
                s.push_str(&format!("{c:<width$}  ", width = w[k]));
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(head.iter().map(|s| s.to_string()).collect());
    for r in rows {
        out.push_str(&line(r.clone()));
    }
    out
}

fn curve_text(c: &LoadCurve) -> String {
    match c {
        LoadCurve::Constant(v) => format!("constant {}", fmt_num(*v)),
        LoadCurve::Named(n) => format!("\"{n}\""),
        LoadCurve::Table { x, .. } => format!("table of {} points", x.len()),
    }
}

fn describe(i: &ModelInfo) -> String {
    let mut o = String::new();
    o.push_str(&format!("{}: {}\nsource: {}\n", i.id, i.title, i.source));
    let range = match i.drive {
        hillbatch::model::DriveKind::TargetLength => "in m",
        _ => "in [0, 1]",
    };
    o.push_str(&format!(
        "drive: {} path {range}; length path L(t) in m (relative lengths scale by `{}`); force scale `{}`; default substeps {}\n",
        i.drive.name(),
        i.length_param,
        i.force_param,
        i.default_substeps
    ));
    let rows: Vec<Vec<String>> = i
        .params
        .iter()
        .map(|p| {
            vec![
                p.name.to_string(),
                p.unit.to_string(),
                fmt_num(p.default),
                format!(
                    "[{}, {}]{}",
                    fmt_num(p.min),
                    fmt_num(p.max),
                    if p.nonzero { ", != 0" } else { "" }
                ),
                p.doc.to_string(),
            ]
        })
        .collect();
    let quantities = |q: &[hillbatch::model::NamedQuantity]| -> Vec<Vec<String>> {
        q.iter()
            .map(|s| vec![s.name.to_string(), s.unit.to_string(), s.doc.to_string()])
            .collect()
    };
    let sections = [
        (
            "parameters ([params] keys, `--set` names)",
            &["name", "unit", "default", "valid range", "meaning"][..],
            rows,
            false,
        ),
        (
            "states ([initial_state] keys, final_<state> outputs)",
            &["name", "unit", "valid range", "meaning"],
            i.states
                .iter()
                .map(|s| {
                    vec![
                        s.name.to_string(),
                        s.unit.to_string(),
                        format!("[{}, {}]", fmt_num(s.min), fmt_num(s.max)),
                        s.doc.to_string(),
                    ]
                })
                .collect(),
            true,
        ),
        (
            "output channels ([protocol.record] channels)",
            &["name", "unit", "meaning"],
            quantities(i.channels),
            false,
        ),
        (
            "curves (`hillbatch curves --curve NAME`)",
            &["name", "x", "y"],
            i.curves
                .iter()
                .map(|c| vec![c.name.to_string(), c.x.to_string(), c.y.to_string()])
                .collect(),
            false,
        ),
    ];
    // a section that says `none` when empty, or the header alone
    for (title, head, rows, none_when_empty) in sections {
        o.push_str(&format!("\n{title}:\n"));
        if none_when_empty && rows.is_empty() {
            o.push_str("  none\n");
        } else {
            o.push_str(&table(head, &rows));
        }
    }

    o.push_str("\nload-curve slots ([curves] keys):\n");
    if i.curve_slots.is_empty() {
        o.push_str("  none\n");
    } else {
        let rows: Vec<Vec<String>> = i
            .curve_slots
            .iter()
            .map(|s| {
                let forms = std::iter::once("number".to_string())
                    .chain(std::iter::once("{x, y} table".to_string()))
                    .chain(s.allows_named.iter().map(|n| format!("\"{n}\"")))
                    .collect::<Vec<_>>()
                    .join(", ");
                vec![
                    s.name.to_string(),
                    s.x.to_string(),
                    curve_text(&s.default_curve()),
                    forms,
                    s.doc.to_string(),
                ]
            })
            .collect();
        o.push_str(&table(
            &["name", "x", "default", "accepts", "meaning"],
            &rows,
        ));
    }

    o.push_str("\npresets (`preset = NAME`):\n");
    if i.presets.is_empty() {
        o.push_str("  none\n");
    } else {
        for p in i.presets {
            let vals = p
                .values
                .iter()
                .map(|(k, v)| {
                    let unit = i.param_index(k).map(|j| i.params[j].unit).unwrap_or("");
                    format!("{k} = {} {unit}", fmt_num(*v))
                })
                .collect::<Vec<_>>()
                .join(", ");
            o.push_str(&format!("  {}: {}\n    {vals}\n", p.name, p.doc));
        }
    }
    o
}
