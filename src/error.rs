//! The library's error type.

use thiserror::Error;

/// Everything that can go wrong in `hillbatch`, with enough context to fix it.
#[derive(Debug, Error)]
pub enum Error {
    /// A parameter, initial state or input field of one muscle is invalid.
    #[error("muscle {muscle}: field `{field}` {reason}")]
    InvalidField {
        /// Index of the muscle in the population (0-based).
        muscle: usize,
        /// Name of the offending field (parameter, state or input).
        field: String,
        /// What is wrong and what would be accepted.
        reason: String,
    },
    /// A population-wide setting (protocol, curve, spec) is invalid.
    #[error("`{field}`: {reason}")]
    InvalidSetting {
        /// Dotted name of the setting, e.g. `protocol.dt`.
        field: String,
        /// What is wrong and what would be accepted.
        reason: String,
    },
    /// A load curve or sampled table is empty or its x values do not increase.
    #[error("curve `{name}`: {reason}")]
    InvalidCurve {
        /// Name of the curve (e.g. `tl`, or `protocol.length`).
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A model id that hillbatch does not know.
    #[error("unknown model `{id}` (known: {known})")]
    UnknownModel {
        /// The id given.
        id: String,
        /// The ids hillbatch knows, as the message lists them (given by
        /// the registry: [`crate::model::ModelId`]'s `from_str`).
        known: String,
    },
    /// A curve name that the model does not have.
    #[error("model `{model}` has no curve `{curve}` (it has: {known})")]
    UnknownCurve {
        /// Model id.
        model: String,
        /// Requested curve name.
        curve: String,
        /// Curve names the model offers.
        known: String,
    },
    /// A channel name that the model does not record.
    #[error("model `{model}` has no channel `{channel}` (it has: {known})")]
    UnknownChannel {
        /// Model id.
        model: String,
        /// Requested channel.
        channel: String,
        /// Channels the model offers.
        known: String,
    },
    /// The population has no muscles.
    #[error("the population is empty: give at least one muscle")]
    EmptyPopulation,
    /// A population or buffer is too large for the device or for memory.
    #[error("too large: {0}")]
    TooLarge(String),
    /// No GPU adapter (hardware or software) could be found.
    #[error("no GPU adapter found: {0}")]
    NoAdapter(String),
    /// The GPU rejected a shader or a pipeline (a validation error).
    #[error("GPU validation error: {0}")]
    GpuValidation(String),
    /// The GPU device was lost or a readback failed.
    #[error("GPU device error: {0}")]
    Device(String),
    /// Reading or parsing a spec file failed.
    #[error("spec error: {0}")]
    Spec(String),
    /// Writing or reading a file failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

/// Largest text file hillbatch reads (a spec, an `.osim`/MJCF model or one
/// of its includes, a `.sto`/`.mot` storage file): 256 MiB.
pub const MAX_TEXT_BYTES: u64 = 256 << 20;

/// Largest binary file hillbatch reads (a Monte Carlo state): 4 GiB.
pub const MAX_STATE_BYTES: u64 = 4 << 30;

/// Reads a text file of at most [`MAX_TEXT_BYTES`]; a failure is an
/// [`Error::Io`] naming the file ([`read_bounded`]).
pub fn read_text(path: &std::path::Path) -> Result<String> {
    let b = read_bounded(path, MAX_TEXT_BYTES)?;
    String::from_utf8(b).map_err(|_| Error::Io {
        path: path.display().to_string(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "not UTF-8 text (give a text file)",
        ),
    })
}

/// Reads a file of at most `limit` bytes. A path that is not a regular file
/// (a directory, a FIFO, a device, a socket) is refused before it is
/// opened, so that reading `/dev/zero` cannot fill the memory and a FIFO
/// cannot block; a file over the limit (or one that grows past it while it
/// is read, or a `/proc` file that reports no size) is refused naming the
/// limit, without reading more than `limit + 1` bytes.
pub fn read_bounded(path: &std::path::Path, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let name = || path.display().to_string();
    let io = |source: std::io::Error| Error::Io {
        path: name(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        let ft = meta.file_type();
        #[cfg(unix)]
        let kind = {
            use std::os::unix::fs::FileTypeExt;
            if ft.is_dir() {
                "a directory"
            } else if ft.is_fifo() {
                "a FIFO"
            } else if ft.is_char_device() || ft.is_block_device() {
                "a device"
            } else if ft.is_socket() {
                "a socket"
            } else {
                "not a regular file"
            }
        };
        #[cfg(not(unix))]
        let kind = if ft.is_dir() {
            "a directory"
        } else {
            "not a regular file"
        };
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("is {kind}: give a regular file"),
        )));
    }
    let too_large = |size: String| {
        Error::TooLarge(format!(
            "{} is {size}, more than the {} MiB hillbatch reads from one such file",
            name(),
            limit >> 20
        ))
    };
    if meta.len() > limit {
        return Err(too_large(format!("{} MiB", meta.len() >> 20)));
    }
    let f = std::fs::File::open(path).map_err(io)?;
    let mut b = Vec::with_capacity(meta.len() as usize);
    f.take(limit + 1).read_to_end(&mut b).map_err(io)?;
    if b.len() as u64 > limit {
        return Err(too_large("larger than its size said".into()));
    }
    Ok(b)
}

/// Shorthand result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Helper: an invalid-field error.
    pub fn field(muscle: usize, field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidField {
            muscle,
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Appends the index `k` of `name` to `list` once: a name given twice
    /// is the error of setting `field`, "{what}`name` is listed twice".
    pub(crate) fn push_once(
        list: &mut Vec<usize>,
        k: usize,
        field: &str,
        what: &str,
        name: &str,
    ) -> Result<()> {
        if list.contains(&k) {
            return Err(Error::setting(
                field,
                format!("{what}`{name}` is listed twice"),
            ));
        }
        list.push(k);
        Ok(())
    }

    /// Helper: an invalid-setting error.
    pub fn setting(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidSetting {
            field: field.into(),
            reason: reason.into(),
        }
    }
    /// Helper: `Ok` where the per-muscle list on `field` has one item per
    /// muscle (`got == n`), else the error `has GOT NOUN but the population
    /// has N muscles`.
    pub(crate) fn per_muscle_count(
        field: impl Into<String>,
        got: usize,
        n: usize,
        noun: &str,
    ) -> Result<(), Error> {
        if got == n {
            return Ok(());
        }
        Err(Error::setting(
            field,
            format!("has {got} {noun} but the population has {n} muscles"),
        ))
    }
    /// Puts a muscle's name in its source file before the reason of a
    /// per-muscle error, as `(OpenSim muscle `soleus`) …`: `label` names the
    /// kind, `names` the muscles in population order; other errors pass as
    /// they are.
    pub fn name_muscle<S: AsRef<str>>(self, label: &str, names: &[S]) -> Self {
        match self {
            Error::InvalidField {
                muscle,
                field,
                reason,
            } if muscle < names.len() => Error::InvalidField {
                muscle,
                field,
                reason: format!("({label} `{}`) {reason}", names[muscle].as_ref()),
            },
            e => e,
        }
    }
    /// Helper: the setting `field` names a `what` (parameter, load curve…)
    /// `name` that model `model` does not have; `known`: those it has.
    pub fn unknown_name(
        field: impl Into<String>,
        model: &str,
        (what, name): (&str, &str),
        known: &[&str],
    ) -> Self {
        let known = if known.is_empty() {
            "none".to_string()
        } else {
            known.join(", ")
        };
        Error::setting(
            field,
            format!("model `{model}` has no {what} `{name}` (it has: {known})"),
        )
    }
}
