//! Turns each model's card (`src/models/NAME.toml`: its parameters,
//! constants, states, channels, curves, presets and description, as data)
//! into the Rust items the model's file includes with
//! `crate::model_card!("NAME")`: the [`params!`] invocation (index
//! constants, `PARAMS`, `Params<T>`), the named constants, `STATES`,
//! `CHANNELS`, `CURVES`, `PRESETS`, `wgsl_consts()` (the constants that reach
//! the WGSL prelude) and the `INFO` description. The card is the one home
//! of that data; the model's Rust file holds its maths.
//!
//! Card keys (all optional but `id` for a model; a card without `id`, such
//! as `lifemod_common.toml`, yields only its parameters and constants):
//! - `id`, `title`, `source`, `drive` (a `DriveKind` variant),
//!   `length_param`, `force_param`, `default_substeps`: the description;
//! - `shader`: the WGSL files of the module, in order (default
//!   `["NAME.wgsl"]`);
//! - `params_from`: a card whose parameters come first (the LifeMOD muscles
//!   share the Hill parameters);
//! - `params`: `[konst, field, name, unit, default, min, max, nonzero, doc]`
//!   rows (default, min and max are Rust expressions);
//! - `consts`: `{ name, ty, value, wgsl, doc }` rows: a Rust constant
//!   `name: ty = value` (an expression) and, with `wgsl`, the WGSL constant
//!   of that name (f32 for a float type, u32 otherwise); a row without
//!   `name` is a WGSL constant only, of the expression `value`;
//! - `states`, `channels`: `[name, unit, doc]` rows; `curves`:
//!   `[name, x, y]` rows; `presets`: `{ name, doc, values }` rows, `values`
//!   either `[name, expression]` rows or a Rust expression;
//! - `curves_expr`, `curve_slots`, `wgsl_consts_fn`: Rust expressions for
//!   what the model keeps in Rust (a shared curve table, load-curve slots,
//!   a shared constants function).

use std::fmt::Write as _;
use std::path::Path;

use toml::Value;

fn main() {
    let dir = Path::new("src/models");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/models");
    let out = Path::new(&std::env::var("OUT_DIR").expect("OUT_DIR")).join("cards");
    std::fs::create_dir_all(&out).expect("create OUT_DIR/cards");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("read src/models")
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    names.sort();
    for name in &names {
        let card = read_card(dir, name);
        let rust = generate(dir, name, &card);
        let path = out.join(format!("{name}.rs"));
        // write only what changed, so that a rebuild keeps its fingerprints
        if std::fs::read_to_string(&path).ok().as_deref() != Some(rust.as_str()) {
            std::fs::write(&path, rust).expect("write card");
        }
    }
}

fn read_card(dir: &Path, name: &str) -> toml::Table {
    let path = dir.join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.parse::<toml::Table>()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A string field, or a panic naming the card and key.
fn s<'a>(card: &'a toml::Table, name: &str, key: &str) -> Option<&'a str> {
    card.get(key).map(|v| {
        v.as_str()
            .unwrap_or_else(|| panic!("src/models/{name}.toml: `{key}` must be a string"))
    })
}

fn rows<'a>(card: &'a toml::Table, name: &str, key: &str) -> &'a [Value] {
    match card.get(key) {
        None => &[],
        Some(v) => v
            .as_array()
            .unwrap_or_else(|| panic!("src/models/{name}.toml: `{key}` must be an array"))
            .as_slice(),
    }
}

/// The strings of a row of `n` strings.
fn strs<'a>(row: &'a Value, n: usize, name: &str, key: &str) -> Vec<&'a str> {
    let a = row
        .as_array()
        .filter(|a| a.len() == n)
        .unwrap_or_else(|| panic!("src/models/{name}.toml: each `{key}` row has {n} entries"));
    a.iter()
        .map(|v| {
            v.as_str()
                .unwrap_or_else(|| panic!("src/models/{name}.toml: `{key}` {row}: strings only"))
        })
        .collect()
}

fn doc_attrs(out: &mut String, doc: &str) {
    for line in doc.lines() {
        let line = if line.is_empty() { String::new() } else { format!(" {line}") };
        writeln!(out, "#[doc = {line:?}]").unwrap();
    }
}

fn param_rows(dir: &Path, name: &str, card: &toml::Table, out: &mut String) {
    if let Some(from) = s(card, name, "params_from") {
        param_rows(dir, from, &read_card(dir, from), out);
    }
    for row in rows(card, name, "params") {
        let a = row
            .as_array()
            .filter(|a| a.len() == 9)
            .unwrap_or_else(|| panic!("src/models/{name}.toml: each `params` row has 9 entries"));
        let st = |k: usize| {
            a[k].as_str()
                .unwrap_or_else(|| panic!("src/models/{name}.toml: params {row}: entry {k}"))
        };
        let nz = a[7]
            .as_bool()
            .unwrap_or_else(|| panic!("src/models/{name}.toml: params {row}: nonzero is a bool"));
        writeln!(
            out,
            "    {} {} = ({:?}, {:?}, {}, {}, {}, {}, {:?});",
            st(0),
            st(1),
            st(2),
            st(3),
            st(4),
            st(5),
            st(6),
            nz,
            st(8)
        )
        .unwrap();
    }
}

fn quantities(out: &mut String, name: &str, card: &toml::Table, key: &str, ident: &str, what: &str) {
    writeln!(out, "/// The model's {what} (from its card).").unwrap();
    writeln!(out, "pub static {ident}: &[crate::model::NamedQuantity] = &[").unwrap();
    for row in rows(card, name, key) {
        let r = strs(row, 3, name, key);
        writeln!(
            out,
            "    crate::model::NamedQuantity {{ name: {:?}, unit: {:?}, doc: {:?} }},",
            r[0], r[1], r[2]
        )
        .unwrap();
    }
    out.push_str("];\n");
}

/// `include_str!` of a file of `shaders/`, by absolute path (the generated
/// file lives in OUT_DIR).
fn include(file: &str) -> String {
    let root = std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR");
    let path = Path::new(&root).join("shaders").join(file);
    format!("include_str!({:?})", path.display().to_string())
}

fn generate(dir: &Path, name: &str, card: &toml::Table) -> String {
    let mut out = format!("// generated by build.rs from src/models/{name}.toml: do not edit\n");
    // parameters
    if card.contains_key("params") || card.contains_key("params_from") {
        out.push_str("crate::params! {\n");
        param_rows(dir, name, card, &mut out);
        out.push_str("}\n");
    }
    // constants, and the list that reaches WGSL
    let mut wgsl = String::new();
    for row in rows(card, name, "consts") {
        let t = row
            .as_table()
            .unwrap_or_else(|| panic!("src/models/{name}.toml: `consts` rows are tables"));
        let get = |k: &str| t.get(k).and_then(Value::as_str);
        let ty = get("ty").unwrap_or_else(|| panic!("src/models/{name}.toml: {row}: no `ty`"));
        let value =
            get("value").unwrap_or_else(|| panic!("src/models/{name}.toml: {row}: no `value`"));
        let wrap = |v: &str| {
            if ty.starts_with('f') {
                format!("crate::model::WgslConst::F32({v})")
            } else if ty == "u32" {
                format!("crate::model::WgslConst::U32({v})")
            } else {
                format!("crate::model::WgslConst::U32(({v}) as u32)")
            }
        };
        if let Some(konst) = get("name") {
            doc_attrs(&mut out, get("doc").unwrap_or(""));
            writeln!(out, "pub const {konst}: {ty} = {value};").unwrap();
            if let Some(w) = get("wgsl") {
                writeln!(wgsl, "        ({w:?}, {}),", wrap(konst)).unwrap();
            }
        } else {
            let w = get("wgsl")
                .unwrap_or_else(|| panic!("src/models/{name}.toml: {row}: neither name nor wgsl"));
            writeln!(wgsl, "        ({w:?}, {}),", wrap(value)).unwrap();
        }
    }
    let Some(id) = s(card, name, "id") else {
        return out;
    };
    out.push_str(
        "/// The constants of the model's WGSL prelude (from its card).\n\
         pub fn wgsl_consts() -> Vec<(&'static str, crate::model::WgslConst)> {\n    vec![\n",
    );
    out.push_str(&wgsl);
    out.push_str("    ]\n}\n");
    quantities(&mut out, name, card, "states", "STATES", "public state variables");
    quantities(&mut out, name, card, "channels", "CHANNELS", "output channels");
    out.push_str("/// The model's curves (from its card).\n");
    out.push_str("pub static CURVES: &[crate::model::CurveInfo] = &[\n");
    for row in rows(card, name, "curves") {
        let r = strs(row, 3, name, "curves");
        writeln!(
            out,
            "    crate::model::CurveInfo {{ name: {:?}, x: {:?}, y: {:?} }},",
            r[0], r[1], r[2]
        )
        .unwrap();
    }
    out.push_str("];\n");
    out.push_str("/// The model's parameter presets (from its card).\n");
    out.push_str("pub static PRESETS: &[crate::model::Preset] = &[\n");
    for row in rows(card, name, "presets") {
        let t = row
            .as_table()
            .unwrap_or_else(|| panic!("src/models/{name}.toml: `presets` rows are tables"));
        let get = |k: &str| {
            t.get(k)
                .unwrap_or_else(|| panic!("src/models/{name}.toml: preset {row}: no `{k}`"))
        };
        let values = match get("values") {
            Value::String(e) => e.clone(),
            v => {
                let mut e = String::from("&[");
                for pair in v.as_array().into_iter().flatten() {
                    let p = strs(pair, 2, name, "presets.values");
                    write!(e, "({:?}, {}), ", p[0], p[1]).unwrap();
                }
                e + "]"
            }
        };
        writeln!(
            out,
            "    crate::model::Preset {{ name: {:?}, doc: {:?}, values: {values} }},",
            get("name").as_str().expect("preset name"),
            get("doc").as_str().expect("preset doc"),
        )
        .unwrap();
    }
    out.push_str("];\n");
    let shader = match card.get("shader") {
        None => include(&format!("{name}.wgsl")),
        Some(v) => {
            let files: Vec<String> = v
                .as_array()
                .expect("`shader` is an array of WGSL files")
                .iter()
                .map(|f| include(f.as_str().expect("a WGSL file name")))
                .collect();
            format!("concat!({})", files.join(", "))
        }
    };
    let field = |k: &str| s(card, name, k).unwrap_or_else(|| panic!("src/models/{name}.toml: no `{k}`"));
    let substeps = card
        .get("default_substeps")
        .and_then(Value::as_integer)
        .unwrap_or_else(|| panic!("src/models/{name}.toml: `default_substeps` is an integer"));
    writeln!(
        out,
        "static INFO: crate::model::ModelInfo = crate::model::ModelInfo {{\n    \
         id: {id:?},\n    title: {:?},\n    source: {:?},\n    params: &PARAMS,\n    \
         states: STATES,\n    channels: CHANNELS,\n    curves: {},\n    curve_slots: {},\n    \
         drive: crate::model::DriveKind::{},\n    length_param: {:?},\n    force_param: {:?},\n    \
         default_substeps: {substeps},\n    presets: PRESETS,\n    shader: {shader},\n    \
         wgsl_consts: {},\n}};",
        field("title"),
        field("source"),
        s(card, name, "curves_expr").unwrap_or("CURVES"),
        s(card, name, "curve_slots").unwrap_or("&[]"),
        field("drive"),
        field("length_param"),
        field("force_param"),
        s(card, name, "wgsl_consts_fn").unwrap_or("wgsl_consts"),
    )
    .unwrap();
    out
}
