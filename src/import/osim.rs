//! OpenSim model import: the muscles of an `.osim` file (OpenSim's XML model
//! format) as hillbatch parameter sets.
//!
//! [`import_osim`] reads a file, [`from_str`] a string. Every element under
//! the document whose name is a muscle class is looked at, wherever it sits
//! (`ForceSet/objects` in practice); elements inside `<defaults>` are not
//! muscles but templates (see below). Three classes are imported:
//!
//! | OpenSim class                  | hillbatch model | how                                      |
//! |--------------------------------|-----------------|------------------------------------------|
//! | `Thelen2003Muscle`             | `thelen2003`    | same model                               |
//! | `DeGrooteFregly2016Muscle`     | `degroote2016`  | same model                               |
//! | `Millard2012EquilibriumMuscle` | `millard2012`   | same model, curve parameters included    |
//!
//! Every other element whose name ends in `Muscle` or `Muscle_Deprecated`, and
//! the known muscle-like actuators (`McKibbenActuator`), is listed in
//! [`OsimImport::skipped`] with its class, e.g. `RigidTendonMuscle`,
//! `Schutte1993Muscle_Deprecated`, `Millard2012AccelerationMuscle`.
//!
//! ## Fields read (direct children of the muscle element) and their defaults
//!
//! A field missing from a muscle takes, in this order, the value of the
//! same-class template in the document's `<defaults>` section (OpenSim
//! registers those as the default objects of their class before it reads the
//! model), else OpenSim 4.x's own default (from the classes'
//! `constructProperties`), listed here. Each muscle's notes name the fields
//! that were defaulted.
//!
//! All classes (OpenSim `Muscle`): `max_isometric_force` → `F_max` (1000 N),
//! `optimal_fiber_length` → `l_opt` (0.1 m), `tendon_slack_length` →
//! `l_slack` (0.2 m), `pennation_angle_at_optimal` → `alpha_opt` (0 rad),
//! `max_contraction_velocity` → `v_max` (10 l_opt/s).
//!
//! `Thelen2003Muscle`: `activation_time_constant` → `tau_act` (0.015 s),
//! `deactivation_time_constant` → `tau_deact` (0.050 s), `FmaxTendonStrain` →
//! `e0_T` (0.04), `FmaxMuscleStrain` → `e0_M` (0.6), `KshapeActive` →
//! `k_active` (0.45), `KshapePassive` → `k_passive` (5.0), `Af` → `A_f`
//! (0.25), `Flen` → `F_len` (1.4), `minimum_activation` → `a_min` (0.01),
//! `fv_linear_extrap_threshold` → `fv_linear` (0.95), `maximum_pennation_angle`
//! → `alpha_max` (acos(0.1) ≈ 1.4706 rad). (OpenSim 3.x used
//! FmaxTendonStrain 0.033 and Flen 1.8 as defaults; a file that leaves them
//! out gets 4.x's values, as it would in OpenSim 4.)
//!
//! `DeGrooteFregly2016Muscle`: `activation_time_constant` → `tau_act`
//! (0.015 s), `deactivation_time_constant` → `tau_deact` (0.060 s),
//! `tendon_strain_at_one_norm_force` → `e0_T` (0.049),
//! `passive_fiber_strain_at_one_norm_force` → `e0_M` (0.6),
//! `active_force_width_scale` → `fl_width` (1.0), `fiber_damping` →
//! `fiber_damping` (0.0), `activation_dynamics_smoothing` → `b_act` (0.1,
//! OpenSim's default, the published model's value), `ignore_tendon_compliance`
//! → `rigid_tendon` (false → 0). OpenSim's DeGroote muscle has no minimum
//! activation, so `a_min` is set to 0 (the model's own default, 0.01, is for
//! hand-built populations; at a → 0 its velocity solve's damping floor
//! keeps the compliant tendon stable).
//!
//! `Millard2012EquilibriumMuscle` → `millard2012`: `activation_time_constant`
//! → `tau_act` (0.010 s), `deactivation_time_constant` → `tau_deact`
//! (0.040 s), `minimum_activation` → `a_min` (0.01) (OpenSim 3.x files keep
//! these three inside a `MuscleFirstOrderActivationDynamicModel` child; both
//! places are read), `fiber_damping` (0.1), `ignore_tendon_compliance` →
//! `rigid_tendon`, `maximum_pennation_angle` → `alpha_max` (acos 0.1), and
//! every parameter of the four curve objects, from the muscle's
//! `<ActiveForceLengthCurve>`, `<ForceVelocityCurve>`,
//! `<FiberForceLengthCurve>` and `<TendonForceLengthCurve>` children
//! ([`MILLARD_CURVE_FIELDS`]; OpenSim's defaults where absent; the optional
//! stiffness/curviness properties left empty mean OpenSim's fitted curve,
//! `fpe_k_iso` = `tfl_k_iso` = 0). `max_eccentric_velocity_force_multiplier`
//! is stored as `fv_ecc_gain` = multiplier − 1 (see `millard2012`). A note
//! lists the curve parameters as read.
//!
//! Also not carried, and noted where the file sets them:
//! `ignore_activation_dynamics` (hillbatch always drives these models by
//! excitation), `ignore_passive_fiber_force`,
//! `tendon_compliance_dynamics_mode = implicit` (hillbatch integrates the same
//! equations explicitly), Thelen's `ignore_tendon_compliance` (thelen2003
//! has no rigid-tendon option), and the initial states `default_activation`,
//! `default_fiber_length`, `default_normalized_tendon_force` (each model
//! starts from its own default; give `[initial_state]` in a spec instead).
//!
//! Parameters are mapped onto the model **by name**
//! ([`crate::model::ModelInfo::param_index`]); a name the model does not
//! have is not carried, and the muscle's notes say which.
//!
//! ## Out of scope
//!
//! Path geometry (`GeometryPath`, path points, wrap objects, coordinates) is
//! not imported: hillbatch has no skeleton. Give each muscle's musculotendon
//! length as a length path (`[protocol.length]`, e.g. relative to each
//! muscle's reference length `l_slack + l_opt cos(alpha_opt)`).
//!
//! ## Errors
//!
//! Malformed XML is an error with the line, the column and the element it
//! happened in; a field that is not a number (or not `true`/`false` for a
//! flag) is an error naming the muscle, the element and its line.
//!
//! ```
//! let xml = r#"<OpenSimDocument Version="40000"><Model name="m"><ForceSet><objects>
//!   <Thelen2003Muscle name="soleus">
//!     <max_isometric_force>3549</max_isometric_force>
//!     <optimal_fiber_length>0.05</optimal_fiber_length>
//!   </Thelen2003Muscle>
//!   <RigidTendonMuscle name="tibant"/>
//! </objects></ForceSet></Model></OpenSimDocument>"#;
//! let imp = hillbatch::osim::from_str(xml, "inline.osim").unwrap();
//! assert_eq!(imp.muscles[0].name, "soleus");
//! assert_eq!(imp.muscles[0].param("F_max"), Some(3549.0));
//! assert_eq!(imp.muscles[0].param("l_slack"), Some(0.2)); // OpenSim's default
//! assert_eq!(imp.skipped, vec![("tibant".to_string(), "RigidTendonMuscle".to_string())]);
//! ```

use super::select_named;
use crate::error::{Error, Result};
use crate::model::ModelId;
use crate::population::{Population, PopulationBuilder};
use std::collections::HashMap;

/// The OpenSim classes that are imported, and the model each maps to.
pub const IMPORTED_CLASSES: &[(&str, ModelId)] = &[
    ("Thelen2003Muscle", ModelId::Thelen2003),
    ("DeGrooteFregly2016Muscle", ModelId::DeGroote2016),
    ("Millard2012EquilibriumMuscle", ModelId::Millard2012),
];

/// Muscle-like OpenSim classes whose names do not end in `Muscle`; listed as
/// skipped when found.
pub const OTHER_MUSCLE_CLASSES: &[&str] = &["McKibbenActuator"];

/// The curve parameters of `Millard2012EquilibriumMuscle`: (parameter,
/// curve object, property, OpenSim's default; `None`: optional, fitted when
/// empty).
pub const MILLARD_CURVE_FIELDS: &[(&str, &str, &str, Option<f64>)] = &[
    (
        "afl_l_min",
        "ActiveForceLengthCurve",
        "min_norm_active_fiber_length",
        Some(0.4441),
    ),
    (
        "afl_l_trans",
        "ActiveForceLengthCurve",
        "transition_norm_fiber_length",
        Some(0.73),
    ),
    (
        "afl_l_max",
        "ActiveForceLengthCurve",
        "max_norm_active_fiber_length",
        Some(1.8123),
    ),
    (
        "afl_slope",
        "ActiveForceLengthCurve",
        "shallow_ascending_slope",
        Some(0.8616),
    ),
    (
        "afl_min",
        "ActiveForceLengthCurve",
        "minimum_value",
        Some(0.1),
    ),
    (
        "fv_conc_slope_vmax",
        "ForceVelocityCurve",
        "concentric_slope_at_vmax",
        Some(0.0),
    ),
    (
        "fv_conc_slope_near",
        "ForceVelocityCurve",
        "concentric_slope_near_vmax",
        Some(0.25),
    ),
    (
        "fv_iso_slope",
        "ForceVelocityCurve",
        "isometric_slope",
        Some(5.0),
    ),
    (
        "fv_ecc_slope_vmax",
        "ForceVelocityCurve",
        "eccentric_slope_at_vmax",
        Some(0.0),
    ),
    (
        "fv_ecc_slope_near",
        "ForceVelocityCurve",
        "eccentric_slope_near_vmax",
        Some(0.15),
    ),
    (
        "fv_ecc_gain",
        "ForceVelocityCurve",
        "max_eccentric_velocity_force_multiplier",
        Some(1.4),
    ),
    (
        "fv_conc_curv",
        "ForceVelocityCurve",
        "concentric_curviness",
        Some(0.6),
    ),
    (
        "fv_ecc_curv",
        "ForceVelocityCurve",
        "eccentric_curviness",
        Some(0.9),
    ),
    (
        "fpe_e_zero",
        "FiberForceLengthCurve",
        "strain_at_zero_force",
        Some(0.0),
    ),
    (
        "fpe_e_iso",
        "FiberForceLengthCurve",
        "strain_at_one_norm_force",
        Some(0.7),
    ),
    (
        "fpe_k_low",
        "FiberForceLengthCurve",
        "stiffness_at_low_force",
        None,
    ),
    (
        "fpe_k_iso",
        "FiberForceLengthCurve",
        "stiffness_at_one_norm_force",
        None,
    ),
    ("fpe_curv", "FiberForceLengthCurve", "curviness", None),
    (
        "tfl_e_iso",
        "TendonForceLengthCurve",
        "strain_at_one_norm_force",
        Some(0.049),
    ),
    (
        "tfl_k_iso",
        "TendonForceLengthCurve",
        "stiffness_at_one_norm_force",
        None,
    ),
    (
        "tfl_f_toe",
        "TendonForceLengthCurve",
        "norm_force_at_toe_end",
        None,
    ),
    ("tfl_curv", "TendonForceLengthCurve", "curviness", None),
];

/// One imported muscle.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedMuscle {
    /// The muscle's `name` attribute.
    pub name: String,
    /// Its OpenSim class (element name), e.g. `Thelen2003Muscle`.
    pub class: String,
    /// The hillbatch model it maps to.
    pub model: ModelId,
    /// Parameter values in SI units (N, m, s, rad; `v_max` in l_opt/s) under
    /// the model's final parameter names, in the model's order. Names the
    /// model does not have (yet) are kept here and left out by
    /// [`OsimImport::population`].
    pub params: Vec<(String, f64)>,
    /// What the mapping changed, approximated, defaulted or left out.
    pub notes: Vec<String>,
    /// Line of the muscle's element in the file (1-based).
    pub line: u32,
}

impl ImportedMuscle {
    /// A parameter value by name.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
    /// The parameter names the muscle has that `model` does not.
    pub fn unmapped(&self, model: ModelId) -> Vec<&str> {
        let info = model.info();
        self.params
            .iter()
            .filter(|(n, _)| info.param_index(n).is_none())
            .map(|(n, _)| n.as_str())
            .collect()
    }
}

// the import of every format (`super::Imported`), here as `osim::Imported`
pub use super::Imported;

/// The muscles of one `.osim` document.
pub type OsimImport = Imported<ImportedMuscle>;

/// Reads and imports an `.osim` file (see the module docs).
pub fn import_osim(path: impl AsRef<std::path::Path>) -> Result<OsimImport> {
    let path = path.as_ref();
    let text = crate::error::read_text(path)?;
    from_str(&text, &path.display().to_string())
}

/// Imports the muscles of an `.osim` document given as text; `name` is used
/// in messages (e.g. the file name).
pub fn from_str(xml: &str, name: &str) -> Result<OsimImport> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| xml_error(xml, name, &e))?;
    let root = doc.root_element();
    if !(root.has_tag_name("OpenSimDocument") || root.has_tag_name("Model")) {
        let p = doc.text_pos_at(root.range().start);
        let hint = if root.has_tag_name("mujoco") {
            " (it is an MJCF model: see hillbatch::mjcf, `hillbatch import` reads both)"
        } else {
            ""
        };
        return Err(osim_error(
            name,
            p.row,
            p.col,
            format!(
                "the root element is <{}>, not <OpenSimDocument> or <Model>: not an OpenSim model{hint}",
                root.tag_name().name()
            ),
        ));
    }
    let model_el = if root.has_tag_name("Model") {
        Some(root)
    } else {
        root.children().find(|c| c.has_tag_name("Model"))
    };
    let model_name = model_el
        .and_then(|m| m.attribute("name"))
        .unwrap_or("")
        .to_string();

    // templates: <defaults><Class name="default">...</Class></defaults>
    let mut templates: HashMap<String, roxmltree::Node> = HashMap::new();
    for d in root.descendants().filter(|n| n.has_tag_name("defaults")) {
        for t in d.children().filter(|c| c.is_element()) {
            templates
                .entry(t.tag_name().name().to_string())
                .or_insert(t);
        }
    }

    let cx = Cx { doc: &doc, name };
    let mut muscles: Vec<ImportedMuscle> = Vec::new();
    let mut skipped = Vec::new();
    let mut stack = vec![root];
    // depth-first in document order, not entering <defaults>
    while let Some(node) = stack.pop() {
        let tag = node.tag_name().name();
        if node != root && tag == "defaults" {
            continue;
        }
        if let Some(&(_, model)) = IMPORTED_CLASSES.iter().find(|(c, _)| *c == tag) {
            let m = read_muscle(&cx, node, model, templates.get(tag).copied())?;
            if let Some(prev) = muscles.iter().find(|p| p.name == m.name) {
                return Err(cx.error(
                    node,
                    format!(
                        "two muscles are named `{}` (lines {} and {}): OpenSim requires unique names",
                        m.name, prev.line, m.line
                    ),
                ));
            }
            muscles.push(m);
            continue;
        }
        if node != root && is_muscle_class(tag) {
            let n = node
                .attribute("name")
                .map(str::to_string)
                .unwrap_or_else(|| format!("(unnamed, line {})", cx.line(node)));
            skipped.push((n, tag.to_string()));
            continue;
        }
        let kids: Vec<_> = node.children().filter(|c| c.is_element()).collect();
        stack.extend(kids.into_iter().rev());
    }
    Ok(OsimImport {
        source: name.to_string(),
        model_name,
        muscles,
        skipped,
        compiled: None,
    })
}

/// True for an element name that is an OpenSim muscle class.
fn is_muscle_class(tag: &str) -> bool {
    tag.ends_with("Muscle")
        || tag.ends_with("Muscle_Deprecated")
        || OTHER_MUSCLE_CLASSES.contains(&tag)
}

struct Cx<'a, 'input> {
    doc: &'a roxmltree::Document<'input>,
    name: &'a str,
}

impl Cx<'_, '_> {
    fn line(&self, n: roxmltree::Node) -> u32 {
        self.doc.text_pos_at(n.range().start).row
    }
    fn error(&self, n: roxmltree::Node, msg: String) -> Error {
        let p = self.doc.text_pos_at(n.range().start);
        osim_error(self.name, p.row, p.col, msg)
    }
}

fn osim_error(source: &str, line: u32, col: u32, msg: String) -> Error {
    Error::setting(source, format!("line {line}, column {col}: {msg}"))
}

/// Where a field's value comes from.
enum Src {
    /// A child path under the muscle (or its template), with OpenSim's default.
    Xml(&'static [&'static str], f64),
    /// A flag (`true`/`false` → 1/0) under the muscle, with its default.
    Flag(&'static str, bool),
    /// Two alternative places (4.x direct child, 3.x activation-model child).
    Either(&'static str, &'static [&'static str], f64),
}

const FIRST_ORDER: &str = "MuscleFirstOrderActivationDynamicModel";

fn common(tau_act: f64, tau_deact: f64, millard: bool) -> Vec<(&'static str, Src)> {
    let (ta, td): (Src, Src) = if millard {
        (
            Src::Either(
                "activation_time_constant",
                &[FIRST_ORDER, "activation_time_constant"],
                tau_act,
            ),
            Src::Either(
                "deactivation_time_constant",
                &[FIRST_ORDER, "deactivation_time_constant"],
                tau_deact,
            ),
        )
    } else {
        (
            Src::Xml(&["activation_time_constant"], tau_act),
            Src::Xml(&["deactivation_time_constant"], tau_deact),
        )
    };
    vec![
        ("F_max", Src::Xml(&["max_isometric_force"], 1000.0)),
        ("l_opt", Src::Xml(&["optimal_fiber_length"], 0.1)),
        ("l_slack", Src::Xml(&["tendon_slack_length"], 0.2)),
        ("alpha_opt", Src::Xml(&["pennation_angle_at_optimal"], 0.0)),
        ("v_max", Src::Xml(&["max_contraction_velocity"], 10.0)),
        ("tau_act", ta),
        ("tau_deact", td),
    ]
}

/// The field table of one class: `(parameter name, source)` in model order.
fn fields(class: &str) -> Vec<(&'static str, Src)> {
    match class {
        "Thelen2003Muscle" => {
            let mut f = common(0.015, 0.050, false);
            f.extend([
                ("e0_T", Src::Xml(&["FmaxTendonStrain"], 0.04)),
                ("e0_M", Src::Xml(&["FmaxMuscleStrain"], 0.6)),
                ("k_active", Src::Xml(&["KshapeActive"], 0.45)),
                ("k_passive", Src::Xml(&["KshapePassive"], 5.0)),
                ("A_f", Src::Xml(&["Af"], 0.25)),
                ("F_len", Src::Xml(&["Flen"], 1.4)),
                ("a_min", Src::Xml(&["minimum_activation"], 0.01)),
                ("fv_linear", Src::Xml(&["fv_linear_extrap_threshold"], 0.95)),
                (
                    "alpha_max",
                    Src::Xml(&["maximum_pennation_angle"], 1.470_628_905_633_336_8),
                ),
            ]);
            f
        }
        "DeGrooteFregly2016Muscle" => {
            let mut f = common(0.015, 0.060, false);
            f.extend([
                (
                    "e0_T",
                    Src::Xml(&["tendon_strain_at_one_norm_force"], 0.049),
                ),
                (
                    "e0_M",
                    Src::Xml(&["passive_fiber_strain_at_one_norm_force"], 0.6),
                ),
                ("fl_width", Src::Xml(&["active_force_width_scale"], 1.0)),
                ("fiber_damping", Src::Xml(&["fiber_damping"], 0.0)),
                ("b_act", Src::Xml(&["activation_dynamics_smoothing"], 0.1)),
                ("rigid_tendon", Src::Flag("ignore_tendon_compliance", false)),
            ]);
            f
        }
        "Millard2012EquilibriumMuscle" => {
            let mut f = common(0.010, 0.040, true);
            f.extend([
                (
                    "a_min",
                    Src::Either(
                        "minimum_activation",
                        &[FIRST_ORDER, "minimum_activation"],
                        0.01,
                    ),
                ),
                ("fiber_damping", Src::Xml(&["fiber_damping"], 0.1)),
                ("rigid_tendon", Src::Flag("ignore_tendon_compliance", false)),
                (
                    "alpha_max",
                    Src::Xml(&["maximum_pennation_angle"], 0.1f64.acos()),
                ),
            ]);
            f
        }
        _ => vec![],
    }
}

/// The start of the note that lists the properties a muscle lacks and the
/// OpenSim defaults used for them (printed at `import` and at `run`).
pub const DEFAULTS_NOTE: &str = "not in the file, OpenSim defaults used: ";

/// Checks a value read from element `e` against the range of the model
/// parameter it maps to (when the model has it): a non-finite, negative or
/// zero value where the model needs a positive one, or one out of range, is
/// an error naming the file, the element's line, the muscle and the property.
fn check_value(
    cx: &Cx,
    e: roxmltree::Node,
    muscle: &str,
    model: ModelId,
    pname: &str,
    v: f64,
) -> Result<f64> {
    let info = model.info();
    let Some(k) = info.param_index(pname) else {
        return Ok(v);
    };
    match info.check_param(k, v) {
        Ok(()) => Ok(v),
        Err(why) => Err(cx.error(
            e,
            format!(
                "muscle `{muscle}`, property <{}> (line {}, {} parameter `{pname}`): {why}",
                e.tag_name().name(),
                cx.line(e),
                model.id()
            ),
        )),
    }
}

/// The element at `path` under `el` (direct children, step by step).
fn child<'a, 'i>(el: roxmltree::Node<'a, 'i>, path: &[&str]) -> Option<roxmltree::Node<'a, 'i>> {
    let mut cur = el;
    for p in path {
        cur = cur
            .children()
            .find(|c| c.is_element() && c.has_tag_name(*p))?;
    }
    Some(cur)
}

/// The text of an element (its text children, trimmed).
fn text_of(el: roxmltree::Node) -> String {
    el.children()
        .filter(|c| c.is_text())
        .filter_map(|c| c.text())
        .collect::<String>()
        .trim()
        .to_string()
}

fn read_muscle(
    cx: &Cx,
    el: roxmltree::Node,
    model: ModelId,
    template: Option<roxmltree::Node>,
) -> Result<ImportedMuscle> {
    let class = el.tag_name().name().to_string();
    let line = cx.line(el);
    let name = match el.attribute("name") {
        Some(n) if !n.trim().is_empty() => n.to_string(),
        _ => {
            return Err(cx.error(
                el,
                format!("<{class}> has no `name` attribute (every OpenSim muscle needs one)"),
            ))
        }
    };
    let number = |e: roxmltree::Node| -> Result<f64> {
        let t = text_of(e);
        t.parse::<f64>().map_err(|_| {
            cx.error(
                e,
                format!(
                    "muscle `{name}`, element <{}> (line {}): expected a number, got `{t}`",
                    e.tag_name().name(),
                    cx.line(e)
                ),
            )
        })
    };
    let flag = |e: roxmltree::Node| -> Result<bool> {
        let t = text_of(e);
        match t.to_ascii_lowercase().as_str() {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            _ => Err(cx.error(
                e,
                format!(
                    "muscle `{name}`, element <{}> (line {}): expected true or false, got `{t}`",
                    e.tag_name().name(),
                    cx.line(e)
                ),
            )),
        }
    };
    // the muscle's own element, else its class template's
    let find = |path: &[&str]| -> Option<roxmltree::Node> {
        child(el, path).or_else(|| template.and_then(|t| child(t, path)))
    };

    let mut params: Vec<(String, f64)> = Vec::new();
    let mut defaulted: Vec<String> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    for (pname, src) in fields(&class) {
        let v = match src {
            Src::Xml(path, d) => match find(path) {
                Some(e) => check_value(cx, e, &name, model, pname, number(e)?)?,
                None => {
                    defaulted.push(format!("{} = {d}", path.join("/")));
                    d
                }
            },
            Src::Either(direct, old, d) => match find(&[direct]).or_else(|| find(old)) {
                Some(e) => check_value(cx, e, &name, model, pname, number(e)?)?,
                None => {
                    defaulted.push(format!("{direct} = {d}"));
                    d
                }
            },
            Src::Flag(f, d) => match find(&[f]) {
                Some(e) => {
                    if flag(e)? {
                        1.0
                    } else {
                        0.0
                    }
                }
                None => {
                    defaulted.push(format!("{f} = {d}"));
                    if d {
                        1.0
                    } else {
                        0.0
                    }
                }
            },
        };
        params.push((pname.to_string(), v));
    }

    // class-specific notes, choices and flags that are not carried
    let set_flag = |f: &str| -> Result<bool> {
        match find(&[f]) {
            Some(e) => flag(e),
            None => Ok(false),
        }
    };
    match class.as_str() {
        "Millard2012EquilibriumMuscle" => {
            millard_curve_params(&find, &number, &mut params, &mut notes)?;
        }
        "Thelen2003Muscle" if set_flag("ignore_tendon_compliance")? => {
            notes.push(
                "ignore_tendon_compliance = true not carried: thelen2003 has no rigid-tendon option (its tendon is elastic)"
                    .into(),
            );
        }
        "DeGrooteFregly2016Muscle" => {
            // no activation floor in OpenSim: a_min = 0 (degroote2016's
            // damping floor keeps it stable at a -> 0, issue 10 item 4)
            params.push(("a_min".into(), 0.0));
            if set_flag("ignore_passive_fiber_force")? {
                notes.push(
                    "ignore_passive_fiber_force = true not carried: degroote2016 always has its passive fiber force"
                        .into(),
                );
            }
            if let Some(e) = find(&["tendon_compliance_dynamics_mode"]) {
                if text_of(e) == "implicit" {
                    notes.push("tendon_compliance_dynamics_mode = implicit: hillbatch integrates the same equations explicitly".into());
                }
            }
        }
        _ => {}
    }
    let initial: Vec<String> = [
        "default_activation",
        "default_fiber_length",
        "default_normalized_tendon_force",
    ]
    .iter()
    .filter_map(|f| child(el, &[f]).map(|e| format!("{f} = {}", text_of(e))))
    .collect();
    if !initial.is_empty() {
        notes.push(format!(
            "initial state not carried: {} (the model starts from its own default; set [initial_state] instead)",
            initial.join(", ")
        ));
    }
    if set_flag("ignore_activation_dynamics")? {
        notes.push(
            "ignore_activation_dynamics = true not carried: hillbatch drives the muscle by excitation through its activation dynamics".into(),
        );
    }
    if !defaulted.is_empty() {
        notes.push(format!("{DEFAULTS_NOTE}{}", defaulted.join(", ")));
    }
    let mut m = ImportedMuscle {
        name,
        class,
        model,
        params,
        notes,
        line,
    };
    // keep the model's order where it has the names
    let info = model.info();
    m.params
        .sort_by_key(|(n, _)| info.param_index(n).unwrap_or(usize::MAX));
    let missing = m.unmapped(model);
    if !missing.is_empty() {
        let msg = format!(
            "model {} has no parameter {} (yet): not carried",
            model.id(),
            missing.join(", ")
        );
        m.notes.push(msg);
    }
    Ok(m)
}

/// Reads the curve parameters of a Millard muscle ([`MILLARD_CURVE_FIELDS`])
/// into `params` and lists them in a note. An optional property that is
/// absent or empty takes OpenSim's fitted value (0 for the fitted
/// stiffnesses, the constants 0.2, 0.75, 2/3 and 0.5 otherwise); OpenSim
/// requires the optional properties of one curve to be all set or all empty.
fn millard_curve_params<'a, 'i>(
    find: &dyn Fn(&[&str]) -> Option<roxmltree::Node<'a, 'i>>,
    number: &dyn Fn(roxmltree::Node) -> Result<f64>,
    params: &mut Vec<(String, f64)>,
    notes: &mut Vec<String>,
) -> Result<()> {
    let fitted = |pname: &str| match pname {
        "fpe_k_low" => 0.2,
        "fpe_curv" => 0.75,
        "tfl_f_toe" => 2.0 / 3.0,
        "tfl_curv" => 0.5,
        _ => 0.0, // fpe_k_iso, tfl_k_iso: fitted from the strains
    };
    // one group per curve object: `Obj(prop = v, ...)`
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    for (pname, obj, prop, default) in MILLARD_CURVE_FIELDS {
        let el = find(&[obj, prop]).filter(|e| !text_of(*e).is_empty());
        let (v, src) = match (el, default) {
            (Some(e), _) => (number(e)?, ""),
            (None, Some(d)) => (*d, " (default)"),
            (None, None) => (fitted(pname), " (fitted)"),
        };
        if groups.last().map(|g| g.0.as_str()) != Some(*obj) {
            groups.push((obj.to_string(), Vec::new()));
        }
        if let Some(g) = groups.last_mut() {
            g.1.push(format!("{prop} = {v}{src}"));
        }
        let v = if *pname == "fv_ecc_gain" { v - 1.0 } else { v };
        params.push((pname.to_string(), v));
    }
    let text: Vec<String> = groups
        .iter()
        .map(|(o, ps)| format!("{o}({})", ps.join(", ")))
        .collect();
    notes.push(format!("curve parameters read: {}", text.join("; ")));
    Ok(())
}

/// The class names hillbatch imports, listed for the errors.
fn imported_classes() -> String {
    IMPORTED_CLASSES
        .iter()
        .map(|(c, _)| *c)
        .collect::<Vec<_>>()
        .join(", ")
}

impl OsimImport {
    /// The muscles named in `names` (all imported muscles for `None`), in
    /// the order given; a name that is skipped or unknown is an error.
    pub fn select(&self, names: Option<&[&str]>) -> Result<Vec<&ImportedMuscle>> {
        let none = format!(
            "no importable muscle (hillbatch imports {})",
            imported_classes()
        );
        select_named(
            &self.muscles,
            |m| m.name.as_str(),
            names,
            ("osim.muscles", &self.source, "muscle"),
            (none, skipped_list(&self.skipped)),
            |n| {
                let (_, class) = self.skipped.iter().find(|(s, _)| s == n)?;
                Some(format!(
                    "`{n}` is a {class}, which hillbatch does not import (it imports {})",
                    imported_classes()
                ))
            },
        )
    }

    /// A population builder with one muscle per selected muscle (see
    /// [`OsimImport::select`]), parameters set by name. `model`: `None` for
    /// the model the muscles map to (they must all map to the same one; the
    /// error names them otherwise), or a model to force: every parameter
    /// whose name it has is carried, the others keep its defaults.
    pub fn builder(
        &self,
        model: Option<ModelId>,
        names: Option<&[&str]>,
    ) -> Result<OsimSelection<'_>> {
        let sel = self.select(names)?;
        let model = match model {
            Some(m) => m,
            None => {
                let first = sel[0].model;
                if let Some(other) = sel.iter().find(|m| m.model != first) {
                    let group = |id: ModelId| {
                        sel.iter()
                            .filter(|m| m.model == id)
                            .map(|m| format!("{} ({})", m.name, m.class))
                            .collect::<Vec<_>>()
                            .join(", ")
                    };
                    return Err(Error::setting(
                        "osim.muscles",
                        format!(
                            "the muscles map to different models: {} -> {}; {} -> {}. \
                             Select muscles of one model with `muscles = [...]`, or force one with `model = \"...\"`",
                            group(first),
                            first.id(),
                            group(other.model),
                            other.model.id()
                        ),
                    ));
                }
                first
            }
        };
        let info = model.info();
        let mut b = Population::builder(model, sel.len());
        for spec in info.params {
            if !sel.iter().any(|m| m.param(spec.name).is_some()) {
                continue;
            }
            let vals = sel
                .iter()
                .map(|m| m.param(spec.name).unwrap_or(spec.default))
                .collect();
            b = b.set_each(spec.name, vals);
        }
        Ok(OsimSelection {
            builder: b,
            model,
            muscles: sel,
        })
    }

    /// A population of `model` (or of the model the muscles map to, for
    /// `None`) with one muscle per selected muscle (all for `None`), in the
    /// order selected. Parameter errors name the OpenSim muscle.
    pub fn population(&self, model: Option<ModelId>, names: Option<&[&str]>) -> Result<Population> {
        let s = self.builder(model, names)?;
        s.builder.build().map_err(|e| name_muscle(e, &s.muscles))
    }
}

/// What [`OsimImport::builder`] returns.
#[derive(Debug)]
pub struct OsimSelection<'a> {
    /// A builder with the imported parameters set (one muscle per selected muscle).
    pub builder: PopulationBuilder,
    /// The model of the population.
    pub model: ModelId,
    /// The selected muscles, in population order.
    pub muscles: Vec<&'a ImportedMuscle>,
}

/// Adds the OpenSim muscle name to a per-muscle error.
pub fn name_muscle(e: Error, sel: &[&ImportedMuscle]) -> Error {
    let names: Vec<&str> = sel.iter().map(|m| m.name.as_str()).collect();
    e.name_muscle("OpenSim muscle", &names)
}

fn skipped_list(s: &[(String, String)]) -> String {
    s.iter()
        .map(|(n, c)| format!("{n} ({c})"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A malformed-XML error with line, column and the element it is in.
fn xml_error(xml: &str, source: &str, e: &roxmltree::Error) -> Error {
    let pos = e.pos();
    let (line, col) = match e {
        roxmltree::Error::UnclosedRootNode | roxmltree::Error::UnexpectedEndOfStream => {
            let line = xml.lines().count().max(1) as u32;
            let col = xml
                .lines()
                .last()
                .map(|l| l.chars().count() + 1)
                .unwrap_or(1) as u32;
            (line, col)
        }
        _ => (pos.row, pos.col),
    };
    let offset = offset_of(xml, line, col);
    let mut msg = e.to_string();
    // roxmltree appends " at R:C"; the position is given in front instead
    if let Some(k) = msg.rfind(" at ") {
        if msg[k + 4..].chars().all(|c| c.is_ascii_digit() || c == ':') {
            msg.truncate(k);
        }
    }
    let ctx = match open_elements(xml, offset).as_slice() {
        [] => String::new(),
        stack => {
            let inner = &stack[stack.len() - 1];
            let mut s = format!(" (in <{}> opened at line {}", inner.0, inner.2);
            if let Some(named) = stack.iter().rev().find(|t| t.1.is_some()) {
                if !std::ptr::eq(named, inner) {
                    s.push_str(&format!(
                        ", inside <{} name=\"{}\"> at line {}",
                        named.0,
                        named.1.as_deref().unwrap_or(""),
                        named.2
                    ));
                } else {
                    s = format!(
                        " (in <{} name=\"{}\"> opened at line {}",
                        inner.0,
                        inner.1.as_deref().unwrap_or(""),
                        inner.2
                    );
                }
            }
            s.push(')');
            s
        }
    };
    osim_error(source, line, col, format!("malformed XML: {msg}{ctx}"))
}

/// Byte offset of (1-based) line and column.
fn offset_of(xml: &str, line: u32, col: u32) -> usize {
    let mut off = 0;
    for (k, l) in xml.split_inclusive('\n').enumerate() {
        if k + 1 == line as usize {
            let c = l
                .char_indices()
                .nth(col.saturating_sub(1) as usize)
                .map(|(i, _)| i)
                .unwrap_or(l.len());
            return off + c;
        }
        off += l.len();
    }
    xml.len()
}

/// The elements open at byte `end`: (tag, name attribute, line), outermost
/// first. A tolerant scan (comments, CDATA, declarations, quoted `>`), for
/// error messages only.
fn open_elements(xml: &str, end: usize) -> Vec<(String, Option<String>, u32)> {
    let b = xml.as_bytes();
    let end = end.min(b.len());
    let mut stack: Vec<(String, Option<String>, u32)> = Vec::new();
    let mut i = 0;
    let mut line = 1u32;
    let skip_to = |from: usize, pat: &str| -> usize {
        xml[from..]
            .find(pat)
            .map(|k| from + k + pat.len())
            .unwrap_or(b.len())
    };
    while i < end {
        if b[i] == b'\n' {
            line += 1;
            i += 1;
            continue;
        }
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &xml[i..];
        let next = if rest.starts_with("<!--") {
            skip_to(i, "-->")
        } else if rest.starts_with("<![CDATA[") {
            skip_to(i, "]]>")
        } else if rest.starts_with("<?") {
            skip_to(i, "?>")
        } else if rest.starts_with("<!") {
            skip_to(i, ">")
        } else {
            // a tag: find its end outside quotes
            let mut j = i + 1;
            let mut quote = 0u8;
            while j < b.len() {
                let c = b[j];
                if quote != 0 {
                    if c == quote {
                        quote = 0;
                    }
                } else if c == b'"' || c == b'\'' {
                    quote = c;
                } else if c == b'>' {
                    break;
                }
                j += 1;
            }
            let tag = &xml[i + 1..j.min(b.len())];
            if let Some(closing) = tag.strip_prefix('/') {
                let n = closing.trim();
                if let Some(k) = stack.iter().rposition(|t| t.0 == n) {
                    stack.truncate(k);
                }
            } else if j < end || j >= b.len() {
                let self_closing = tag.ends_with('/');
                let name: String = tag
                    .chars()
                    .take_while(|c| !c.is_whitespace() && *c != '/' && *c != '>')
                    .collect();
                if !self_closing && !name.is_empty() {
                    stack.push((name, attr_name(tag), line));
                }
            }
            j + 1
        };
        // count the newlines skipped over
        let stop = next.min(end);
        line += xml[i..stop.max(i)].bytes().filter(|&c| c == b'\n').count() as u32;
        i = next;
    }
    stack
}

/// The value of a `name="..."` attribute in a tag's text.
fn attr_name(tag: &str) -> Option<String> {
    let mut s = tag;
    while let Some(k) = s.find("name") {
        let before_ok = k == 0 || s.as_bytes()[k - 1].is_ascii_whitespace();
        let after = s[k + 4..].trim_start();
        if before_ok {
            if let Some(v) = after.strip_prefix('=') {
                let v = v.trim_start();
                let q = v.chars().next()?;
                if q == '"' || q == '\'' {
                    let inner = &v[1..];
                    return inner.find(q).map(|e| inner[..e].to_string());
                }
            }
        }
        s = &s[k + 4..];
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_elements_tracks_nesting() {
        let x = "<a>\n<!-- <x> -->\n<b name=\"q>r\">\n<c/>\n<d>";
        let st = open_elements(x, x.len());
        let tags: Vec<_> = st.iter().map(|t| t.0.as_str()).collect();
        assert_eq!(tags, ["a", "b", "d"]);
        assert_eq!(st[1].1.as_deref(), Some("q>r"));
        assert_eq!(st[1].2, 3);
        assert_eq!(st[2].2, 5);
    }

    #[test]
    fn attr_name_ignores_other_attributes() {
        assert_eq!(attr_name("X type=\"1\" name='m'"), Some("m".into()));
        assert_eq!(attr_name("X surname=\"no\""), None);
    }
}
