//! The importers: OpenSim models ([`osim`]), MuJoCo MJCF models ([`mjcf`])
//! and OpenSim storage files (`sto`, the `.sto`/`.mot` tables a spec's
//! paths read), with what the model importers share ([`Imported`], the
//! selection of muscles by name). One layer, above the population and the
//! protocol and below the spec; `hillbatch::osim` and `hillbatch::mjcf`
//! are these modules.

pub mod mjcf;
pub mod osim;
pub(crate) mod sto;

use crate::error::{Error, Result};

/// The muscles of one imported model file (`.osim`: [`osim::OsimImport`];
/// MJCF: [`mjcf::MjcfImport`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Imported<M> {
    /// Where the document came from (file path or the name given to `from_str`).
    pub source: String,
    /// The model's name (`.osim`: `<Model name>`, MJCF: `<mujoco model>`; empty if none).
    pub model_name: String,
    /// The imported muscles, in document order.
    pub muscles: Vec<M>,
    /// What is not imported: `(name, class)` (`.osim`), `(name, why)` (MJCF).
    pub skipped: Vec<(String, String)>,
    /// MJCF: the compiled-model dump used, if any (`None` for `.osim`).
    pub compiled: Option<String>,
}

/// The muscles of an import named in `names`, in the order given; the errors
/// are settings of `field`: a list that is empty or names a muscle twice, or a
/// name that is not among `all` (`skipped(name)` says why, for a name the
/// import passed over; else the error lists the `what`s `source` has).
pub(crate) fn select_named<'a, M>(
    all: &'a [M],
    name_of: impl Fn(&M) -> &str,
    names: Option<&[&str]>,
    (field, source, what): (&str, &str, &str),
    (none, skipped_all): (String, String),
    skipped: impl Fn(&str) -> Option<String>,
) -> Result<Vec<&'a M>> {
    let Some(names) = names else {
        if all.is_empty() {
            let also = if skipped_all.is_empty() {
                String::new()
            } else {
                format!("; skipped: {skipped_all}")
            };
            return Err(Error::setting(source, format!("{none}{also}")));
        }
        return Ok(all.iter().collect());
    };
    if names.is_empty() {
        return Err(Error::setting(
            field,
            "is empty: name at least one muscle, or leave `muscles` out for all",
        ));
    }
    let mut out = Vec::with_capacity(names.len());
    for (k, n) in names.iter().enumerate() {
        if names[..k].contains(n) {
            return Err(Error::setting(field, format!("`{n}` is named twice")));
        }
        match all.iter().find(|m| name_of(m) == *n) {
            Some(m) => out.push(m),
            None => {
                let reason = skipped(n).unwrap_or_else(|| {
                    let known: Vec<&str> = all.iter().map(&name_of).collect();
                    format!(
                        "{source} has no {what} `{n}` (it has: {})",
                        known.join(", ")
                    )
                });
                return Err(Error::setting(field, reason));
            }
        }
    }
    Ok(out)
}
