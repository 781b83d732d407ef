//! MuJoCo model import: the muscle actuators of an MJCF file (MuJoCo's XML
//! model format, e.g. a MyoSuite model) as `mujoco` parameter sets.
//!
//! [`import_mjcf`] reads a file (and, optionally, a compiled-model dump, see
//! below); [`from_str`] a string. Both actuator forms are read:
//! `<muscle …>` (MuJoCo's shortcut) and `<general dyntype="muscle"
//! gaintype="muscle" biastype="muscle" …>`. Other actuators (`motor`,
//! `position`, a `general` that is not a muscle in all three types, …) are
//! listed in [`MjcfImport::skipped`].
//!
//! ## How MJCF is resolved (as MuJoCo's XML reader does it)
//!
//! - `<include file="…"/>` is replaced by the children of the included
//!   file's root (`<mujoco>` or `<mujocoinclude>`); the file name is relative
//!   to the directory of the main model file, as in MuJoCo. Messages name the
//!   file and line each element came from.
//! - `<default>` classes: the top-level `<default>` is class `main`; a nested
//!   `<default class="X">` starts from a copy of its parent. Inside a class,
//!   a `<general>` or `<muscle>` element sets that class's actuator defaults.
//!   An actuator starts from the defaults of its `class` attribute, else of
//!   the nearest enclosing `childclass`, else of `main`, and its own
//!   attributes are applied on top.
//! - `<general>`: `dyntype`, `gaintype`, `biastype`, `dynprm`, `gainprm`,
//!   `biasprm` (a shorter list overwrites only its first entries, as in
//!   MuJoCo), `lengthrange`.
//! - `<muscle>` (MuJoCo's `xml_native_reader.cc`): first every entry still
//!   at MuJoCo's global default is replaced by the muscle default
//!   (`timeconst = 0.01 0.04`, `range = 0.75 1.05`, `force = -1`,
//!   `scale = 200`, `lmin = 0.5`, `lmax = 1.6`, `vmax = 1.5`, `fpmax = 1.3`,
//!   `fvmax = 1.2`), then `timeconst` → `dynprm[0..2]`, `tausmooth` →
//!   `dynprm[2]`, `range`, `force`, `scale`, `lmin`, `lmax`, `vmax`, `fpmax`,
//!   `fvmax` → `gainprm[0..9]`; `biasprm` = `gainprm`; the three types
//!   become `muscle`.
//!
//! ## Mapping onto the `mujoco` model ([`crate::models::mujoco`])
//!
//! `F0` = `gainprm[2]` (`force`), `range_lo` = `gainprm[0]`, `range_span` =
//! `gainprm[1] − gainprm[0]`, `lmin`, `lmax`, `vmax`, `fpmax`, `fvmax` =
//! `gainprm[4..9]`, `lengthrange_lo` = `lengthrange[0]`,
//! `lengthrange_span` = `lengthrange[1] − lengthrange[0]`, `tau_act`,
//! `tau_deact`, `tausmooth` = `dynprm[0..3]`. hillbatch's model has one
//! parameter set for gain and bias: a `general` whose `gainprm` and
//! `biasprm` differ in an entry either uses is an error.
//!
//! ## What needs MuJoCo's compiled model
//!
//! `force < 0` means F0 = `scale / acc0`, with `acc0` the actuator's
//! acceleration at `qpos0` (the skeleton's inertia), and a missing
//! `lengthrange` is computed by MuJoCo's compiler by simulation. Neither can
//! be had without the skeleton, so such a muscle is listed with
//! [`MjcfMuscle::needs`] and cannot be run, unless a **compiled-model dump**
//! is given: a JSON file `{"actuators": [{"name", "gainprm", "biasprm",
//! "dynprm", "lengthrange", "acc0", …}]}` written by `tools/mjcf_compiled.py`
//! (its docstring holds the ten-line snippet, `mujoco` from PyPI). With a
//! dump, `lengthrange` and `acc0` come from it (F0 = `scale / max(1e-15,
//! acc0)`, as in `mju_muscleGain`), and the XML's `gainprm`, `biasprm`,
//! `dynprm` must equal the compiled ones (an error otherwise: the dump is of
//! another model or version).
//!
//! ## Errors
//!
//! A value the model cannot take (non-finite, negative, zero where it must
//! be positive, out of range) is an error naming the file, the line of the
//! element that set it (the actuator's or its default class's), the muscle
//! and the MJCF property; so are malformed XML, an unknown class, and a file
//! whose root is not `<mujoco>`. Not modelled (noted): `gear` ≠ 1 (the
//! lengths given to hillbatch are actuator lengths, already × gear),
//! `actlimited`, `forcelimited`, `actearly`.
//!
//! ```
//! let xml = r#"<mujoco model="m">
//!   <default><default class="arm"><muscle timeconst="0.02 0.05"/></default></default>
//!   <actuator>
//!     <muscle name="bic" class="arm" force="300" lengthrange="0.2 0.3" tendon="t"/>
//!     <motor name="m1" joint="j"/>
//!   </actuator></mujoco>"#;
//! let imp = hillbatch::mjcf::from_str(xml, "inline.xml", std::path::Path::new(".")).unwrap();
//! assert_eq!(imp.muscles[0].name, "bic");
//! assert_eq!(imp.muscles[0].param("F0"), Some(300.0));
//! assert_eq!(imp.muscles[0].param("tau_act"), Some(0.02));
//! assert_eq!(imp.muscles[0].param("lmax"), Some(1.6)); // MuJoCo's muscle default
//! assert_eq!(imp.skipped[0].0, "m1");
//! ```

use crate::error::{Error, Result};
use crate::model::ModelId;
use crate::population::{Population, PopulationBuilder};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// MuJoCo's `mjMINVAL`.
const MJ_MINVAL: f64 = 1.0e-15;
/// Deepest `<include>` nesting followed (a guard against include loops).
const MAX_INCLUDE_DEPTH: usize = 32;

/// One imported muscle actuator.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfMuscle {
    /// The actuator's `name` (or `muscle_<i>` when it has none).
    pub name: String,
    /// `muscle` or `general`.
    pub form: String,
    /// The file the actuator element is in.
    pub file: String,
    /// Its line (1-based).
    pub line: u32,
    /// `mujoco` parameters by name, in the model's order.
    pub params: Vec<(String, f64)>,
    /// What it still needs from MuJoCo's compiled model to run (empty: runnable).
    pub needs: Vec<String>,
    /// What was defaulted, approximated or left out.
    pub notes: Vec<String>,
}

impl MjcfMuscle {
    /// A parameter value by name.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

/// The muscle actuators of one MJCF model (`skipped`: the other actuators,
/// `(name, why)`).
pub type MjcfImport = super::Imported<MjcfMuscle>;

/// An element after `<include>` resolution, with where it came from.
#[derive(Debug)]
struct El {
    tag: String,
    attrs: Vec<(String, String)>,
    kids: Vec<El>,
    file: Rc<str>,
    line: u32,
}

impl El {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
}

fn err_at(file: &str, line: u32, msg: String) -> Error {
    Error::setting(file, format!("line {line}: {msg}"))
}

/// True if `xml`'s root element is `<mujoco>` (an MJCF model).
pub fn is_mjcf(xml: &str) -> bool {
    roxmltree::Document::parse(xml).is_ok_and(|d| d.root_element().has_tag_name("mujoco"))
}

/// Reads and imports an MJCF file; `compiled`: a compiled-model dump (see
/// the module docs).
pub fn import_mjcf(path: impl AsRef<Path>, compiled: Option<&Path>) -> Result<MjcfImport> {
    let path = path.as_ref();
    let text = read(path)?;
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut imp = from_str(&text, &path.display().to_string(), &dir)?;
    if let Some(c) = compiled {
        apply_compiled(&mut imp, c)?;
    }
    Ok(imp)
}

fn read(path: &Path) -> Result<String> {
    crate::error::read_text(path)
}

fn parse_el(xml: &str, file: &str, dir: &Path, depth: usize, root_ok: &[&str]) -> Result<El> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| {
        let p = e.pos();
        err_at(file, p.row, format!("malformed XML: {e}"))
    })?;
    let root = doc.root_element();
    let tag = root.tag_name().name();
    if !root_ok.contains(&tag) {
        return Err(err_at(
            file,
            doc.text_pos_at(root.range().start).row,
            format!(
                "the root element is <{tag}>, not <{}>: not an MJCF (MuJoCo) model",
                root_ok.join("> or <")
            ),
        ));
    }
    let file: Rc<str> = Rc::from(file);
    convert(&doc, root, &file, dir, depth)
}

fn convert(
    doc: &roxmltree::Document,
    n: roxmltree::Node,
    file: &Rc<str>,
    dir: &Path,
    depth: usize,
) -> Result<El> {
    let line = doc.text_pos_at(n.range().start).row;
    let mut kids = Vec::new();
    for c in n.children().filter(|c| c.is_element()) {
        if c.has_tag_name("include") {
            let cl = doc.text_pos_at(c.range().start).row;
            let Some(f) = c.attribute("file") else {
                return Err(err_at(file, cl, "<include> has no `file` attribute".into()));
            };
            if depth >= MAX_INCLUDE_DEPTH {
                return Err(err_at(
                    file,
                    cl,
                    format!("<include file=\"{f}\">: includes nested deeper than {MAX_INCLUDE_DEPTH} (a loop?)"),
                ));
            }
            let p: PathBuf = dir.join(f);
            let text = read(&p).map_err(|e| {
                err_at(file, cl, format!("<include file=\"{f}\">: {e} (MuJoCo takes include paths relative to the main model file)"))
            })?;
            let inc = parse_el(
                &text,
                &p.display().to_string(),
                dir,
                depth + 1,
                &["mujoco", "mujocoinclude"],
            )?;
            kids.extend(inc.kids);
        } else {
            kids.push(convert(doc, c, file, dir, depth)?);
        }
    }
    Ok(El {
        tag: n.tag_name().name().to_string(),
        attrs: n
            .attributes()
            .map(|a| (a.name().to_string(), a.value().to_string()))
            .collect(),
        kids,
        file: file.clone(),
        line,
    })
}

/// Where a slot's value was set: (file, line, property as written).
type Src = (Rc<str>, u32, String);

/// MuJoCo's actuator fields that matter here, with provenance per slot.
#[derive(Debug, Clone)]
struct Act {
    dyntype: String,
    gaintype: String,
    biastype: String,
    dynprm: [f64; 10],
    gainprm: [f64; 10],
    biasprm: [f64; 10],
    lengthrange: [f64; 2],
    /// key: `dynprm0`, `gainprm3`, `biasprm3`, `lengthrange0`, ...
    src: HashMap<String, Src>,
    /// Attributes that are read and not modelled (noted): name → value.
    other: Vec<(String, String)>,
}

impl Default for Act {
    /// MuJoCo's global actuator defaults.
    fn default() -> Self {
        let mut dynprm = [0.0; 10];
        dynprm[0] = 1.0;
        let mut gainprm = [0.0; 10];
        gainprm[0] = 1.0;
        Act {
            dyntype: "none".into(),
            gaintype: "fixed".into(),
            biastype: "none".into(),
            dynprm,
            gainprm,
            biasprm: [0.0; 10],
            lengthrange: [0.0; 2],
            src: HashMap::new(),
            other: Vec::new(),
        }
    }
}

/// The muscle shortcut's attributes: (name, array, first slot, count).
const MUSCLE_ATTRS: &[(&str, &str, usize, usize)] = &[
    ("timeconst", "dynprm", 0, 2),
    ("tausmooth", "dynprm", 2, 1),
    ("range", "gainprm", 0, 2),
    ("force", "gainprm", 2, 1),
    ("scale", "gainprm", 3, 1),
    ("lmin", "gainprm", 4, 1),
    ("lmax", "gainprm", 5, 1),
    ("vmax", "gainprm", 6, 1),
    ("fpmax", "gainprm", 7, 1),
    ("fvmax", "gainprm", 8, 1),
];

/// Attributes read and not modelled.
const NOT_MODELLED: &[&str] = &[
    "gear",
    "actlimited",
    "forcelimited",
    "actearly",
    "forcerange",
];

fn numbers(el: &El, key: &str, max: usize) -> Result<Option<Vec<f64>>> {
    let Some(v) = el.attr(key) else {
        return Ok(None);
    };
    let who = el
        .attr("name")
        .map(|n| format!("`{n}`"))
        .unwrap_or_else(|| format!("<{}>", el.tag));
    let mut out = Vec::new();
    for w in v.split_whitespace() {
        let x: f64 = w.parse().map_err(|_| {
            err_at(
                &el.file,
                el.line,
                format!("{who}, property `{key}`: expected numbers, got `{v}`"),
            )
        })?;
        out.push(x);
    }
    if out.is_empty() || out.len() > max {
        return Err(err_at(
            &el.file,
            el.line,
            format!(
                "{who}, property `{key}`: expected {} number(s), got `{v}`",
                if max == 1 {
                    "1".into()
                } else {
                    format!("1 to {max}")
                }
            ),
        ));
    }
    Ok(Some(out))
}

impl Act {
    fn arr(&mut self, which: &str) -> &mut [f64] {
        match which {
            "dynprm" => &mut self.dynprm,
            "gainprm" => &mut self.gainprm,
            "biasprm" => &mut self.biasprm,
            _ => &mut self.lengthrange,
        }
    }
    fn set(&mut self, el: &El, which: &str, first: usize, vals: &[f64], prop: &str) {
        for (k, v) in vals.iter().enumerate() {
            self.arr(which)[first + k] = *v;
            let label = if vals.len() > 1 {
                format!("{prop}[{k}]")
            } else {
                prop.to_string()
            };
            self.src.insert(
                format!("{which}{}", first + k),
                (el.file.clone(), el.line, label),
            );
        }
    }
    /// Applies a `<general>` or `<muscle>` element (in a default class or an actuator).
    fn apply(&mut self, el: &El) -> Result<()> {
        for k in NOT_MODELLED {
            if let Some(v) = el.attr(k) {
                self.other.retain(|(n, _)| n != k);
                self.other.push((k.to_string(), v.to_string()));
            }
        }
        if let Some(v) = numbers(el, "lengthrange", 2)? {
            if v.len() != 2 {
                return Err(err_at(
                    &el.file,
                    el.line,
                    "property `lengthrange`: expected 2 numbers".into(),
                ));
            }
            self.set(el, "lengthrange", 0, &v, "lengthrange");
        }
        match el.tag.as_str() {
            "general" => {
                for (k, field) in [("dyntype", 0), ("gaintype", 1), ("biastype", 2)] {
                    if let Some(v) = el.attr(k) {
                        let f = match field {
                            0 => &mut self.dyntype,
                            1 => &mut self.gaintype,
                            _ => &mut self.biastype,
                        };
                        *f = v.trim().to_string();
                    }
                }
                for which in ["dynprm", "gainprm", "biasprm"] {
                    if let Some(v) = numbers(el, which, 10)? {
                        self.set(el, which, 0, &v, which);
                    }
                }
            }
            "muscle" => {
                // entries still at the global default get the muscle defaults
                let md: [(&str, usize, f64, f64); 11] = [
                    ("dynprm", 0, 1.0, 0.01),
                    ("dynprm", 1, 0.0, 0.04),
                    ("gainprm", 0, 1.0, 0.75),
                    ("gainprm", 1, 0.0, 1.05),
                    ("gainprm", 2, 0.0, -1.0),
                    ("gainprm", 3, 0.0, 200.0),
                    ("gainprm", 4, 0.0, 0.5),
                    ("gainprm", 5, 0.0, 1.6),
                    ("gainprm", 6, 0.0, 1.5),
                    ("gainprm", 7, 0.0, 1.3),
                    ("gainprm", 8, 0.0, 1.2),
                ];
                for (which, k, global, muscle) in md {
                    if self.arr(which)[k] == global {
                        self.arr(which)[k] = muscle;
                        self.src.remove(&format!("{which}{k}"));
                    }
                }
                for (attr, which, first, count) in MUSCLE_ATTRS {
                    if let Some(v) = numbers(el, attr, *count)? {
                        if v.len() != *count {
                            return Err(err_at(
                                &el.file,
                                el.line,
                                format!("property `{attr}`: expected {count} numbers"),
                            ));
                        }
                        self.set(el, which, *first, &v, attr);
                    }
                }
                self.dyntype = "muscle".into();
                self.gaintype = "muscle".into();
                self.biastype = "muscle".into();
                self.biasprm = self.gainprm;
                for k in 0..10 {
                    if let Some(s) = self.src.get(&format!("gainprm{k}")).cloned() {
                        self.src.insert(format!("biasprm{k}"), s);
                    } else {
                        self.src.remove(&format!("biasprm{k}"));
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// Actuator element names MuJoCo knows.
const ACTUATOR_TAGS: &[&str] = &[
    "general",
    "muscle",
    "motor",
    "position",
    "velocity",
    "intvelocity",
    "damper",
    "cylinder",
    "adhesion",
    "plugin",
];

fn collect_defaults(
    el: &El,
    parent: &Act,
    out: &mut HashMap<String, Act>,
    top: bool,
) -> Result<()> {
    let class = match el.attr("class") {
        Some(c) => c.to_string(),
        None if top => "main".to_string(),
        None => {
            return Err(err_at(
                &el.file,
                el.line,
                "a nested <default> needs a `class` attribute".into(),
            ))
        }
    };
    let mut act = parent.clone();
    for k in &el.kids {
        if k.tag == "general" || k.tag == "muscle" {
            act.apply(k)?;
        }
    }
    for k in el.kids.iter().filter(|k| k.tag == "default") {
        collect_defaults(k, &act, out, false)?;
    }
    out.insert(class, act);
    Ok(())
}

/// Imports the muscle actuators of MJCF text; `name` names it in messages,
/// `dir` is where `<include>` files are looked up (the main file's directory).
pub fn from_str(xml: &str, name: &str, dir: &Path) -> Result<MjcfImport> {
    let root = parse_el(xml, name, dir, 0, &["mujoco"])?;
    let mut defaults: HashMap<String, Act> = HashMap::new();
    defaults.insert("main".into(), Act::default());
    for d in root.kids.iter().filter(|k| k.tag == "default") {
        let base = defaults.get("main").cloned().unwrap_or_default();
        collect_defaults(d, &base, &mut defaults, true)?;
    }
    let mut muscles = Vec::new();
    let mut skipped = Vec::new();
    // actuators, with the childclass of their enclosing elements
    fn walk<'a>(el: &'a El, cc: Option<&'a str>, out: &mut Vec<(&'a El, Option<&'a str>)>) {
        let cc = el.attr("childclass").or(cc);
        for k in &el.kids {
            if el.tag == "actuator" && ACTUATOR_TAGS.contains(&k.tag.as_str()) {
                out.push((k, k.attr("childclass").or(cc)));
            } else if k.tag != "default" {
                walk(k, cc, out);
            }
        }
    }
    let mut acts = Vec::new();
    walk(&root, None, &mut acts);
    for (el, cc) in acts {
        let class = el.attr("class").or(cc).unwrap_or("main");
        let Some(base) = defaults.get(class) else {
            return Err(err_at(
                &el.file,
                el.line,
                format!(
                    "actuator {}: unknown default class `{class}`",
                    el.attr("name").unwrap_or("(unnamed)")
                ),
            ));
        };
        let mut act = base.clone();
        act.apply(el)?;
        let label = el
            .attr("name")
            .map(str::to_string)
            .unwrap_or_else(|| format!("(unnamed {} at {}:{})", el.tag, el.file, el.line));
        let is_muscle = (el.tag == "general" || el.tag == "muscle")
            && act.dyntype == "muscle"
            && act.gaintype == "muscle"
            && act.biastype == "muscle";
        if !is_muscle {
            let why = if el.tag == "general" {
                format!(
                    "general actuator with dyntype={}, gaintype={}, biastype={} (a muscle needs all three = muscle)",
                    act.dyntype, act.gaintype, act.biastype
                )
            } else {
                format!("{} actuator, not a muscle", el.tag)
            };
            skipped.push((label, why));
            continue;
        }
        let name = el
            .attr("name")
            .map(str::to_string)
            .unwrap_or_else(|| format!("muscle_{}", muscles.len()));
        if let Some(prev) = muscles.iter().find(|m: &&MjcfMuscle| m.name == name) {
            return Err(err_at(
                &el.file,
                el.line,
                format!(
                    "two actuators are named `{name}` (the other at {}:{}): MuJoCo requires unique names",
                    prev.file, prev.line
                ),
            ));
        }
        muscles.push(map_muscle(el, &act, name)?);
    }
    Ok(MjcfImport {
        source: name.to_string(),
        model_name: root.attr("model").unwrap_or("").to_string(),
        muscles,
        skipped,
        compiled: None,
    })
}

/// Where a value came from, for a message: `file line N, property P` (or the default).
fn whence(act: &Act, key: &str, el: &El, default_prop: &str) -> (String, u32, String, bool) {
    match act.src.get(key) {
        Some((f, l, p)) => (f.to_string(), *l, p.clone(), true),
        None => (
            el.file.to_string(),
            el.line,
            default_prop.to_string(),
            false,
        ),
    }
}

fn map_muscle(el: &El, act: &Act, name: String) -> Result<MjcfMuscle> {
    let info = ModelId::Mujoco.info();
    let (g, b, d, lr) = (act.gainprm, act.biasprm, act.dynprm, act.lengthrange);
    let general = el.tag == "general";
    let prop = |k: usize| -> String {
        let muscle_name = MUSCLE_ATTRS
            .iter()
            .find(|(_, w, f, c)| *w == "gainprm" && k >= *f && k < f + c)
            .map(|(a, _, f, c)| {
                if *c > 1 {
                    format!("{a}[{}]", k - f)
                } else {
                    a.to_string()
                }
            })
            .unwrap_or_default();
        if general {
            format!("gainprm[{k}] ({muscle_name})")
        } else {
            muscle_name
        }
    };
    // gain and bias must agree in the entries both use
    if general {
        for k in [0usize, 1, 2, 3, 5] {
            if g[k] != b[k] {
                let (f, l, _, _) = whence(act, &format!("biasprm{k}"), el, "biasprm");
                return Err(err_at(
                    &f,
                    l,
                    format!(
                        "muscle `{name}`: gainprm[{k}] = {} but biasprm[{k}] = {}: hillbatch's mujoco model has one parameter set for gain and bias",
                        g[k], b[k]
                    ),
                ));
            }
        }
    }
    let mut notes = Vec::new();
    let mut needs = Vec::new();
    // (param, value, src key, the MJCF value as written)
    let mut params: Vec<(String, f64, String, f64)> = Vec::new();
    let force = g[2];
    if force < 0.0 {
        needs.push(format!(
            "force = {force} < 0 means F0 = scale/acc0 (scale = {}), and acc0 comes from MuJoCo's compiled model",
            g[3]
        ));
    } else {
        params.push(("F0".into(), force, "gainprm2".into(), force));
    }
    if lr[0] < lr[1] {
        params.push(("lengthrange_lo".into(), lr[0], "lengthrange0".into(), lr[0]));
        params.push((
            "lengthrange_span".into(),
            lr[1] - lr[0],
            "lengthrange1".into(),
            lr[1],
        ));
    } else if act.src.contains_key("lengthrange0") {
        let (f, l, _, _) = whence(act, "lengthrange0", el, "lengthrange");
        return Err(err_at(
            &f,
            l,
            format!(
                "muscle `{name}`, property `lengthrange`: expected lo < hi, got {} {}",
                lr[0], lr[1]
            ),
        ));
    } else {
        needs.push("no lengthrange: MuJoCo's compiler computes it from the skeleton".to_string());
    }
    params.push(("range_lo".into(), g[0], "gainprm0".into(), g[0]));
    params.push(("range_span".into(), g[1] - g[0], "gainprm1".into(), g[1]));
    for (k, p) in [
        (4, "lmin"),
        (5, "lmax"),
        (6, "vmax"),
        (7, "fpmax"),
        (8, "fvmax"),
    ] {
        params.push((p.into(), g[k], format!("gainprm{k}"), g[k]));
    }
    params.push(("tau_act".into(), d[0], "dynprm0".into(), d[0]));
    params.push(("tau_deact".into(), d[1], "dynprm1".into(), d[1]));
    params.push(("tausmooth".into(), d[2], "dynprm2".into(), d[2]));

    let mut defaulted = Vec::new();
    for (p, v, key, raw) in &params {
        let k = info.param_index(p).expect("mujoco parameter");
        let default_prop = match key.as_str() {
            "dynprm0" if !general => "timeconst[0]".to_string(),
            "dynprm1" if !general => "timeconst[1]".to_string(),
            "dynprm2" if !general => "tausmooth".to_string(),
            "lengthrange0" | "lengthrange1" => "lengthrange".to_string(),
            k if k.starts_with("gainprm") => prop(k[7..].parse().unwrap_or(0)),
            k => {
                let digits = k.trim_start_matches(|c: char| c.is_ascii_alphabetic());
                format!("{}[{digits}]", &k[..k.len() - digits.len()])
            }
        };
        let (f, l, property, given) = whence(act, key, el, &default_prop);
        if let Err(why) = info.check_param(k, *v) {
            let what = match p.as_str() {
                "range_span" => format!("range[1] − range[0] ({p})"),
                "lengthrange_span" => format!("lengthrange[1] − lengthrange[0] ({p})"),
                _ => p.clone(),
            };
            return Err(err_at(
                &f,
                l,
                format!(
                    "muscle `{name}`, property `{property}` ({what}{}): {why}",
                    if given { "" } else { ", MuJoCo's default" }
                ),
            ));
        }
        if !given {
            defaulted.push(format!("{default_prop} = {raw}"));
        }
    }
    if !defaulted.is_empty() {
        notes.push(format!(
            "not in the file, MuJoCo defaults used: {}",
            defaulted.join(", ")
        ));
    }
    for (k, v) in &act.other {
        let modelled = match k.as_str() {
            "gear" => {
                v.split_whitespace()
                    .next()
                    .and_then(|x| x.parse::<f64>().ok())
                    == Some(1.0)
            }
            "actlimited" | "forcelimited" => v == "false",
            "actearly" => v == "false",
            _ => false,
        };
        if !modelled {
            notes.push(format!(
                "{k} = \"{v}\" not modelled{}",
                if k == "gear" {
                    " (give actuator lengths, which include the gear)"
                } else {
                    ""
                }
            ));
        }
    }
    let mut out: Vec<(String, f64)> = params.into_iter().map(|(p, v, _, _)| (p, v)).collect();
    out.sort_by_key(|(n, _)| info.param_index(n).unwrap_or(usize::MAX));
    Ok(MjcfMuscle {
        name,
        form: el.tag.clone(),
        file: el.file.to_string(),
        line: el.line,
        params: out,
        needs,
        notes,
    })
}

#[derive(serde::Deserialize)]
struct Dump {
    actuators: Vec<DumpAct>,
}

#[derive(serde::Deserialize)]
struct DumpAct {
    name: Option<String>,
    gainprm: Vec<f64>,
    biasprm: Vec<f64>,
    dynprm: Vec<f64>,
    lengthrange: Vec<f64>,
    acc0: f64,
}

/// Takes `lengthrange` and `acc0` from a compiled-model dump (see the module docs).
pub fn apply_compiled(imp: &mut MjcfImport, path: &Path) -> Result<()> {
    let src = path.display().to_string();
    let text = read(path)?;
    let dump: Dump = serde_json::from_str(&text).map_err(|e| {
        Error::setting(
            src.as_str(),
            format!(
                "line {}: not a compiled-model dump (tools/mjcf_compiled.py writes one): {e}",
                e.line()
            ),
        )
    })?;
    let info = ModelId::Mujoco.info();
    for m in &mut imp.muscles {
        let Some(a) = dump
            .actuators
            .iter()
            .find(|a| a.name.as_deref() == Some(&m.name))
        else {
            return Err(Error::setting(
                src.as_str(),
                format!(
                    "has no actuator `{}` ({}:{}): is it a dump of this model?",
                    m.name, m.file, m.line
                ),
            ));
        };
        if a.gainprm.len() < 9
            || a.biasprm.len() < 9
            || a.dynprm.len() < 3
            || a.lengthrange.len() != 2
        {
            return Err(Error::setting(
                src.as_str(),
                format!(
                    "actuator `{}`: gainprm/biasprm/dynprm/lengthrange too short",
                    m.name
                ),
            ));
        }
        // the XML's values must be the compiled ones
        let g = &a.gainprm;
        let check = [
            ("range_lo", g[0], "gainprm[0]"),
            ("range_span", g[1] - g[0], "gainprm[1] - gainprm[0]"),
            ("lmin", g[4], "gainprm[4]"),
            ("lmax", g[5], "gainprm[5]"),
            ("vmax", g[6], "gainprm[6]"),
            ("fpmax", g[7], "gainprm[7]"),
            ("fvmax", g[8], "gainprm[8]"),
            ("tau_act", a.dynprm[0], "dynprm[0]"),
            ("tau_deact", a.dynprm[1], "dynprm[1]"),
            ("tausmooth", a.dynprm[2], "dynprm[2]"),
        ];
        for (p, v, what) in check {
            if m.param(p) != Some(v) {
                return Err(Error::setting(
                    src.as_str(),
                    format!(
                        "actuator `{}`: compiled {what} = {v} but the XML ({}:{}) gives {p} = {:?}: the dump is of another model or MuJoCo version",
                        m.name, m.file, m.line, m.param(p)
                    ),
                ));
            }
        }
        fn set(params: &mut Vec<(String, f64)>, name: &str, v: f64) {
            match params.iter_mut().find(|(n, _)| n == name) {
                Some(slot) => slot.1 = v,
                None => params.push((name.to_string(), v)),
            }
        }
        if g[2] < 0.0 {
            let f0 = g[3] / a.acc0.max(MJ_MINVAL);
            set(&mut m.params, "F0", f0);
            m.notes.push(format!(
                "F0 = scale/acc0 = {}/{} = {f0} N (compiled model {src})",
                g[3], a.acc0
            ));
        } else if m.param("F0") != Some(g[2]) {
            return Err(Error::setting(
                src.as_str(),
                format!(
                    "actuator `{}`: compiled force {} differs from the XML's {:?}",
                    m.name,
                    g[2],
                    m.param("F0")
                ),
            ));
        }
        let (lo, hi) = (a.lengthrange[0], a.lengthrange[1]);
        if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            return Err(Error::setting(
                src.as_str(),
                format!(
                    "actuator `{}`: compiled lengthrange {lo} {hi} is empty",
                    m.name
                ),
            ));
        }
        if m.param("lengthrange_lo").is_none() {
            m.notes.push(format!(
                "lengthrange = {lo} {hi} from the compiled model {src}"
            ));
        }
        set(&mut m.params, "lengthrange_lo", lo);
        set(&mut m.params, "lengthrange_span", hi - lo);
        m.needs.clear();
        for (p, v) in &m.params {
            let k = info.param_index(p).expect("mujoco parameter");
            if let Err(why) = info.check_param(k, *v) {
                return Err(Error::setting(
                    src.as_str(),
                    format!(
                        "actuator `{}` ({}:{}), compiled {p}: {why}",
                        m.name, m.file, m.line
                    ),
                ));
            }
        }
        m.params
            .sort_by_key(|(n, _)| info.param_index(n).unwrap_or(usize::MAX));
    }
    imp.compiled = Some(src);
    Ok(())
}

impl MjcfImport {
    /// The muscles named in `names` (all for `None`), in that order.
    pub fn select(&self, names: Option<&[&str]>) -> Result<Vec<&MjcfMuscle>> {
        let none = "no muscle actuator (<muscle>, or <general> with dyntype, gaintype and biastype = muscle)";
        let skipped_all: Vec<&str> = self.skipped.iter().map(|(n, _)| n.as_str()).collect();
        super::select_named(
            &self.muscles,
            |m| m.name.as_str(),
            names,
            ("mjcf.muscles", &self.source, "muscle actuator"),
            (none.to_string(), skipped_all.join(", ")),
            |n| {
                let (_, why) = self.skipped.iter().find(|(s, _)| s == n)?;
                Some(format!("`{n}` is not a muscle: {why}"))
            },
        )
    }

    /// A `mujoco` population builder for the selected muscles; a muscle that
    /// still needs the compiled model is an error naming it and the way out.
    pub fn builder(&self, names: Option<&[&str]>) -> Result<(PopulationBuilder, Vec<String>)> {
        let sel = self.select(names)?;
        if let Some(m) = sel.iter().find(|m| !m.needs.is_empty()) {
            return Err(err_at(
                &m.file,
                m.line,
                format!(
                    "muscle `{}` cannot run without MuJoCo's compiled model: {}. Write a dump with \
                     `python3 tools/mjcf_compiled.py MODEL.xml compiled.json` and give it \
                     ([mjcf] compiled = \"compiled.json\", or `hillbatch import --compiled`)",
                    m.name,
                    m.needs.join("; ")
                ),
            ));
        }
        let info = ModelId::Mujoco.info();
        let mut b = Population::builder(ModelId::Mujoco, sel.len());
        for spec in info.params {
            let vals: Vec<f64> = sel
                .iter()
                .map(|m| m.param(spec.name).unwrap_or(spec.default))
                .collect();
            b = b.set_each(spec.name, vals);
        }
        Ok((b, sel.iter().map(|m| m.name.clone()).collect()))
    }

    /// A `mujoco` population of the selected muscles (all for `None`).
    pub fn population(&self, names: Option<&[&str]>) -> Result<Population> {
        let (b, n) = self.builder(names)?;
        b.build().map_err(|e| e.name_muscle("MuJoCo actuator", &n))
    }
}
